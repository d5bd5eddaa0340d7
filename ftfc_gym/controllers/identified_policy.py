"""The model-based policies with online identification: ``ndi-mpc-id`` and ``ndi-pinv-id``.

They are ``ndi-mpc`` and ``ndi-pinv`` (:mod:`.ndi_mpc_policy`, :mod:`.baselines`) whose
onboard model is the identified one (:mod:`.identification`): at every control step the
controller's :class:`~.model_context.ModelContext` is wrapped so that its rate model, the
nominal tables with the FDI report applied, first feeds the identifier and is then returned
with the current estimates applied. Nothing else changes (reference shaping, MPC, allocation,
limits), so the difference to the base policy is the identification alone. Composition, not
inheritance: the base controller is built as usual and its ``ctx`` attribute replaced.

With ``fdi_mode="none"`` the identification is the only thing that can notice a loss of
effectiveness or damage. The estimates and their variances are in ``policy.identification``
(a dict per sub-environment, :meth:`OnlineIdentifier.diagnostics`) and the time history in
``policy.identifiers[i].history()``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ftfc_gym.aircraft.fdi_report import FdiReport
from ftfc_gym.aircraft.onboard_model import FrozenRateModel

from .baselines import NdiPinvPolicy
from .identification import IdentificationConfig, OnlineIdentifier
from .model_context import ModelContext
from .ndi_mpc_policy import NdiMpcPolicy
from .observation import Measured

__all__ = ["IdentifiedContext", "NdiMpcIdPolicy", "NdiPinvIdPolicy", "split_config"]


class IdentifiedContext:
    """A :class:`~.model_context.ModelContext` whose rate model is the identified one.

    Args:
        base: the controller's own context (everything but :meth:`rate_model` delegates to it).
        identifier: the online identifier (reset at every episode start).
    """

    def __init__(self, base: ModelContext, identifier: OnlineIdentifier) -> None:
        self._base = base
        self.identifier = identifier
        self._t = 0.0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._base, name)

    def start_episode(self, m: Measured) -> None:
        """The base context's episode start, and the identifier back to the offline values."""
        self._base.start_episode(m)
        self.identifier.reset()
        self._t = 0.0

    def rate_model(self, m: Measured, report: FdiReport) -> FrozenRateModel:
        """Update the identification with this sample, return the identified model."""
        nominal = self._base.rate_model(m, report)
        self.identifier.update(nominal, m.pqr, self._t)
        self._t += self.identifier.dt
        return self.identifier.corrected(nominal)


def split_config(config: Any) -> tuple[Any, IdentificationConfig]:
    """(base policy config, identification config) from ``None``, a mapping with an optional
    ``identification`` key (the other keys go to the base policy), or a pair."""
    if config is None:
        return None, IdentificationConfig()
    if isinstance(config, tuple) and len(config) == 2:
        return config[0], IdentificationConfig.coerce(config[1])
    if isinstance(config, Mapping):
        d = dict(config)
        ident = IdentificationConfig.coerce(d.pop("identification", None))
        return (d or None), ident
    return config, IdentificationConfig()


def _install(policy: Any, ident: IdentificationConfig) -> None:
    """Make every controller ``policy``'s predictor builds an identified one."""
    policy.identification_config = ident
    policy.identifiers = []
    pred = policy._predictor
    base_factory = pred._factory

    def factory() -> Any:
        controller = base_factory()
        identifier = OnlineIdentifier(controller.ctx.model.effectors, controller.reader.dt,
                                      ident)
        controller.ctx = IdentifiedContext(controller.ctx, identifier)
        policy.identifiers.append(identifier)
        return controller

    pred._factory = factory
    pred.name = policy.name


class _Identified:
    identifiers: list[OnlineIdentifier]
    identification_config: IdentificationConfig

    @property
    def identification(self) -> list[dict[str, Any]]:
        """Per sub-environment: estimates, standard deviations, variances, excitation monitor
        (:meth:`OnlineIdentifier.diagnostics`)."""
        return [i.diagnostics() for i in self.identifiers]


class NdiMpcIdPolicy(_Identified, NdiMpcPolicy):
    """``ndi-mpc`` on the identified onboard model.

    ``config``: ``None``, or a mapping of :class:`~.policy.NdiMpcPolicyConfig` keys plus
    ``identification`` (a mapping of :class:`~.identification.IdentificationConfig` keys), or
    a pair ``(NdiMpcPolicyConfig, IdentificationConfig)``.
    """

    name = "ndi-mpc-id"

    @classmethod
    def from_env(cls, env: Any, config: Any = None) -> NdiMpcIdPolicy:
        """Build for an environment (see the class docstring for ``config``)."""
        base_cfg, ident = split_config(config)
        policy = super().from_env(env, base_cfg)
        _install(policy, ident)
        return policy


class NdiPinvIdPolicy(_Identified, NdiPinvPolicy):
    """``ndi-pinv`` on the identified onboard model (config as :class:`NdiMpcIdPolicy`'s,
    with :class:`~.baselines.NdiPinvConfig` keys)."""

    name = "ndi-pinv-id"

    @classmethod
    def from_env(cls, env: Any, config: Any = None) -> NdiPinvIdPolicy:
        """Build for an environment (see the class docstring for ``config``)."""
        base_cfg, ident = split_config(config)
        policy = super().from_env(env, base_cfg)
        _install(policy, ident)
        return policy
