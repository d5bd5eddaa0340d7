"""What the two-step online identification does and buys: ``ndi-mpc-id`` against ``ndi-mpc``.

Measurements (seeded; every flight in the evaluation campaigns' regime, light turbulence and
white sensor noise, the steady flight of 4 in calm air; the policies' default onboard model,
the low-order fit; reported on seeds the defaults were not tuned on: tuning used seeds 0-4,
the report uses 100-109 unless told otherwise):

1. **Step 1, state reconstruction** (plant-level harness, so that the truth and the ``nx``
   accelerometer are available before the v1 observation): FC5, an elevator doublet and two
   bank reversals, 60 s; per seed a bias drawn for every IMU channel from the sensor model's
   bias standard deviations (times 3, so that they stand out of the noise) and seeded white
   noise. Reported: the RMS error of the reconstructed alpha, beta, airspeed and pitch
   against the raw sensors', and the error of each estimated bias.
2. **Step 2, coefficient convergence** on ``uncertain-aero``: the identified Cm increments
   (alpha, q, elevator) at the end of the flight against their truth, the plant's derivative
   (the drawn factor times the tables') less the onboard model's (the low-order fit by
   default), and the time after which each stays within 10 % of its final value.
3. **Controller comparison**: ``ndi-mpc-id`` against ``ndi-mpc`` on ``uncertain-aero``,
   ``cg-aft``, ``icing`` and the blind fault ``blind-elevator-loe``: mean nMAE (mean over p,
   q, r) and the number of flights that pass the assessment.
4. **Excitation**: a doublet at 2 s, 120 s of steady flight, a doublet at 130 s: every standard
   deviation stays at or below its prior, no Cm increment moves during the steady flight (from
   :data:`STEADY_FROM_S`; held by the excitation gate), the second doublet is tracked as the
   first.
5. **Cost**: median wall time of one ``predict`` of ``ndi-mpc-id`` against ``ndi-mpc``, the two
   stepped in lock-step on two envs (a timing: measured here, never asserted in tests).

Writes figures and ``identification.json``::

    .venv/bin/python benchmarks/identification.py --out benchmarks/results
    .venv/bin/python benchmarks/identification.py --seeds 100 --scenarios cg-aft
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402

import ftfc_gym.envs  # noqa: E402,F401  (registers the IDs)
from ftfc_gym.aircraft.aero_model import SCHEDULE_NAMES, AeroModel  # noqa: E402
from ftfc_gym.assessment import assess  # noqa: E402
from ftfc_gym.assessment.metrics import (  # noqa: E402
    nmae,
    nmae_floor,
    relative_settling_time,  # noqa: E402
    summary_metrics,
)
from ftfc_gym.controllers.adaptive.ekf import (  # noqa: E402
    STATE_NAMES,
    StateReconstructor,
    sensor_std_from_noise_config,
)
from ftfc_gym.controllers.adaptive.identification import AXES, PARAMETER_NAMES  # noqa: E402
from ftfc_gym.controllers.registry import make_policy  # noqa: E402
from ftfc_gym.envs.disturbances import Disturbances  # noqa: E402
from ftfc_gym.envs.scenarios import (  # noqa: E402
    BLIND_LOE_REMAINING,
    FAULT_ONSET_S,
    Scenario,
    doublet_twice,
)
from ftfc_gym.evaluation.compare import campaign_env_kwargs  # noqa: E402
from ftfc_gym.evaluation.episode import assessment_limits, assessment_task  # noqa: E402

ENV_ID = "ftfc_gym/B747-RateTracking-v1"
CAMPAIGN: dict[str, Any] = campaign_env_kwargs(None)
"""The regime every flight here is flown in, the evaluation campaigns' (light turbulence,
white sensor noise on every measured channel, surface positions included, no per-episode
bias on the state channels); the steady flight of measurement 4 is flown in calm air."""
BASE, IDENT = "ndi-mpc", "ndi-mpc-id"
REPORT_SEEDS: tuple[int, ...] = tuple(range(100, 110))
TUNING_SEEDS: tuple[int, ...] = tuple(range(5))
SCENARIOS: tuple[str, ...] = ("uncertain-aero", "cg-aft", "icing", "blind-elevator-loe")
BLIND: tuple[str, ...] = ("elevator-loe-70", "aileron-loe-30-roll", "elevator-stuck")
"""Catalogue faults flown blind (``fdi_mode="none"``: no FDI report, the identification is the
only thing that can notice them): the larger elevator loss, an aileron loss and a stuck pair
of elevators (``blind-elevator-loe`` is blind by itself)."""
CONVERGED = 0.10
CRUISE_S = 120.0
STEADY_FROM_S = 20.0
"""Start of the steady flight of measurement 4, s: 10 s after the first doublet ends (at
10 s). On plant v1 the flight is not steady before: the stabiliser trims until about 14.5 s
and the elevators follow it until about 16 s, a manoeuvre the gate rightly learns from."""
PLANT_VERSION = "v1"
DOUBLET_RATIO = 1.10
BIAS_SCALE = 3.0
_DEG = math.pi / 180.0
_CM = {n: PARAMETER_NAMES.index(f"Cm.{n}") for n in ("bias", "alpha", "q", "elevator")}


def fly(policy: str, scenario: Any, seed: int, config: Any = None,
        duration_s: float | None = None, **env_kwargs: Any) -> dict[str, Any]:
    """One episode in the campaigns' regime (:data:`CAMPAIGN`; ``env_kwargs`` win):
    trajectory, metrics, assessment, identification history (``-id``)."""
    kwargs = {**CAMPAIGN, **env_kwargs}
    env = gym.make(ENV_ID, scenario=scenario, duration_s=duration_s, **kwargs)
    try:
        pol = make_policy(policy, env, config)
        obs, _ = env.reset(seed=seed)
        pol.reset()
        done = False
        while not done:
            action, _ = pol.predict(obs)
            obs, _, term, trunc, _ = env.step(action)
            done = term or trunc
        u = env.unwrapped
        traj = u.trajectory()
        report = assess(traj, assessment_task(env), limits=assessment_limits(env))
        out = {"traj": traj, "metrics": summary_metrics(traj), "survived": traj.survived,
               "passed": bool(report.passed),
               "perturbation": (None if u.aero_perturbation is None
                                else u.aero_perturbation.to_dict())}
        if hasattr(pol, "identifiers"):
            ident = pol.identifiers[0]
            out["history"] = ident.history()
            out["identification"] = pol.identification[0]
            out["derivatives"] = ident.group_derivatives()
            out["prior_std"] = ident.prior_std()
            nominal, _ = pol.contexts[0].last_models
            out["schedule"] = dict(zip(SCHEDULE_NAMES, nominal.schedule.tolist(), strict=True))
        return out
    finally:
        env.close()


def _q_nmae(traj: Any, t0: float, t1: float = np.inf) -> float:
    t = traj.time
    sel = (t >= t0) & (t < t1)
    return nmae(traj.channel("ref/q")[sel], traj.channel("q")[sel], nmae_floor("q"))


def _nmae_after(traj: Any, t0: float) -> float:
    """Mean over p, q, r of the nMAE from ``t0`` on."""
    sel = traj.time >= t0
    return float(np.mean([nmae(traj.channel(f"ref/{c}")[sel], traj.channel(c)[sel],
                               nmae_floor(c)) for c in "pqr"]))


# --- 1. step 1 on the plant ------------------------------------------------------------------
_CHANNELS = ("p", "q", "r", "nx", "ny", "nz", "vtas", "alpha", "beta", "phi", "theta")


def plant_flight(duration_s: float = 60.0, dt: float = 0.02) -> np.ndarray:
    """FC5: elevator doublet at 2 s, bank reversals at 10 s and 30 s; rows of
    :data:`_CHANNELS` plus altitude (truth; JSBSim's ``accelerations/Nx`` as the nx channel)."""
    from ftfc_gym.aircraft.effectors import effector
    from ftfc_gym.aircraft.plant import STATE_INDEX, Plant

    plant = Plant()
    pos0 = plant.trim("FC5").positions.copy()
    elev = [effector(f"elevator_{s}_{p}").index for s in ("left", "right")
            for p in ("inboard", "outboard")]
    ail_l = [effector(f"aileron_left_{p}").index for p in ("inboard", "outboard")]
    ail_r = [effector(f"aileron_right_{p}").index for p in ("inboard", "outboard")]
    rows = []
    for k in range(int(round(duration_s / dt))):
        t = k * dt
        pos = pos0.copy()
        if 2.0 <= t < 4.0:
            pos[elev] -= 2.0 * _DEG
        elif 4.0 <= t < 6.0:
            pos[elev] += 2.0 * _DEG
        for lo, sign in ((10.0, 1.0), (30.0, -1.0)):
            if lo <= t < lo + 3.0:
                pos[ail_l] += sign * 10.0 * _DEG
                pos[ail_r] -= sign * 10.0 * _DEG
        plant.set_commands(pos)
        plant.step(int(round(dt / plant.dt)))
        x = plant.read_state()
        rows.append([x[STATE_INDEX[c]] for c in ("p", "q", "r")]
                    + [plant["accelerations/Nx"], x[STATE_INDEX["ny"]], x[STATE_INDEX["nz"]]]
                    + [x[STATE_INDEX[c]] for c in ("vtas", "alpha", "beta", "phi", "theta",
                                                   "altitude")])
    return np.array(rows)


def _run_ekf(data: np.ndarray, dt: float) -> tuple[StateReconstructor, np.ndarray]:
    ekf = StateReconstructor(dt)
    ekf.start(data[0, :3], data[0, 3:6], data[0, 6:9], data[0, 9:11])
    out = []
    for row in data[1:]:
        ekf.step(row[:3], row[3:6], row[6:9], row[9:11], row[11])
        out.append(ekf.x.copy())
    return ekf, np.array(out)


def ekf_accuracy(seeds: Sequence[int] = REPORT_SEEDS, dt: float = 0.02) -> dict[str, Any]:
    """Measurement 1 over ``seeds``."""
    truth = plant_flight(dt=dt)
    clean, _ = _run_ekf(truth, dt)  # what the kinematics leave out (the Earth's rotation)
    noise, bias_std = sensor_std_from_noise_config()
    rows = []
    tail = slice(int(10.0 / dt), None)
    for seed in seeds:
        rng = np.random.default_rng(seed)
        bias = {c: BIAS_SCALE * bias_std[c] * float(rng.normal()) for c in _CHANNELS[:6]}
        data = truth.copy()
        for i, c in enumerate(_CHANNELS):
            data[:, i] += bias.get(c, 0.0) + noise[c] * rng.normal(size=len(data))
        ekf, x = _run_ekf(data, dt)
        u, v, w = x[:, 0], x[:, 1], x[:, 2]
        vt = np.sqrt(u * u + v * v + w * w)
        recon = {"vtas": vt, "alpha": np.arctan2(w, u), "beta": np.arcsin(v / vt),
                 "theta": x[:, 4]}
        row: dict[str, Any] = {"seed": int(seed)}
        for c, est in recon.items():
            i = _CHANNELS.index(c)
            ref = truth[1:, i][tail]
            row[f"rms_{c}_ekf"] = float(np.sqrt(np.mean((est[tail] - ref) ** 2)))
            row[f"rms_{c}_sensor"] = float(np.sqrt(np.mean((data[1:, i][tail] - ref) ** 2)))
        d = ekf.x - clean.x
        for c in _CHANNELS[:6]:
            row[f"bias_{c}"] = bias[c]
            row[f"bias_{c}_error"] = float(d[STATE_NAMES.index(f"b_{c}")] - bias[c])
        rows.append(row)

    def rms(key: str) -> float:
        return float(np.sqrt(np.mean([r[key] ** 2 for r in rows])))

    summary = {c: {"ekf": rms(f"rms_{c}_ekf"), "sensor": rms(f"rms_{c}_sensor")}
               for c in ("vtas", "alpha", "beta", "theta")}
    biases = {c: {"rms_injected": rms(f"bias_{c}"), "rms_error": rms(f"bias_{c}_error")}
              for c in _CHANNELS[:6]}
    return {"rows": rows, "reconstruction": summary, "biases": biases,
            "bias_scale": BIAS_SCALE,
            "clean_run_biases": dict(zip(STATE_NAMES[5:], clean.x[5:].tolist(), strict=True))}


# --- 2 and 3. the controllers ----------------------------------------------------------------
def _onboard(flight: dict[str, Any]) -> dict[str, float]:
    """The onboard model's Cm derivatives at the last sample (per rad, per unit q c/2V, per
    rad of mean elevator)."""
    s, d = flight["schedule"], flight["derivatives"]
    return {"alpha": s["Cma"], "q": s["Cmq"], "elevator": d["Cm.elevator"]}


def _tables(flight: dict[str, Any]) -> dict[str, float]:
    """The plant tables' Cm derivatives at the flight's last true state (the units of
    :func:`_onboard`). The elevator group's derivative is the onboard model's scaled by the
    ratio of ``Cmde`` times the summed panel shares, the tables' over the onboard model's."""
    traj, s, d = flight["traj"], flight["schedule"], flight["derivatives"]
    last = {c: float(traj.channel(c)[-1]) for c in ("mach", "altitude", "qbar", "alpha",
                                                    "flap")}
    tab = dict(zip(SCHEDULE_NAMES, AeroModel(plant_version=PLANT_VERSION).schedule(
        last["mach"], last["altitude"], last["qbar"], math.degrees(last["flap"]),
        last["alpha"]).tolist(), strict=True))

    def power(x: dict[str, float]) -> float:
        return x["Cmde"] * (x["elevator-inboard-share"] + x["elevator-outboard-share"])

    return {"alpha": tab["Cma"], "q": tab["Cmq"],
            "elevator": d["Cm.elevator"] * power(tab) / power(s)}


def _truth_increments(flight: dict[str, Any]) -> dict[str, float] | None:
    """What the identified Cm increments should be: the plant's derivative (the drawn factor
    times the tables') less the onboard model's (the fit's, by default)."""
    pert = flight["perturbation"]
    if pert is None or "factors" not in pert:
        return None
    f, t, o = pert["factors"], _tables(flight), _onboard(flight)
    return {"alpha": f.get("Cma", 1.0) * t["alpha"] - o["alpha"],
            "q": f.get("Cmq", 1.0) * t["q"] - o["q"],
            "elevator": f.get("Cmde", 1.0) * t["elevator"] - o["elevator"]}


def compare(scenarios: Sequence[str] = SCENARIOS, seeds: Sequence[int] = REPORT_SEEDS,
            **env_kwargs: Any) -> dict[str, Any]:
    """Measurements 2 and 3: every scenario and seed flown by both policies (``env_kwargs``
    to ``gym.make``, e.g. ``fdi_mode="none"`` for :data:`BLIND`)."""
    out: dict[str, Any] = {}
    for sc in scenarios:
        rows = []
        for seed in seeds:
            a, b = fly(BASE, sc, seed, **env_kwargs), fly(IDENT, sc, seed, **env_kwargs)
            h = b["history"]
            row: dict[str, Any] = {
                "seed": int(seed), "nmae_base": a["metrics"]["nmae_mean"],
                "nmae_id": b["metrics"]["nmae_mean"], "passed_base": a["passed"],
                "passed_id": b["passed"], "survived": bool(a["survived"] and b["survived"]),
                "factors_id": b["identification"]["factors"],
                "estimates": {n: b["identification"]["estimates"][f"Cm.{n}"] for n in _CM},
                "settling_s": {n: relative_settling_time(h["t"], h["values"][:, i], CONVERGED)
                               for n, i in _CM.items()}}
            truth = _truth_increments(b)
            if truth is not None:
                row["truth"] = truth
                tables = _tables(b)
                # the error as a fraction of the tables' derivative (a relative error of the
                # increment itself means nothing for a draw near the tables)
                row["error_over_table"] = {
                    n: abs(row["estimates"][n] - v) / abs(tables[n]) for n, v in truth.items()}
            if sc in BLIND:
                row["nmae_after_onset_base"] = _nmae_after(a["traj"], FAULT_ONSET_S)
                row["nmae_after_onset_id"] = _nmae_after(b["traj"], FAULT_ONSET_S)
            if sc == "blind-elevator-loe":
                row["nmae_q_after_onset_base"] = _q_nmae(a["traj"], FAULT_ONSET_S)
                row["nmae_q_after_onset_id"] = _q_nmae(b["traj"], FAULT_ONSET_S)
                row["elevator_factor_end"] = b["identification"]["factors"]["Cm.elevator"]
                row["truth_factor"] = BLIND_LOE_REMAINING
            rows.append(row)
        base = np.array([r["nmae_base"] for r in rows])
        ident = np.array([r["nmae_id"] for r in rows])
        out[sc] = {"rows": rows, "seeds": [int(s) for s in seeds],
                   "mean_base": float(base.mean()), "mean_id": float(ident.mean()),
                   "worst_ratio": float((ident / base).max()),
                   "best_ratio": float((ident / base).min()),
                   "wins": int(np.sum(ident < base)),
                   "passed_base": int(sum(r["passed_base"] for r in rows)),
                   "passed_id": int(sum(r["passed_id"] for r in rows)),
                   "id_better_in_mean": bool(ident.mean() < base.mean())}
    return out


def excitation_scenario(cruise_s: float = CRUISE_S) -> Scenario:
    """Doublet at 2 s, ``cruise_s`` of steady flight from 10 s, a doublet again, 10 s more."""
    second = 10.0 + cruise_s
    return Scenario(name="steady-cruise", task="rate", condition="FC5",
                    duration_s=second + 10.0, reference=doublet_twice(second),
                    disturbances=Disturbances(sensor_noise=True),
                    description=f"FC5, no fault, pitch-rate doublet at 2 s and {second:g} s, "
                                f"steady flight between; sensor noise on")


def claim_excitation(seed: int = REPORT_SEEDS[0], cruise_s: float = CRUISE_S
                     ) -> tuple[dict[str, Any], dict[str, Any]]:
    """Measurement 4; returns (numbers, the flight for the figure)."""
    b = fly(IDENT, excitation_scenario(cruise_s), seed, turbulence="none")
    h = b["history"]
    second = 10.0 + cruise_s
    steady = (h["t"] >= STEADY_FROM_S) & (h["t"] < second)
    cm = [i for n, i in _CM.items() if n != "bias"]
    v0 = h["values"][np.searchsorted(h["t"], STEADY_FROM_S)]
    drift = np.abs(h["values"][steady][:, cm] - v0[cm])
    rel = float(np.max(drift / b["prior_std"][cm]))
    std_ratio = float(np.max(h["std"] / b["prior_std"]))
    first, again = _q_nmae(b["traj"], 2.0, 10.0), _q_nmae(b["traj"], second, second + 8.0)
    moved = np.flatnonzero(np.any(np.diff(h["values"][:, cm], axis=0) != 0.0, axis=1))
    moved_t = h["t"][1:][moved]
    before = moved_t[moved_t < second]
    gate = h["gate"][steady, AXES.index("Cm")]
    out = {"seed": seed, "cruise_s": cruise_s, "max_std_over_prior": std_ratio,
           "steady_from_s": STEADY_FROM_S,
           "max_cm_gate_ratio_steady": float(gate.max()),
           "median_cm_gate_ratio_steady": float(np.median(gate)),
           "last_cm_update_before_second_doublet_s": (float(before[-1]) if before.size
                                                      else None),
           "covariance_bounded": bool(std_ratio <= 1.0 + 1e-9),
           "max_cm_drift_over_prior_std": rel, "held": bool(rel <= 0.05),
           "nmae_q_first_doublet": first, "nmae_q_doublet_after_cruise": again,
           "doublet_ratio": again / first, "target_doublet_ratio": DOUBLET_RATIO,
           "tracked_as_well": bool(again / first <= DOUBLET_RATIO),
           "survived": bool(b["survived"])}
    return out, {"id": b}


def claim_cost(seed: int = REPORT_SEEDS[0], steps: int = 500,
               scenario: str = "uncertain-aero") -> dict[str, Any]:
    """Measurement 5: the two policies stepped in lock-step, median predict wall time (s)."""
    envs = [gym.make(ENV_ID, scenario=scenario, **CAMPAIGN) for _ in range(2)]
    try:
        pols = [make_policy(BASE, envs[0]), make_policy(IDENT, envs[1])]
        obs = [e.reset(seed=seed)[0] for e in envs]
        times = np.zeros((steps, 2))
        for k in range(steps):
            for j in (0, 1) if k % 2 == 0 else (1, 0):  # alternate who goes first
                t0 = time.perf_counter()
                action, _ = pols[j].predict(obs[j])
                times[k, j] = time.perf_counter() - t0
                obs[j], _, term, trunc, _ = envs[j].step(action)
                if term or trunc:
                    obs[j] = envs[j].reset(seed=seed)[0]
                    pols[j].reset()
        med = np.median(times[10:], axis=0)
        return {"steps": steps, "median_step_s_base": float(med[0]),
                "median_step_s_id": float(med[1]), "ratio": float(med[1] / med[0]),
                "note": "one run, 2 cores shared with other work"}
    finally:
        for e in envs:
            e.close()


# --- figures and report ------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_comparison(result: dict[str, Any], path: Path) -> None:
    """Mean nMAE per scenario and policy (bars) with the per-seed values (dots)."""
    plt = _plt()
    names = list(result)
    fig, ax = plt.subplots(figsize=(7, 3.4))
    x = np.arange(len(names))
    for off, key, label in ((-0.2, "nmae_base", BASE), (0.2, "nmae_id", IDENT)):
        vals = [[100 * r[key] for r in result[n]["rows"]] for n in names]
        ax.bar(x + off, [np.mean(v) for v in vals], 0.4, label=label, alpha=0.7)
        for i, v in enumerate(vals):
            ax.plot(np.full(len(v), x[i] + off), v, "k.", ms=3)
    ax.set_xticks(x, names)
    ax.set_ylabel("mean nMAE p, q, r [%]")
    seeds = result[names[0]]["seeds"]
    ax.set_title(f"seeds {seeds[0]}-{seeds[-1]} (not tuned on), sensor noise on")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def figure_blind_loe(seed: int, path: Path) -> dict[str, Any]:
    """q and the implied elevator factor on ``blind-elevator-loe``; returns the numbers."""
    plt = _plt()
    a, b = fly(BASE, "blind-elevator-loe", seed), fly(IDENT, "blind-elevator-loe", seed)
    h = b["history"]
    d = b["derivatives"]["Cm.elevator"]
    fac = 1.0 + h["values"][:, _CM["elevator"]] / d
    sd = h["std"][:, _CM["elevator"]] / abs(d)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ta, tb = a["traj"], b["traj"]
    axes[0].plot(ta.time, np.degrees(ta.channel("ref/q")), "k--", lw=1, label="reference")
    axes[0].plot(ta.time, np.degrees(ta.channel("q")), lw=1, label=BASE)
    axes[0].plot(tb.time, np.degrees(tb.channel("q")), lw=1, label=IDENT)
    axes[0].set_ylabel("q [deg/s]")
    axes[0].legend(fontsize=8)
    axes[1].plot(h["t"], fac, label="implied elevator factor (Cm)")
    axes[1].fill_between(h["t"], fac - 2 * sd, fac + 2 * sd, alpha=0.25, label="+-2 sigma")
    axes[1].step([0, FAULT_ONSET_S, h["t"][-1]], [1, BLIND_LOE_REMAINING, BLIND_LOE_REMAINING],
                 where="post", color="k", lw=1, ls=":", label="truth")
    axes[1].set_ylim(0, 1.5)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("factor")
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.axvline(FAULT_ONSET_S, color="r", lw=0.6)
    fig.suptitle("Blind loss of effectiveness: 4 elevators at 40 % from t = 10 s, no FDI")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    after = h["t"] >= FAULT_ONSET_S
    return {"seed": seed, "factor_at_15s": float(fac[np.searchsorted(h["t"], 15.0)]),
            "factor_end": float(fac[-1]),
            "settling_after_onset_s": (None if not after.any() else
                                       _settle_after(h["t"][after], fac[after]))}


def _settle_after(t: np.ndarray, v: np.ndarray) -> float | None:
    s = relative_settling_time(t, v, CONVERGED)
    return None if s is None else s - FAULT_ONSET_S


def figure_excitation(flights: dict[str, Any], path: Path) -> None:
    """q, the Cm increments and their standard deviations through the steady flight."""
    plt = _plt()
    h = flights["id"]["history"]
    traj = flights["id"]["traj"]
    prior = flights["id"]["prior_std"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(traj.time, np.degrees(traj.channel("ref/q")), "k--", lw=1)
    axes[0].plot(traj.time, np.degrees(traj.channel("q")), lw=1)
    axes[0].set_ylabel("q [deg/s]")
    for n, i in _CM.items():
        axes[1].plot(h["t"], h["values"][:, i] / prior[i], lw=1, label=f"Cm.{n}")
        axes[2].plot(h["t"], h["std"][:, i] / prior[i], lw=1, label=f"Cm.{n}")
    axes[1].set_ylabel("increment / prior std")
    axes[1].legend(fontsize=7, ncol=2)
    axes[2].set_ylabel("std / prior std")
    axes[2].set_xlabel("t [s]")
    fig.suptitle("Excitation: doublet, 120 s steady flight, doublet (ndi-mpc-id)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(seeds: Sequence[int] = REPORT_SEEDS, out_dir: Path | None = None,
        scenarios: Sequence[str] = SCENARIOS, cruise_s: float = CRUISE_S,
        cost_steps: int = 500, blind: Sequence[str] = BLIND) -> dict[str, Any]:
    """All measurements; figures and JSON into ``out_dir`` when given."""
    result: dict[str, Any] = {"seeds": [int(s) for s in seeds],
                              "tuning_seeds": list(TUNING_SEEDS)}
    result["ekf"] = ekf_accuracy(seeds)
    result["comparison"] = compare(scenarios, seeds)
    if blind:
        result["blind"] = compare(blind, seeds, fdi_mode="none")
    result["excitation"], exc = claim_excitation(int(seeds[0]), cruise_s)
    result["cost"] = claim_cost(int(seeds[0]), cost_steps)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        figure_comparison(result["comparison"], out_dir / "identification_comparison.png")
        result["blind_loe_figure"] = figure_blind_loe(int(seeds[0]),
                                                      out_dir / "identification_blind_loe.png")
        figure_excitation(exc, out_dir / "identification_excitation.png")
        (out_dir / "identification_results.json").write_text(
            json.dumps(result, indent=2, default=float) + "\n")
    return result


def report(result: dict[str, Any]) -> str:
    """The numbers as Markdown tables (what docs/identification.md quotes)."""
    e = result["ekf"]
    lines = ["| reconstructed | EKF RMS error | raw sensor RMS error |", "|---|---|---|"]
    for c, unit, k in (("vtas", "m/s", 1.0), ("alpha", "deg", 1 / _DEG),
                       ("beta", "deg", 1 / _DEG), ("theta", "deg", 1 / _DEG)):
        r = e["reconstruction"][c]
        lines.append(f"| {c} | {k * r['ekf']:.4f} {unit} | {k * r['sensor']:.4f} {unit} |")
    lines += ["", "| bias | RMS injected | RMS error of the estimate |", "|---|---|---|"]
    for c in _CHANNELS[:6]:
        b = e["biases"][c]
        k, unit = (1 / _DEG, "deg/s") if c in "pqr" else (1.0, "g")
        lines.append(f"| {c} | {k * b['rms_injected']:.4f} {unit} | "
                     f"{k * b['rms_error']:.4f} {unit} |")
    lines += ["", "| scenario | ndi-mpc mean nMAE | ndi-mpc-id mean nMAE | id better (seeds) | "
              "worst id/base | passed ndi-mpc | passed ndi-mpc-id |",
              "|---|---|---|---|---|---|---|"]
    for sc, r in result["comparison"].items():
        n = len(r["rows"])
        lines.append(f"| {sc} | {100 * r['mean_base']:.2f} % | {100 * r['mean_id']:.2f} % | "
                     f"{r['wins']}/{n} | {r['worst_ratio']:.3f} | {r['passed_base']}/{n} | "
                     f"{r['passed_id']}/{n} |")
    if result.get("blind"):
        lines += ["", "| flown blind (no FDI) | ndi-mpc mean nMAE | ndi-mpc-id mean nMAE | "
                  "after the onset, ndi-mpc | after the onset, ndi-mpc-id | id better (seeds) | "
                  "passed ndi-mpc | passed ndi-mpc-id |", "|---|---|---|---|---|---|---|---|"]
        for sc, r in result["blind"].items():
            n = len(r["rows"])
            after = [np.mean([row[f"nmae_after_onset_{k}"] for row in r["rows"]])
                     for k in ("base", "id")]
            lines.append(f"| {sc} | {100 * r['mean_base']:.2f} % | {100 * r['mean_id']:.2f} % "
                         f"| {100 * after[0]:.2f} % | {100 * after[1]:.2f} % | {r['wins']}/{n} "
                         f"| {r['passed_base']}/{n} | {r['passed_id']}/{n} |")
    ua = result["comparison"].get("uncertain-aero")
    if ua is not None and ua["rows"] and "error_over_table" in ua["rows"][0]:
        lines += ["", "| uncertain-aero, Cm increment | median error at the end / tables' "
                  "derivative | median time to within 10 % of the final value |",
                  "|---|---|---|"]
        for n in ("alpha", "q", "elevator"):
            errs = [r["error_over_table"][n] for r in ua["rows"]]
            ts = [r["settling_s"][n] for r in ua["rows"] if r["settling_s"][n] is not None]
            lines.append(f"| Cm.{n} | {100 * float(np.median(errs)):.1f} % | "
                         f"{float(np.median(ts)):.1f} s |")
    x = result["excitation"]
    lines += ["", f"Excitation ({x['cruise_s']:g} s steady, judged from "
              f"{x['steady_from_s']:g} s; last Cm update before the second doublet at "
              f"{x['last_cm_update_before_second_doublet_s']} s; Cm gate ratio in it at most "
              f"{x['max_cm_gate_ratio_steady']:.3f}, median "
              f"{x['median_cm_gate_ratio_steady']:.3f}): max std/prior "
              f"{x['max_std_over_prior']:.3f}, max Cm drift {x['max_cm_drift_over_prior_std']:.4f}"
              f" prior std, second/first doublet nMAE q {x['doublet_ratio']:.3f}."]
    c = result["cost"]
    lines.append(f"Cost: median predict {1e3 * c['median_step_s_base']:.2f} ms (ndi-mpc) against "
                 f"{1e3 * c['median_step_s_id']:.2f} ms (ndi-mpc-id), ratio {c['ratio']:.2f}.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=list(REPORT_SEEDS))
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--cruise", type=float, default=CRUISE_S, help="steady flight, s")
    parser.add_argument("--blind", nargs="*", default=list(BLIND),
                        help="catalogue faults also flown with fdi_mode='none'")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    args = parser.parse_args(argv)
    result = run(args.seeds, args.out, args.scenarios, args.cruise, blind=args.blind)
    print(report(result))
    print(f"\nwrote figures and {args.out / 'identification_results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
