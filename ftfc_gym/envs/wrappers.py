"""Public wrappers for learners: a flat, scaled observation and a trim-relative action.

:class:`ScaledObservationAction` is what the shipped RL agents were trained through, and what any
outside learner (SB3, rl-zoo3, CleanRL, ...) can use on an ftfc-gym env::

    import gymnasium as gym, ftfc_gym
    env = gym.make("ftfc_gym/B747-RateTracking-v1", scaled=True)   # the same as:
    env = ScaledObservationAction(gym.make("ftfc_gym/B747-RateTracking-v1"))
    env.observation_space   # Box(-10, 10, (n,), float32): see env.get_wrapper_attr("channels")
    env.action_space        # Box(-1, 1, (11,)): offsets from the episode's trim action
                            # (3 with action_mixing="axes": roll, pitch, yaw)

What it does, channel by channel, is documented in :mod:`ftfc_gym.envs.scaling`. rl-zoo3 names
it in a hyperparameter file as ``env_wrapper: ftfc_gym.envs.wrappers.ScaledObservationAction``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from ftfc_gym.envs.scaling import ObservationActionTransform, TransformConfig

__all__ = ["ScaledObservationAction"]


class ScaledObservationAction(gym.Wrapper):
    """An ftfc-gym env seen through an :class:`ObservationActionTransform`.

    Args:
        env: an ftfc-gym env (anything whose ``unwrapped.layout`` is an observation layout).
        action_offset, action_scale, obs_clip, action_mixing, action_expo,
            yaw_sideslip_gain, observation_channels, yaw_roll_gain: the
            :class:`TransformConfig` fields (keywords so that rl-zoo3's ``env_wrapper``
            entries can set them).
        transform: a ready transform (e.g. read from a trained model) instead of the fields.

    Attributes:
        transform: the bound transform.
        channels: ``(key, channel)`` of each element of the observation vector.
    """

    def __init__(self, env: gym.Env, action_offset: str = "trim", action_scale: float = 0.5,
                 obs_clip: float = 10.0, action_mixing: str = "none", action_expo: float = 0.0,
                 yaw_sideslip_gain: float = 0.0,
                 observation_channels: tuple[str, ...] | list[str] = (),
                 yaw_roll_gain: float = 0.0,
                 transform: ObservationActionTransform | None = None) -> None:
        super().__init__(env)
        layout = getattr(env.unwrapped, "layout", None)
        if layout is None:
            raise TypeError(f"ScaledObservationAction needs an ftfc-gym env (with "
                            f"unwrapped.layout), got {type(env.unwrapped).__name__}")
        if transform is None:
            config = TransformConfig(action_offset, action_scale, obs_clip, action_mixing,
                                     action_expo, yaw_sideslip_gain,
                                     observation_channels, yaw_roll_gain)
            transform = ObservationActionTransform.from_layout(layout, config)
        self.transform = transform.bind(layout)
        self.channels = self.transform.channels
        self.observation_space = self.transform.observation_space()
        self.action_space = self.transform.action_space()
        self._raw: Mapping[str, np.ndarray] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the wrapped env; return its first observation as the scaled vector and its
        ``info`` unchanged."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._raw = obs
        return self.transform.observation(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Map the network's ``action`` in [-1, 1] to the env's normalised effector commands
        (offset by the trim action of the last raw observation), step the env and return the
        scaled observation with the env's reward, flags and ``info``."""
        if self._raw is None:
            raise RuntimeError("call reset() before step()")
        obs, reward, terminated, truncated, info = self.env.step(
            self.transform.env_action(action, self._raw))
        self._raw = obs
        return self.transform.observation(obs), float(reward), terminated, truncated, info

