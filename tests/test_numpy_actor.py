"""The shipped agents' numpy actors give the SB3/SBX models' deterministic actions, and an actor
file is read without running code from it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ftfc_gym.agents
from ftfc_gym.controllers.agents import agent_path
from ftfc_gym.controllers.rl.numpy_actor import NumpyActor, actor_arrays, save_actor

ACTION_TOLERANCE = 1e-5
"""Largest difference allowed between the numpy actor's and the model's normalised actions.
The models compute in float32 with their back end's summation order (their hidden layers
already differ from float64 arithmetic by about 1.5e-6); measured worst case over the shipped
agents: 3.8e-6."""


@pytest.mark.slow
@pytest.mark.parametrize("name", ftfc_gym.agents.names())
def test_numpy_actor_matches_the_model_along_a_flight(name):
    model = ftfc_gym.agents.load(name)
    actor = NumpyActor.load(agent_path(name).with_name("actor.npz"))
    scenario = "nominal-attitude" if "attitude" in name else "nominal"
    env = gym.make(ftfc_gym.agents.env_id(name),
                   **{**ftfc_gym.agents.env_kwargs(name, scenario=scenario), "duration_s": 3.0})
    obs, _ = env.reset(seed=1)
    for _ in range(100):
        a_model, _ = model.predict(obs, deterministic=True)
        a_numpy, _ = actor.predict(obs)
        assert a_numpy.dtype == np.float32 and a_numpy.shape == a_model.shape
        np.testing.assert_allclose(a_numpy, a_model, rtol=0, atol=ACTION_TOLERANCE)
        obs, _, terminated, truncated, _ = env.step(a_model)
        if terminated or truncated:  # 3 s: 30 steps at the attitude agent's 0.1-s step
            break
    batch = np.stack([obs, obs])
    np.testing.assert_array_equal(actor.act(batch), np.stack([actor.act(obs)] * 2))
    np.testing.assert_array_equal(actor_arrays(model).weights[0], actor.weights[0])


def _actor(squash: bool = True) -> NumpyActor:
    rng = np.random.default_rng(0)
    w = (rng.normal(size=(5, 4)).astype(np.float32), rng.normal(size=(4, 2)).astype(np.float32))
    b = (np.zeros(4, np.float32), np.ones(2, np.float32))
    return NumpyActor(w, b, "relu", squash, -np.ones(2, np.float32), np.ones(2, np.float32))


def test_round_trip_and_the_squashed_and_clipped_heads(tmp_path):
    for squash in (True, False):
        actor = _actor(squash)
        path = save_actor(actor, tmp_path / f"a{squash}.npz")
        again = NumpyActor.load(path)
        x = np.linspace(-3.0, 3.0, 5)
        np.testing.assert_array_equal(again.act(x), actor.act(x))
        assert np.all(np.abs(again.act(100.0 * x)) <= 1.0)
    hidden = np.maximum(x @ actor.weights[0] + actor.biases[0], 0.0)
    expected = np.clip(hidden @ actor.weights[1] + actor.biases[1], -1.0, 1.0)
    np.testing.assert_allclose(_actor(False).act(x), expected, rtol=1e-6)


def test_an_actor_file_is_read_without_unpickling(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, format=np.asarray(1), n_layers=np.asarray(1),
             w0=np.array([object()], dtype=object))
    with pytest.raises(ValueError, match="not a numpy actor"):
        NumpyActor.load(path)
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="text.npz"):
        NumpyActor.load(tmp_path / "text.npz")


def test_bad_shapes_and_observations_are_refused():
    actor = _actor()
    with pytest.raises(ValueError, match="takes observations of 5"):
        actor.act(np.zeros(4))
    with pytest.raises(ValueError, match="do not fit"):
        NumpyActor((np.zeros((3, 2), np.float32),), (np.zeros(3, np.float32),), "relu", True,
                   -np.ones(2, np.float32), np.ones(2, np.float32))
    with pytest.raises(ValueError, match="activation"):
        NumpyActor(actor.weights, actor.biases, "gelu", True, actor.low, actor.high)
