"""CAPS, the smoothness regulariser of the actor (Mysore et al., "Regularizing Action Policies
for Smooth Control with Reinforcement Learning", ICRA 2021), for SBX's SAC.

The actor's loss gains two terms on its deterministic action ``mu(s)`` (the squashed mean of
the Gaussian, the action the agent flies)::

    L = L_SAC + lambda_T * mean ||mu(s_t) - mu(s_t+1)||  +  lambda_S * mean ||mu(s) - mu(s~)||,
    s~ ~ N(s, sigma^2 I)

with Euclidean distances, ``s_t`` and ``s_t+1`` the observation and next observation of each
replay sample: the temporal term asks consecutive actions to stay close, the spatial term asks
similar observations to give similar actions. ``sigma`` is in the network's observation units
(the scaled observation of :mod:`ftfc_gym.envs.scaling`). The critic and temperature updates
are SBX's own. Teirlinck & van Kampen (2024) apply it to attitude control with
``lambda_T = lambda_S = 400`` and ``sigma = 0.05``, this module's defaults.

A hyperparameter entry (or ``ftfc-gym train --hyperparam caps=...``) turns it on with
``caps: {temporal: 400, spatial: 400, sigma: 0.05}``; :func:`caps_algorithm` gives the
algorithm class that trains with it. A checkpoint trained so is an ordinary SBX SAC checkpoint
(the regulariser lives in the update, not in the networks): ``SAC.load`` reads it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial
from typing import Any

__all__ = ["CapsConfig", "caps_algorithm"]

_DISTANCE_EPS = 1e-12
"""Added under the square root of each distance, so that its gradient is finite at zero."""


@dataclass(frozen=True)
class CapsConfig:
    """The weights of CAPS's two terms and the spatial perturbation.

    Attributes:
        temporal: ``lambda_T``, weight of the distance between consecutive actions (>= 0).
        spatial: ``lambda_S``, weight of the distance between the actions of an observation and
            of its perturbed copy (>= 0).
        sigma: standard deviation of the spatial perturbation, scaled-observation units (> 0).
    """

    temporal: float = 400.0
    spatial: float = 400.0
    sigma: float = 0.05

    def __post_init__(self) -> None:
        for name, low_open in (("temporal", False), ("spatial", False), ("sigma", True)):
            v = getattr(self, name)
            ok = (not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
                  and (v > 0.0 if low_open else v >= 0.0) and v <= 1e6)
            if not ok:
                bound = "in (0, 1e6]" if low_open else "in [0, 1e6]"
                raise ValueError(f"caps {name} must be a number {bound}, got {v!r}")

    @classmethod
    def from_value(cls, value: Any, where: str = "caps") -> CapsConfig:
        """From a hyperparameter value: a mapping with some of ``temporal``, ``spatial``,
        ``sigma``.

        Raises:
            ValueError: not a mapping, an unknown key (the valid ones named) or a bad value.
        """
        if isinstance(value, CapsConfig):
            return value
        if not isinstance(value, Mapping):
            raise ValueError(f"{where}: caps must be a mapping with keys temporal, spatial, "
                             f"sigma, got {value!r}")
        unknown = sorted(set(value) - {"temporal", "spatial", "sigma"})
        if unknown:
            raise ValueError(f"{where}: unknown caps key(s) {unknown}; valid keys: "
                             f"['sigma', 'spatial', 'temporal']")
        return cls(**dict(value))

    def to_dict(self) -> dict[str, float]:
        """JSON form (what records and model cards show)."""
        return {"temporal": float(self.temporal), "spatial": float(self.spatial),
                "sigma": float(self.sigma)}


def caps_algorithm(algorithm: str, backend: str, config: CapsConfig) -> type:
    """The model class that trains ``algorithm`` on ``backend`` with CAPS.

    Raises:
        ValueError: CAPS is implemented for SAC on the SBX back end only.
    """
    if (algorithm, backend) != ("sac", "sbx"):
        raise ValueError(f"caps is available for algorithm 'sac' on backend 'sbx', got "
                         f"{algorithm!r} on {backend!r}")
    from ftfc_gym.controllers.rl.policy import algorithm_class

    return _caps_sac(algorithm_class("sac", "sbx"), config)


def _caps_sac(base: type, config: CapsConfig) -> type:
    import jax
    import jax.numpy as jnp

    lam_t, lam_s, sigma = float(config.temporal), float(config.spatial), float(config.sigma)

    def distance(a: Any, b: Any) -> Any:
        return jnp.sqrt(jnp.sum(jnp.square(a - b), axis=-1) + _DISTANCE_EPS).mean()

    @jax.jit
    def actor_step(actor_state: Any, qf_state: Any, ent_coef_state: Any, obs: Any,
                   next_obs: Any, key: Any) -> tuple[Any, Any, Any, Any]:
        key, dropout_key, sample_key, perturb_key = jax.random.split(key, 4)
        near = obs + sigma * jax.random.normal(perturb_key, obs.shape, dtype=obs.dtype)

        def loss(params: Any) -> tuple[Any, Any]:
            dist = actor_state.apply_fn(params, obs)
            sampled = dist.sample(seed=sample_key)
            log_prob = dist.log_prob(sampled).reshape(-1, 1)
            q = qf_state.apply_fn(qf_state.params, obs, sampled, rngs={"dropout": dropout_key})
            alpha = ent_coef_state.apply_fn({"params": ent_coef_state.params})
            sac = (alpha * log_prob - jnp.min(q, axis=0)).mean()
            mu = dist.mode()
            temporal = distance(mu, actor_state.apply_fn(params, next_obs).mode())
            spatial = distance(mu, actor_state.apply_fn(params, near).mode())
            return sac + lam_t * temporal + lam_s * spatial, -log_prob.mean()

        (value, entropy), grads = jax.value_and_grad(loss, has_aux=True)(actor_state.params)
        return actor_state.apply_gradients(grads=grads), value, entropy, key

    class CapsSAC(base):
        """SBX's SAC whose actor update adds CAPS (:mod:`ftfc_gym.training.caps`)."""

        caps_config = config

        @classmethod
        @partial(jax.jit, static_argnames=["cls", "gradient_steps", "policy_delay",
                                           "policy_delay_offset"])
        def _train(cls, tau: Any, target_entropy: Any, gradient_steps: int, data: Any,
                   policy_delay: int, policy_delay_offset: int, qf_state: Any,
                   actor_state: Any, ent_coef_state: Any, key: Any) -> Any:
            n = data.observations.shape[0] // gradient_steps

            def rows(x: Any, i: Any) -> Any:
                return jax.lax.dynamic_slice_in_dim(x, i * n, n)

            def with_actor(args: tuple[Any, ...]) -> tuple[Any, Any, Any, Any, Any]:
                actor, qf, ent, obs, next_obs, k, _, _ = args
                actor, a_loss, entropy, k = actor_step(actor, qf, ent, obs, next_obs, k)
                ent, e_loss = cls.update_temperature(target_entropy, ent, entropy)
                return actor, ent, a_loss, e_loss, k

            def without_actor(args: tuple[Any, ...]) -> tuple[Any, Any, Any, Any, Any]:
                actor, _, ent, _, _, k, a_loss, e_loss = args
                return actor, ent, a_loss, e_loss, k

            def one(i: Any, carry: tuple[Any, ...]) -> tuple[Any, ...]:
                actor, qf, ent, k, (a_loss, _, e_loss, _) = carry
                obs, next_obs = rows(data.observations, i), rows(data.next_observations, i)
                qf, (q_loss, alpha), k = cls.update_critic(
                    actor, qf, ent, obs, rows(data.actions, i), next_obs,
                    rows(data.rewards, i), rows(data.dones, i), rows(data.discounts, i), k)
                qf = cls.soft_update(tau, qf)
                actor, ent, a_loss, e_loss, k = jax.lax.cond(
                    (policy_delay_offset + i) % policy_delay == 0, with_actor, without_actor,
                    (actor, qf, ent, obs, next_obs, k, a_loss, e_loss))
                return actor, qf, ent, k, (a_loss, q_loss, e_loss, alpha)

            zero = jnp.array(0.0)
            actor, qf, ent, key, info = jax.lax.fori_loop(
                0, gradient_steps, one,
                (actor_state, qf_state, ent_coef_state, key, (zero, zero, zero, zero)))
            return qf, actor, ent, key, info

    CapsSAC.__qualname__ = CapsSAC.__name__ = "CapsSAC"
    return CapsSAC
