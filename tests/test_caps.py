"""CAPS (ftfc_gym.training.caps): the actor update's smoothness terms act, and bad settings are
refused before any training."""

import numpy as np
import pytest

from ftfc_gym.training.caps import CapsConfig


def test_caps_settings_are_checked_by_name():
    assert CapsConfig.from_value({"temporal": 1.0}).to_dict() == {
        "temporal": 1.0, "spatial": 400.0, "sigma": 0.05}
    with pytest.raises(ValueError, match="valid keys"):
        CapsConfig.from_value({"lambda": 1.0})
    with pytest.raises(ValueError, match="sigma"):
        CapsConfig(sigma=0.0)
    with pytest.raises(ValueError, match="temporal"):
        CapsConfig(temporal=float("nan"))
    with pytest.raises(ValueError, match="mapping"):
        CapsConfig.from_value(400)


def test_caps_needs_sbx_sac():
    from ftfc_gym.training.caps import caps_algorithm

    with pytest.raises(ValueError, match="'sac' on backend 'sbx'"):
        caps_algorithm("ppo", "sb3", CapsConfig())


def test_caps_in_a_hyperparameter_entry_reaches_the_settings():
    from ftfc_gym.training.hyperparams import load_settings

    s = load_settings("sac", "ftfc_gym/B747-AttitudeTracking-v1", "sbx",
                      {"caps": {"temporal": 10.0}})
    assert s.caps == CapsConfig(temporal=10.0)
    assert s.to_dict()["caps"]["temporal"] == 10.0
    assert load_settings("sac", "ftfc_gym/B747-AttitudeTracking-v1", "sbx").caps is None
    with pytest.raises(ValueError, match="caps is available"):
        load_settings("td3", "ftfc_gym/B747-AttitudeTracking-v1", "sbx", {"caps": {}})


def _trained_gap(temporal: float, spatial: float) -> tuple[float, float]:
    """The mean distance between the actor's actions on consecutive and on nearby observations
    of a fixed replay buffer, after a few updates with these CAPS weights."""
    import gymnasium as gym
    import jax
    import jax.numpy as jnp

    from ftfc_gym.training.caps import caps_algorithm

    cls = caps_algorithm("sac", "sbx", CapsConfig(temporal=temporal, spatial=spatial,
                                                  sigma=0.5))
    env = gym.make("Pendulum-v1")
    model = cls("MlpPolicy", env, seed=3, learning_starts=10_000, buffer_size=2_000,
                batch_size=64, policy_kwargs={"net_arch": [16, 16]}, learning_rate=3e-3,
                verbose=0)
    model.learn(400)  # fills the buffer (random actions before learning_starts)
    for _ in range(30):
        model.train(gradient_steps=2, batch_size=64)
    n = model.replay_buffer.size()
    obs = jnp.asarray(model.replay_buffer.observations[:n, 0])
    nxt = jnp.asarray(model.replay_buffer.next_observations[:n, 0])
    state = model.policy.actor_state
    mu = np.asarray(state.apply_fn(state.params, obs).mode())
    mu_next = np.asarray(state.apply_fn(state.params, nxt).mode())
    near = obs + 0.5 * jax.random.normal(jax.random.PRNGKey(0), obs.shape)
    mu_near = np.asarray(state.apply_fn(state.params, near).mode())
    env.close()
    return (float(np.linalg.norm(mu - mu_next, axis=-1).mean()),
            float(np.linalg.norm(mu - mu_near, axis=-1).mean()))


@pytest.mark.slow
def test_caps_terms_make_the_actor_smoother_than_sac_alone():
    plain = _trained_gap(0.0, 0.0)
    temporal = _trained_gap(100.0, 0.0)
    spatial = _trained_gap(0.0, 100.0)
    assert temporal[0] < 0.5 * plain[0], (plain, temporal)
    assert spatial[1] < 0.5 * plain[1], (plain, spatial)
