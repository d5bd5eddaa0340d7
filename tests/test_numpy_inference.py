"""A shipped agent flies through ``make_policy`` with torch and JAX blocked from import, and
its actions are the SB3/SBX model's (within float32 rounding) on the same observations."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

from ftfc_gym.controllers.agents import AGENTS, agent_path, shipped_contract
from ftfc_gym.controllers.rl.policy import check_checkpoint, load_checked

pytestmark = pytest.mark.slow  # a subprocess, and the model loads JAX or torch here

_CHILD = textwrap.dedent("""
    import importlib.abc, json, sys

    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("torch", "jax", "jaxlib", "flax", "sbx",
                                      "stable_baselines3", "sb3_contrib"):
                raise ImportError(f"blocked: {name}")
            return None

    sys.meta_path.insert(0, Block())
    import gymnasium as gym
    import ftfc_gym

    from ftfc_gym.controllers.agents import shipped_contract

    name, env_id, fdi = sys.argv[1], sys.argv[2], sys.argv[3]
    env = gym.make(env_id, fdi_mode=fdi, **shipped_contract(name))
    policy = ftfc_gym.make_policy(name, env)
    obs, _ = env.reset(seed=11)
    observations, actions = [], []
    for _ in range(20):
        action, _ = policy.predict(obs)
        observations.append({k: v.tolist() for k, v in obs.items()})
        actions.append(action.tolist())
        obs, *_ = env.step(action)
    blocked = sorted(m for m in sys.modules
                     if m.split(".")[0] in ("torch", "jax", "sbx", "stable_baselines3"))
    print(json.dumps({"observations": observations, "actions": actions, "blocked": blocked}))
""")


@pytest.mark.parametrize("name", ["sac-rate-faults", "ppo-rate", "sac-attitude"])
def test_make_policy_flies_without_torch_or_jax_and_matches_the_model(name):
    recipe = AGENTS[name]
    fdi = str(recipe.env_kwargs.get("fdi_mode", "oracle"))
    out = subprocess.run([sys.executable, "-c", _CHILD, name, recipe.env_id, fdi],
                         capture_output=True, text=True, timeout=300, check=True)
    data = json.loads(out.stdout.strip().splitlines()[-1])
    assert data["blocked"] == []
    env = gym.make(recipe.env_id, fdi_mode=fdi, **shipped_contract(name))
    try:
        model = load_checked(check_checkpoint(recipe.algorithm, agent_path(name)), env)
        for obs, action in zip(data["observations"], data["actions"], strict=True):
            raw = {k: np.asarray(v, dtype=np.float32) for k, v in obs.items()}
            expected, _ = model.predict(raw)
            np.testing.assert_allclose(np.asarray(action, dtype=np.float32), expected,
                                       rtol=0, atol=2e-5)
    finally:
        env.close()
