"""The onboard models' error against the plant: the aerodynamic fit against the plant's tables,
the engine model against JSBSim's engine.

Usage (from the repository root)::

    PYTHONPATH=. python benchmarks/onboard_model_error.py [--samples 40] [--seed 0] [--json PATH]

Aerodynamics: for plant versions v0 and v1, the total coefficients of
:class:`~ftfc_gym.aircraft.onboard_fit.OnboardFit` against those of the plant's build-up
(:class:`~ftfc_gym.aircraft.aero_model.AeroModel`, which agrees with the JSBSim FDM to rounding)
at ``--samples`` seeded random states per flight point: angle of attack -2 to 12 deg (body
axis), sideslip -5 to 5 deg, body rates within +-0.1 rad/s, alpha-dot within +-0.05 rad/s and
every surface anywhere in its travel (spoilers 0 to a third of theirs), at the flight points
FC1-FC10 and El Al 1862 (their Mach, altitude, flaps and gear) and 60 seeded random points of the
fit's envelope (:data:`~ftfc_gym.aircraft.onboard_fit.FIT_ENVELOPE`: 40 clean, 20 with flaps
out). Per coefficient (lift, drag, side force in stability axes; pitching, rolling and yawing
moment, body axes, about 0.25 MAC) the RMS and the worst error, over all points and per
flight condition.

Engines: JSBSim's turbine (the FDM's ``JT9D-3``) at FC2, FC5, FC6, FC7, FC9 and FC10, the
aircraft frozen at its trim state (JSBSim's integrators off) and the four throttles at fixed
settings for 25 s, so that N1 and the thrust settle; the thrust of
:class:`~ftfc_gym.aircraft.engine_model.EngineModel` from the settled N1, Mach and altitude
against JSBSim's, in kN and as a fraction of the rated static thrust.

Controllers (``--fly``): ``ndi-mpc`` and ``indi`` flown on :data:`FLY_SCENARIOS` for
``--seeds`` seeds each, in the campaign disturbances (light turbulence, sensor noise), in three
variants: ``plant-tables`` (the plant's tables and the true thrust), ``fit`` (the fit and the true
thrust) and ``fit+n1`` (the fit, and the engine model on N1: the observation's ``state`` key
without the privileged ``thrust_k`` and ``alphadot`` channels and with ``n1_1`` .. ``n1_4``
appended, :class:`N1Observation`). Per variant and scenario: episodes passed, survived, and the
mean nMAE.

Prints the tables and writes them as JSON (default ``benchmarks/results/onboard_model_error.json``;
``--json ''`` writes none). The numbers are stated in ``docs/onboard-model.md``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ftfc_gym.aircraft.aero_model import AeroModel
from ftfc_gym.aircraft.atmosphere import isa, speed_of_sound
from ftfc_gym.aircraft.conditions import CONDITIONS, get_condition
from ftfc_gym.aircraft.effectors import EFFECTORS
from ftfc_gym.aircraft.engine_model import EngineModel
from ftfc_gym.aircraft.geometry import FT
from ftfc_gym.aircraft.onboard_fit import FIT_ENVELOPE, OnboardFit
from ftfc_gym.envs.layout import ObservationLayout

AXES = ("CL", "CD", "CY", "Cm", "Cl", "Cn")
ENGINE_CONDITIONS = ("FC2", "FC5", "FC6", "FC7", "FC9", "FC10")
THROTTLES = ((0.0, 0.25, 0.5, 0.75), (1.0, 0.9, 0.6, 0.4))
SETTLE_S = 25.0
_DEG = math.pi / 180.0
FLY_SCENARIOS = ("nominal", "nominal-attitude", "uncertain-aero", "engine-failure",
                 "rudder-hardover", "rudder-hardover-fc8", "hydraulic-loss-1-4-fc6")
FLY_POLICIES = ("ndi-mpc", "indi")
VARIANTS = ("plant-tables", "fit", "fit+n1")
_PRIVILEGED = ("thrust_1", "thrust_2", "thrust_3", "thrust_4", "alphadot")


def flight_points(seed: int) -> list[tuple[str, float, float, float, bool]]:
    """(name, Mach, altitude ft, flap deg, gear down) of the catalogue conditions and seeded
    random points of the fit's envelope."""
    pts = []
    for name in CONDITIONS:
        fc = get_condition(name)
        mach = fc.mach if fc.mach is not None else fc.mach_number
        pts.append((name, float(mach), float(fc.altitude_ft), float(fc.flap_deg),
                    bool(fc.gear_down)))
    rng = np.random.default_rng(seed)
    env = FIT_ENVELOPE
    for k in range(40):
        pts.append((f"clean-{k}", float(rng.uniform(*env.clean_mach)),
                    float(rng.uniform(*env.clean_altitude_ft)), 0.0, False))
    for k in range(20):
        pts.append((f"flaps-{k}", float(rng.uniform(*env.flap_mach)),
                    float(rng.uniform(*env.flap_altitude_ft)), float(rng.uniform(*env.flap_deg)),
                    bool(rng.integers(2))))
    return pts


def _random_state(rng: np.random.Generator, flap_deg: float, gear: bool) -> dict[str, Any]:
    pos = np.zeros(len(EFFECTORS))
    for e in EFFECTORS:
        if e.group == "flap":
            pos[e.index] = flap_deg * _DEG
        elif e.group == "gear":
            pos[e.index] = 1.0 if gear else 0.0
        elif e.group == "spoiler":
            pos[e.index] = rng.uniform(0.0, e.max_value / 3.0)
        elif e.group != "engine":
            pos[e.index] = rng.uniform(e.min_value, e.max_value)
    return dict(alpha=rng.uniform(-2.0, 12.0) * _DEG, beta=rng.uniform(-5.0, 5.0) * _DEG,
                alphadot=rng.uniform(-0.05, 0.05), pqr=rng.uniform(-0.1, 0.1, 3), positions=pos)


def aero_errors(version: str, samples: int, seed: int) -> dict[str, Any]:
    """RMS and worst error per coefficient of the fit against the plant's build-up."""
    plant, fit = AeroModel(plant_version=version), OnboardFit(version)
    rng = np.random.default_rng(seed + 1)
    per_point: dict[str, dict[str, float]] = {}
    all_err = []
    all_ref = []
    for name, mach, alt_ft, flap, gear in flight_points(seed):
        h = alt_ft * FT
        vtas = mach * speed_of_sound(h)
        qbar = 0.5 * isa(h)[2] * vtas * vtas
        errs = []
        for _ in range(samples):
            st = _random_state(rng, flap, gear)
            kw = dict(mach=mach, altitude_m=h, qbar_pa=qbar, vtas=vtas, **st)
            a, b = plant.coefficients(**kw), fit.coefficients(**kw)
            ref = [getattr(a, n) for n in AXES]
            errs.append([getattr(b, n) - r for n, r in zip(AXES, ref, strict=True)])
            all_ref.append(ref)
        e = np.array(errs)
        all_err.append(e)
        per_point[name] = {n: float(np.sqrt(np.mean(e[:, i] ** 2))) for i, n in enumerate(AXES)}
    e = np.concatenate(all_err)
    ref = np.array(all_ref)
    return {
        "rms": {n: float(np.sqrt(np.mean(e[:, i] ** 2))) for i, n in enumerate(AXES)},
        "worst": {n: float(np.max(np.abs(e[:, i]))) for i, n in enumerate(AXES)},
        "rms_of_plant_value": {n: float(np.sqrt(np.mean(ref[:, i] ** 2)))
                               for i, n in enumerate(AXES)},
        "rms_per_condition": {k: v for k, v in per_point.items() if k in CONDITIONS},
        "samples": int(e.shape[0]),
    }


def engine_errors() -> dict[str, Any]:
    """The engine model's thrust against JSBSim's at settled N1 (see the module docstring)."""
    from ftfc_gym.aircraft.plant import STATE_INDEX, Plant

    model = EngineModel()
    rows = []
    for fc in ENGINE_CONDITIONS:
        for throttles in THROTTLES:
            plant = Plant(dt=1.0 / 120.0)
            plant.trim(fc)
            fdm = plant.fdm
            for part in ("rate/rotational", "rate/translational", "position/rotational",
                         "position/translational"):
                fdm[f"simulation/integrator/{part}"] = 0  # the aircraft stays at its trim
            for k, t in enumerate(throttles, start=1):
                plant.set_command(f"engine_{k}", t)
            plant.step(int(SETTLE_S / plant.dt))
            st, x = plant.state(), plant.read_state()
            mach, alt = float(x[STATE_INDEX["mach"]]), float(x[STATE_INDEX["altitude"]])
            est = model.thrust(st.engine_n1, mach, alt)
            for k in range(4):
                rows.append({"condition": fc, "mach": mach, "altitude_m": alt,
                             "throttle": throttles[k], "n1_pct": float(st.engine_n1[k]),
                             "jsbsim_kn": float(st.engine_thrust[k]) / 1e3,
                             "model_kn": float(est[k]) / 1e3})
    rated = model.rating.thrust_n / 1e3
    err = np.array([r["model_kn"] - r["jsbsim_kn"] for r in rows])
    return {"rated_kn": rated, "points": rows,
            "rms_kn": float(np.sqrt(np.mean(err**2))), "worst_kn": float(np.max(np.abs(err))),
            "rms_of_rated": float(np.sqrt(np.mean(err**2)) / rated),
            "worst_of_rated": float(np.max(np.abs(err)) / rated)}


class N1Observation(gym.ObservationWrapper):
    """Make a ftfc-gym env's observation follow the sensor-only ``state`` contract for the
    engines: drop the privileged ``thrust_k`` and ``alphadot`` channels, append each engine's
    N1 (percent, JSBSim's ``propulsion/engine[i]/n1``, noise free). Exposes the changed
    ``layout`` for the controllers' readers.

    Args:
        env: a ftfc-gym env (``gym.make``).
    """

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        lay = env.unwrapped.layout
        state = lay.keys["state"]
        self._keep = np.array([i for i, c in enumerate(state) if c not in _PRIVILEGED])
        n1 = tuple(f"n1_{k}" for k in range(1, 5))
        keys = {**lay.keys, "state": tuple(state[i] for i in self._keep) + n1}
        low = {**lay.low, "state": np.concatenate([lay.low["state"][self._keep], np.zeros(4)])}
        high = {**lay.high, "state": np.concatenate([lay.high["state"][self._keep],
                                                     np.full(4, 120.0)])}
        self.layout = ObservationLayout(keys, {**lay.units, **dict.fromkeys(n1, "%")}, low,
                                        high)
        spaces = dict(env.observation_space.spaces)
        spaces["state"] = gym.spaces.Box(low["state"].astype(np.float32),
                                         high["state"].astype(np.float32))
        self.observation_space = gym.spaces.Dict(spaces)

    def observation(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The observation with the privileged channels dropped and N1 appended."""
        fdm = self.env.unwrapped.plant.fdm
        n1 = [fdm[f"propulsion/engine[{k}]/n1"] for k in range(4)]
        state = np.concatenate([observation["state"][self._keep], n1]).astype(np.float32)
        return {**observation, "state": state}


def fly_one(policy: str, variant: str, scenario: str, seed: int) -> dict[str, Any]:
    """One seeded campaign episode of ``policy`` in ``variant`` (see the module docstring)."""
    from ftfc_gym.assessment import assess
    from ftfc_gym.evaluation.compare import campaign_env_kwargs, default_env_id
    from ftfc_gym.evaluation.episode import assessment_limits, assessment_task, make_env
    from ftfc_gym.evaluation.policies import make_policy

    env = make_env(default_env_id(scenario), scenario, campaign_env_kwargs({}, True))
    if variant == "fit+n1":
        env = N1Observation(env)
    try:
        model = "plant-tables" if variant == "plant-tables" else "fit"
        pol = make_policy(policy, env, {"onboard_model": model})
        obs, _ = env.reset(seed=seed)
        pol.reset()
        start = np.ones((1,), dtype=bool)
        done = False
        while not done:
            a, _ = pol.predict(obs, state=None, episode_start=start, deterministic=True)
            start = np.zeros((1,), dtype=bool)
            obs, _, term, trunc, _ = env.step(a)
            done = term or trunc
        rep = assess(env.unwrapped.trajectory(), assessment_task(env),
                     limits=assessment_limits(env))
    finally:
        env.close()
    return {"policy": policy, "variant": variant, "scenario": scenario, "seed": seed,
            "passed": bool(rep.passed), "survived": bool(rep.metrics["survived"]),
            "nmae_mean": float(rep.metrics["nmae_mean"]),
            "failed": [c.name for c in rep.criteria if not c.passed]}


def fly(seeds: int, scenarios: tuple[str, ...] = FLY_SCENARIOS) -> list[dict[str, Any]]:
    """Every policy, variant, scenario and seed of ``--fly``."""
    rows = []
    for policy in FLY_POLICIES:
        for scenario in scenarios:
            for variant in VARIANTS:
                for seed in range(seeds):
                    rows.append(fly_one(policy, variant, scenario, seed))
                    r = rows[-1]
                    print(f"  {policy:8s} {scenario:18s} {variant:13s} seed {seed}: passed "
                          f"{r['passed']} {r['failed']}, nMAE {r['nmae_mean']:.4f}", flush=True)
    return rows


def format_flights(rows: list[dict[str, Any]]) -> str:
    """Passed / survived episodes and mean nMAE per policy, scenario and variant."""
    lines = ["controllers: episodes passed / survived (of n), mean nMAE",
             f"{'policy':9s}{'scenario':19s}" + "".join(f"{v:>24s}" for v in VARIANTS)]
    for policy in FLY_POLICIES:
        for scenario in dict.fromkeys(r["scenario"] for r in rows):
            cells = []
            for v in VARIANTS:
                sel = [r for r in rows if (r["policy"], r["scenario"], r["variant"]) ==
                       (policy, scenario, v)]
                if not sel:
                    cells.append(f"{'-':>24s}")
                    continue
                nmae = float(np.mean([r["nmae_mean"] for r in sel]))
                cells.append(f"{sum(r['passed'] for r in sel)}/{sum(r['survived'] for r in sel)}"
                             f" of {len(sel)}, {nmae:.4f}".rjust(24))
            lines.append(f"{policy:9s}{scenario:19s}" + "".join(cells))
    return "\n".join(lines)


def format_tables(result: dict[str, Any]) -> str:
    """The two tables as text."""
    lines = ["aerodynamic fit against the plant's tables (RMS / worst error, dimensionless)",
             f"{'version':8s}" + "".join(f"{n:>20s}" for n in AXES)]
    for v in ("v0", "v1"):
        a = result["aero"][v]
        lines.append(f"{v:8s}" + "".join(f"{a['rms'][n]:>10.2e}/{a['worst'][n]:<9.2e}"
                                         for n in AXES))
    lines.append(f"{'plant rms':8s}" + "".join(
        f"{result['aero']['v0']['rms_of_plant_value'][n]:>20.3g}" for n in AXES))
    eng = result["engine"]
    lines += ["", f"engine model against JSBSim (rated static thrust {eng['rated_kn']:.1f} kN)",
              f"{'cond':6s}{'Mach':>7s}{'alt m':>8s}{'thr':>6s}{'N1 %':>7s}{'JSBSim kN':>11s}"
              f"{'model kN':>10s}"]
    for r in eng["points"]:
        lines.append(f"{r['condition']:6s}{r['mach']:7.3f}{r['altitude_m']:8.0f}"
                     f"{r['throttle']:6.2f}{r['n1_pct']:7.1f}{r['jsbsim_kn']:11.1f}"
                     f"{r['model_kn']:10.1f}")
    lines.append(f"RMS error {eng['rms_kn']:.1f} kN ({100 * eng['rms_of_rated']:.1f} % of rated), "
                 f"worst {eng['worst_kn']:.1f} kN ({100 * eng['worst_of_rated']:.1f} %)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Measure, print and write the errors."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=40, help="random states per point")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default="benchmarks/results/onboard_model_error.json")
    parser.add_argument("--fly", action="store_true", help="also fly the controllers")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per flight (--fly)")
    parser.add_argument("--only-fly", action="store_true", help="fly, skip the model errors")
    parser.add_argument("--scenarios", default=",".join(FLY_SCENARIOS),
                        help="comma-separated scenarios to fly (--fly)")
    args = parser.parse_args(argv)
    if args.samples < 1 or args.seeds < 1:
        parser.error(f"--samples and --seeds must be >= 1, got {args.samples}, {args.seeds}")
    result: dict[str, Any] = {"samples_per_point": args.samples, "seed": args.seed}
    if not args.only_fly:
        result["aero"] = {v: aero_errors(v, args.samples, args.seed) for v in ("v0", "v1")}
        result["engine"] = engine_errors()
        print(format_tables(result))
    if args.fly or args.only_fly:
        result["flights"] = fly(args.seeds, tuple(args.scenarios.split(",")))
        print(format_flights(result["flights"]))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
