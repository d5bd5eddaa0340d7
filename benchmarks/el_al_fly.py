"""Fly a policy through the El Al 1862 approach at falling airspeeds and report where it loses
control (plant version v1, the reconstructed damage).

For each airspeed and flap setting the ``el-al-1862-approach`` scenario is flown with its
condition's airspeed replaced, for a few seeds (light turbulence, so that seeds differ). Loss of
control is any termination (bank, attitude, stall, envelope); an episode holds wings level when
it is not terminated and its bank stays within :data:`WINGS_LEVEL_RAD` after
:data:`SETTLE_S`. ``--start`` chooses how an episode begins: ``trimmed-damaged`` (the
scenario's own, the damaged aircraft trimmed with its damage where it can be) or
``trimmed-healthy`` (the separation strikes a healthy trim at t = 0, so the first seconds are an
upset; the table of ``docs/el-al-1862.md`` labelled so). This is the controller-side counterpart of
``benchmarks/el_al_controllability.py`` (trim alone)::

    PYTHONPATH=. python benchmarks/el_al_fly.py --policy conventional --json el_al_fly.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym

import ftfc_gym  # noqa: F401  (registers the envs)
from ftfc_gym import make_policy
from ftfc_gym.envs.disturbances import Disturbances
from ftfc_gym.envs.scenarios import el_al_approach_condition, get_scenario

ENV_ID = "ftfc_gym/B747-ElAl1862-v1"
SPEEDS_KTS = (300.0, 280.0, 260.0, 240.0, 220.0, 200.0)
FLAPS_DEG = (0.0, 10.0)
SETTLE_S = 30.0
"""The separation strikes at t = 0 on a healthy trim; the bank is judged from here on, s."""
WINGS_LEVEL_RAD = math.radians(10.0)
"""Largest bank after :data:`SETTLE_S` of an episode that holds wings level (project default)."""


def fly(policy: str, vcas_kts: float, flap_deg: float, seed: int, effectors: str = "paper",
        turbulence: str = "light", start: str = "trimmed-damaged") -> dict[str, Any]:
    """One episode of the approach at ``vcas_kts`` (kt) and ``flap_deg`` (deg), begun as
    ``start`` says (``Scenario.start``)."""
    base = get_scenario("el-al-1862-approach")
    sc = base.replace(name=f"el-al-1862-approach-{vcas_kts:g}kt-flaps{flap_deg:g}",
                      condition=el_al_approach_condition(vcas_kts, flap_deg),
                      disturbances=Disturbances(turbulence=turbulence), start=start)
    env = gym.make(ENV_ID, scenario=sc, plant_version="v1", effectors=effectors)
    try:
        pol = make_policy(policy, env)
        obs, _ = env.reset(seed=seed)
        phi_max, phi_late, t = 0.0, 0.0, 0.0
        layout = env.unwrapped.layout
        while True:
            action, _ = pol.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            t += env.unwrapped.control_dt
            phi = abs(layout.channel(obs, "phi"))
            phi_max = max(phi_max, phi)
            if t >= SETTLE_S:
                phi_late = max(phi_late, phi)
            if terminated or truncated:
                break
        return {"vcas_kts": vcas_kts, "flap_deg": flap_deg, "seed": seed,
                "lost_control": bool(terminated), "terminated_by": info.get("terminated_by"),
                "time_s": t, "max_abs_phi_deg": math.degrees(phi_max),
                "max_abs_phi_after_settling_deg": math.degrees(phi_late),
                "wings_level": bool(not terminated and phi_late <= WINGS_LEVEL_RAD)}
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    """Fly the sweep and print one line per episode."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default="conventional")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--effectors", default="paper", choices=("paper", "all"))
    ap.add_argument("--start", default="trimmed-damaged",
                    choices=("trimmed-damaged", "trimmed-healthy"))
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    rows = []
    for flap in FLAPS_DEG:
        for v in SPEEDS_KTS:
            for seed in range(args.seeds):
                r = fly(args.policy, v, flap, seed, args.effectors, start=args.start)
                rows.append(r)
                print(json.dumps(r), file=sys.stderr)
    out = {"policy": args.policy, "plant_version": "v1", "effectors": args.effectors,
           "episodes": rows}
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
