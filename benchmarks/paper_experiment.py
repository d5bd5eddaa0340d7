"""The experiment of Joosten, van den Boom & Lombaerts (IFAC 2008), reproduced.

FC5, pitch-rate doublets with p = r = 0 at 2 s and again at 22 s, stabiliser runaway to its
nose-down limit at t = 10 s (catalogue scenario ``stabiliser-runaway``), flown by ``ndi-mpc``.
The baseline is the *same* flight without the fault (the scenario with its fault removed: same
reference, both doublets), so that like is compared with like: the *trace* of the runaway is
the largest difference in p, q, r between the faulty and the fault-free flight after the onset
(deg/s), next to the tracking errors. The FDI latency study repeats the faulty flight with the
FDI report delayed by each latency (mode ``delayed``) and with no FDI at all (mode ``none``:
the controller keeps the nominal model and the runaway surprises it).

With identification on (``ndi-mpc-id``, the paper's setting: the recursive identification
starts from the offline parameters and runs in the nominal and the failure case) the faulty and
the fault-free flights are flown again and their trace reported.

**Fig. 2 from a mismatched model.** The paper's identification starts from offline data of a
model that is not the benchmark's. Flown on the plant the onboard tables describe, there is
nothing to identify; so the Fig. 2 rerun flies the runaway on a plant whose derivatives differ
from the onboard model's (:data:`MISMATCH`, a corner of the ``uncertain-aero`` box; or any
``aero_uncertainty``), once with identification off (``ndi-mpc``) and once on
(``ndi-mpc-id``), and measures the identification transient: the time after which each
identified Cm increment stays within 10 % of its final value, and the tracking error during
it with identification on and off. ``onboard_model`` (a policy option, e.g. the low-order fit
``"fit"`` where the policies have it) rebuilds every flight on that onboard model.

Writes the figures (p, q, r against the references; surface deflections) and the numbers;
``--markdown`` prints the table the README quotes:

    .venv/bin/python benchmarks/paper_experiment.py --out benchmarks/results --markdown
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402

import ftfc_gym.envs  # noqa: E402,F401  (registers the IDs)
from ftfc_gym.assessment.metrics import relative_settling_time  # noqa: E402
from ftfc_gym.controllers.registry import make_policy  # noqa: E402
from ftfc_gym.envs.scenarios import get_scenario  # noqa: E402
from ftfc_gym.evaluation.compare import campaign_env_kwargs  # noqa: E402

ONSET_S = 10.0
MISMATCH: dict[str, float] = {"Cma": 1.25, "Cmq": 0.75, "Cmde": 0.75, "CLa": 0.9}
"""The mismatched plant of the Fig. 2 rerun: static stability 25 % higher, pitch damping and
elevator power 25 % lower, lift slope 10 % lower than the onboard tables (a corner of the
``uncertain-aero`` box, +-25 %; project choice)."""
CONVERGED = 0.10
FIG2_REGIME: dict[str, Any] = campaign_env_kwargs(None)
"""The disturbances of the Fig. 2 rerun from the mismatched model: the evaluation campaigns'
(light turbulence, white sensor noise on every measured channel), so that the identification
works from the sensors as the campaigns give them. The trace flights stay in the paper's
regime (the catalogue scenario: calm air, exact sensors)."""
TRANSIENT_TERMS: tuple[str, ...] = ("Cm.bias", "Cm.alpha", "Cm.elevator")
"""The identified increments whose settling defines the identification transient."""
ENV_ID = "ftfc_gym/B747-RateTracking-v1"
SURFACE_GROUPS = {"ailerons": "aileron", "elevators": "elevator", "stabiliser": "stabiliser",
                  "rudders": "rudder"}


def runaway_without_fault() -> Any:
    """The runaway scenario with its fault removed: the like-with-like baseline."""
    sc = get_scenario("stabiliser-runaway")
    return sc.replace(name="stabiliser-runaway-no-fault", faults=(),
                      description="the stabiliser-runaway flight without the runaway")


def fly(scenario: Any, duration_s: float, policy: str = "ndi-mpc", fdi_mode: str = "oracle",
        fdi_latency_s: float = 0.0, config: Any = None, aero_uncertainty: Any = None,
        onboard_model: str | None = None, env_kwargs: dict[str, Any] | None = None
        ) -> dict[str, Any]:
    """One flight; returns time (s), rates and references (rad/s), positions (rad) and, for
    the ``-id`` policies, the identification history.

    ``aero_uncertainty``: the plant's (the env keyword; ``None``: the scenario's);
    ``onboard_model``: the policies' ``onboard_model`` option (``None``: their default);
    ``env_kwargs``: further ``gym.make`` keywords (the disturbances)."""
    kwargs: dict[str, Any] = {**dict(env_kwargs or {}), "scenario": scenario,
                              "duration_s": duration_s, "fdi_mode": fdi_mode}
    if fdi_mode == "delayed":
        kwargs["fdi_latency_s"] = fdi_latency_s
    if aero_uncertainty is not None:
        kwargs["aero_uncertainty"] = aero_uncertainty
    if onboard_model is not None:
        config = {**dict(config or {}), "onboard_model": onboard_model}
    env = gym.make(ENV_ID, **kwargs)
    try:
        pol = make_policy(policy, env, config)
        obs, _ = env.reset(seed=0)
        layout = env.unwrapped.layout
        t, pqr, ref, pos = [], [], [], []
        terminated_by = None
        k = 0
        while True:
            action, _ = pol.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            k += 1
            t.append(k * env.unwrapped.control_dt)
            pqr.append(obs["state"][:3].astype(float))
            ref.append(obs["ref_rates"].astype(float))
            pos.append(obs["effectors"].astype(float))
            if terminated or truncated:
                terminated_by = info.get("terminated_by") if terminated else None
                break
        diag = pol.diagnostics.summary() if hasattr(pol, "diagnostics") else {}
        out = {"t": np.array(t), "pqr": np.array(pqr), "ref": np.array(ref),
               "pos": np.array(pos), "effectors": [c.removeprefix("pos/")
                                                   for c in layout.keys["effectors"]],
               "terminated_by": terminated_by, "diagnostics": diag}
        if hasattr(pol, "identifiers"):
            out["history"] = pol.identifiers[0].history()
            out["prior_std"] = pol.identifiers[0].prior_std()
        return out
    finally:
        env.close()


def trace(faulty: dict[str, Any], nominal: dict[str, Any], onset_s: float = ONSET_S
          ) -> dict[str, float]:
    """Largest |faulty - nominal| of p, q, r after the onset, deg/s, and the tracking errors."""
    n = min(len(faulty["t"]), len(nominal["t"]))
    after = faulty["t"][:n] >= onset_s
    diff = np.degrees(np.abs(faulty["pqr"][:n] - nominal["pqr"][:n]))[after]
    err = np.degrees(faulty["pqr"] - faulty["ref"])[faulty["t"] >= onset_s]
    out = {f"trace_{c}_deg_s": float(diff[:, i].max()) for i, c in enumerate("pqr")}
    out.update({f"max_err_{c}_deg_s": float(np.abs(err[:, i]).max()) for i, c in enumerate("pqr")})
    out.update({f"rms_err_{c}_deg_s": float(np.sqrt(np.mean(err[:, i] ** 2)))
                for i, c in enumerate("pqr")})
    out["completed"] = faulty["terminated_by"] is None
    return out


def figure(faulty: dict[str, Any], nominal: dict[str, Any], path: Path,
           title: str = "NDI + MPC, FC5, stabiliser runaway at t = 10 s (oracle FDI)") -> None:
    """p, q, r against the references and the surface deflections (deg); with an
    identification history a fifth panel shows the identified pitch factors. PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hist = faulty.get("history")
    other = faulty.get("without_identification")
    rows = 5 if hist is not None else 4
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.2 * rows + 0.2), sharex=True)
    t = faulty["t"]
    for i, c in enumerate("pqr"):
        ax = axes[i]
        ax.plot(t, np.degrees(faulty["ref"][:, i]), "k--", lw=1, label="reference")
        if other is None:
            ax.plot(nominal["t"], np.degrees(nominal["pqr"][:, i]), color="0.6", lw=1,
                    label="no fault")
        ax.plot(t, np.degrees(faulty["pqr"][:, i]), lw=1.2,
                label="stabiliser runaway" + (", identification on" if other else ""))
        if other is not None:
            ax.plot(other["t"], np.degrees(other["pqr"][:, i]), lw=1.0, ls="-.",
                    label="stabiliser runaway, identification off")
        ax.axvline(ONSET_S, color="r", lw=0.6)
        ax.set_ylabel(f"{c} [deg/s]")
    axes[0].legend(loc="upper right", fontsize=8)
    ax = axes[3]
    names = faulty["effectors"]
    for name, k in zip(names, range(len(names)), strict=True):
        ax.plot(t, np.degrees(faulty["pos"][:, k]), lw=1, label=name)
    ax.axvline(ONSET_S, color="r", lw=0.6)
    ax.set_ylabel("deflection [deg]")
    ax.legend(fontsize=6, ncol=3, loc="lower left")
    if hist is not None:
        from ftfc_gym.controllers.adaptive.identification import PARAMETER_NAMES

        ax = axes[4]
        prior = faulty["prior_std"]
        for i, n in enumerate(PARAMETER_NAMES):
            if n.startswith("Cm.") and not n.endswith("stabiliser"):
                ax.plot(hist["t"], hist["values"][:, i] / prior[i], lw=1, label=n)
        ax.axvline(ONSET_S, color="r", lw=0.6)
        ax.set_ylabel("Cm increment / prior std")
        ax.legend(fontsize=6, ncol=4, loc="lower left")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _rms_error(flight: dict[str, Any], t0: float, t1: float) -> dict[str, float]:
    sel = (flight["t"] >= t0) & (flight["t"] < t1)
    err = np.degrees(flight["pqr"][sel] - flight["ref"][sel])
    return {c: float(np.sqrt(np.mean(err[:, i] ** 2))) if sel.any() else float("nan")
            for i, c in enumerate("pqr")}


def mismatched_fig2(duration_s: float, mismatch: Any = None, onboard_model: str | None = None,
                    fig_path: Path | None = None) -> dict[str, Any]:
    """The Fig. 2 rerun on a plant the onboard model does not describe (``mismatch``, default
    :data:`MISMATCH`), identification off and on (oracle FDI); the transient measured."""
    from ftfc_gym.controllers.adaptive.identification import PARAMETER_NAMES

    mis = dict(MISMATCH) if mismatch is None else mismatch
    off = fly("stabiliser-runaway", duration_s, aero_uncertainty=mis,
              onboard_model=onboard_model, env_kwargs=FIG2_REGIME)
    on = fly("stabiliser-runaway", duration_s, policy="ndi-mpc-id", aero_uncertainty=mis,
             onboard_model=onboard_model, env_kwargs=FIG2_REGIME)
    h, prior = on["history"], on["prior_std"]
    settle: dict[str, float | None] = {}
    for n in ("Cm.bias", "Cm.alpha", "Cm.q", "Cm.elevator"):
        i = PARAMETER_NAMES.index(n)
        v = h["values"][:, i]
        # an increment that ends inside a fifth of its prior std carries no transient
        settle[n] = (relative_settling_time(h["t"], v, CONVERGED)
                     if abs(float(v[-1])) > 0.2 * prior[i]
                     else None)
    # the transient: until the bias, static-stability and control increments have settled
    # (Cm.q is informed only on the doublets' edges, so it settles doublet by doublet; its
    # time is reported, not counted)
    trans = max((settle[n] or 0.0 for n in TRANSIENT_TERMS), default=0.0)
    # the same before the onset, against the values at the onset: the first doublet's own
    # transient (the second doublet, flown with the stabiliser at its stop, moves them again)
    first = h["t"] < ONSET_S
    settle_first: dict[str, float | None] = {}
    for n in settle:
        i = PARAMETER_NAMES.index(n)
        v = h["values"][first, i]
        settle_first[n] = (relative_settling_time(h["t"][first], v, CONVERGED)
                           if v.size and abs(float(v[-1])) > 0.2 * prior[i] else None)
    trans_first = max((settle_first[n] or 0.0 for n in TRANSIENT_TERMS), default=0.0)
    out = {"mismatch": mis, "onboard_model": onboard_model or "default",
           "settling_s": settle, "transient_s": trans,
           "settling_before_onset_s": settle_first, "transient_before_onset_s": trans_first,
           "estimates_at_onset": {n: float(h["values"][first][-1, PARAMETER_NAMES.index(n)])
                                  for n in settle},
           "rms_err_during_first_transient_on": _rms_error(on, 0.0, max(trans_first, 0.02)),
           "rms_err_during_first_transient_off": _rms_error(off, 0.0, max(trans_first, 0.02)),
           "rms_err_first_transient_to_onset_on": _rms_error(on, trans_first, ONSET_S),
           "rms_err_first_transient_to_onset_off": _rms_error(off, trans_first, ONSET_S),
           "final_estimates": {n: float(h["values"][-1, PARAMETER_NAMES.index(n)])
                               for n in settle},
           "rms_err_during_transient_on": _rms_error(on, 0.0, max(trans, 0.02)),
           "rms_err_during_transient_off": _rms_error(off, 0.0, max(trans, 0.02)),
           "rms_err_after_transient_on": _rms_error(on, trans, duration_s),
           "rms_err_after_transient_off": _rms_error(off, trans, duration_s),
           "rms_err_first_2s_on": _rms_error(on, 0.0, 2.0),
           "rms_err_first_2s_off": _rms_error(off, 0.0, 2.0),
           "completed_on": on["terminated_by"] is None,
           "completed_off": off["terminated_by"] is None}
    if fig_path is not None:
        on["without_identification"] = off
        figure(on, off, fig_path, "NDI + MPC, FC5, stabiliser runaway at t = 10 s, plant "
               "mismatched to the onboard model (oracle FDI)")
    return out


def run(duration_s: float = 40.0, latencies_s: Sequence[float] = (0.0, 0.2, 0.5, 1.0, 2.0),
        include_none: bool = True, out_dir: Path | None = None,
        identification: bool = True, fig2_path: Path | None = None,
        mismatch: Any = None, onboard_model: str | None = None) -> dict[str, Any]:
    """The experiment; returns the numbers (and writes figures + JSON into ``out_dir``; the
    Fig. 2 rerun from the mismatched model also to ``fig2_path`` when given).

    ``mismatch``: the plant of the Fig. 2 rerun (default :data:`MISMATCH`); ``onboard_model``:
    the policies' onboard model for every flight (``None``: their default)."""
    base = runaway_without_fault()
    nominal = fly(base, duration_s, onboard_model=onboard_model)
    faulty = fly("stabiliser-runaway", duration_s, onboard_model=onboard_model)
    result: dict[str, Any] = {"duration_s": duration_s, "onset_s": ONSET_S,
                              "baseline": base.name,
                              "oracle": trace(faulty, nominal),
                              "diagnostics": faulty["diagnostics"], "latency": []}
    if identification:
        nominal_id = fly(base, duration_s, policy="ndi-mpc-id", onboard_model=onboard_model)
        faulty_id = fly("stabiliser-runaway", duration_s, policy="ndi-mpc-id",
                        onboard_model=onboard_model)
        result["identification"] = trace(faulty_id, nominal_id)
        first = faulty_id["t"] < 3.0  # the paper's ~3 s initial transient
        result["identification"]["max_abs_rate_first_3s_deg_s"] = float(
            np.degrees(np.abs(faulty_id["pqr"][first] - faulty_id["ref"][first])).max())
        noid_first = faulty["t"] < 3.0
        result["oracle"]["max_abs_rate_first_3s_deg_s"] = float(
            np.degrees(np.abs(faulty["pqr"][noid_first] - faulty["ref"][noid_first])).max())
        run_n = fly("stabiliser-runaway", duration_s, policy="ndi-mpc-id", fdi_mode="none",
                    onboard_model=onboard_model)
        result["identification_no_fdi"] = trace(run_n, nominal_id)
        paths = [p for p in (fig2_path, out_dir and out_dir / "paper_fig2_identification.png")
                 if p is not None]
        result["fig2_mismatched"] = mismatched_fig2(duration_s, mismatch, onboard_model,
                                                    paths[0] if paths else None)
        for extra in paths[1:]:
            extra.parent.mkdir(parents=True, exist_ok=True)
            extra.write_bytes(paths[0].read_bytes())
    for lat in latencies_s:
        run_l = fly("stabiliser-runaway", duration_s, fdi_mode="delayed", fdi_latency_s=lat,
                    onboard_model=onboard_model)
        result["latency"].append({"fdi": "delayed", "latency_s": lat, **trace(run_l, nominal)})
    if include_none:
        run_n = fly("stabiliser-runaway", duration_s, fdi_mode="none",
                    onboard_model=onboard_model)
        result["latency"].append({"fdi": "none", "latency_s": None, **trace(run_n, nominal)})
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        figure(faulty, nominal, out_dir / "paper_experiment.png")
        (out_dir / "paper_experiment.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


def _print(result: dict[str, Any]) -> None:
    o = result["oracle"]
    print("stabiliser runaway at t = 10 s, ndi-mpc, oracle FDI: trace (max |faulty - nominal|)")
    print(f"  p {o['trace_p_deg_s']:.4f}  q {o['trace_q_deg_s']:.4f}  r {o['trace_r_deg_s']:.4f}"
          f" deg/s; max |p|, |r| error {o['max_err_p_deg_s']:.4f}, {o['max_err_r_deg_s']:.4f}")
    print(f"\n  {'FDI':<8}{'latency s':>10}{'trace p':>10}{'trace q':>10}{'trace r':>10}"
          f"{'rms q err':>11}  completed")
    for row in result["latency"]:
        lat = "-" if row["latency_s"] is None else f"{row['latency_s']:.1f}"
        print(f"  {row['fdi']:<8}{lat:>10}{row['trace_p_deg_s']:>10.4f}"
              f"{row['trace_q_deg_s']:>10.4f}{row['trace_r_deg_s']:>10.4f}"
              f"{row['rms_err_q_deg_s']:>11.4f}  {row['completed']}")
    for key, label in (("identification", "ndi-mpc-id, oracle FDI"),
                       ("identification_no_fdi", "ndi-mpc-id, no FDI")):
        if key in result:
            o = result[key]
            print(f"\n  {label}: trace p {o['trace_p_deg_s']:.4f}  q {o['trace_q_deg_s']:.4f}  "
                  f"r {o['trace_r_deg_s']:.4f} deg/s, rms q error {o['rms_err_q_deg_s']:.4f}, "
                  f"completed {o['completed']}")
    d = result.get("diagnostics") or {}
    if d.get("steps"):
        print(f"\n  controller step: median {1e3 * d['step_time_median_s']:.2f} ms, p99 "
              f"{1e3 * d['step_time_p99_s']:.2f} ms, fallbacks {100 * d['fallback_fraction']:.1f}%")


def markdown(result: dict[str, Any]) -> str:
    """The README's table of the experiment (generated here so that it cannot go stale)."""
    rows = [("ndi-mpc, oracle FDI", result["oracle"])]
    if "identification" in result:
        rows += [("ndi-mpc-id, oracle FDI", result["identification"]),
                 ("ndi-mpc-id, no FDI", result["identification_no_fdi"])]
    rows += [(f"ndi-mpc, FDI {r['fdi']}" + ("" if r["latency_s"] is None
                                             else f" {r['latency_s']:g} s"), r)
             for r in result["latency"] if r["fdi"] == "none"]
    out = ["| stabiliser runaway at 10 s | trace p | trace q | trace r | rms q error "
           "after onset | completed |", "|---|---|---|---|---|---|"]
    for name, r in rows:
        out.append(f"| {name} | {r['trace_p_deg_s']:.3f} | {r['trace_q_deg_s']:.3f} | "
                   f"{r['trace_r_deg_s']:.3f} | {r['rms_err_q_deg_s']:.3f} | "
                   f"{'yes' if r['completed'] else 'no'} |")
    out.append("")
    out.append(f"deg/s; trace = max |p, q, r (faulty) - p, q, r (same flight without the fault)| "
               f"after the onset, baseline `{result.get('baseline', 'nominal')}`.")
    m = result.get("fig2_mismatched")
    if m is not None:
        out += ["", f"Fig. 2 rerun on the mismatched plant `{m['mismatch']}` (onboard model "
                f"{m['onboard_model']}): identification transient {m['transient_s']:.2f} s "
                f"(until {', '.join(TRANSIENT_TERMS)} stay within 10 % of their final "
                f"values).", "",
                "| rms error, deg/s | p | q | r |", "|---|---|---|---|"]
        for key, label in (("rms_err_first_2s", "first 2 s (before the doublet)"),
                           ("rms_err_during_transient", "during the transient"),
                           ("rms_err_after_transient", "after the transient")):
            for side in ("off", "on"):
                e = m[f"{key}_{side}"]
                out.append(f"| {label}, identification {side} | {e['p']:.3f} | {e['q']:.3f} | "
                           f"{e['r']:.3f} |")
        for key, label in (("rms_err_during_first_transient", "during the first transient"),
                           ("rms_err_first_transient_to_onset", "from it to the onset")):
            for side in ("off", "on"):
                e = m[f"{key}_{side}"]
                out.append(f"| {label}, identification {side} | {e['p']:.3f} | {e['q']:.3f} | "
                           f"{e['r']:.3f} |")
        out += ["", f"First transient (before the onset, against the values at 10 s): "
                f"{m['transient_before_onset_s']:.2f} s.", "",
                "| Cm increment | final | time to within 10 % of it | at the onset | time to "
                "within 10 % of that |", "|---|---|---|---|---|"]
        for n, v in m["final_estimates"].items():
            st, sf = m["settling_s"][n], m["settling_before_onset_s"][n]
            out.append(f"| {n} | {v:.4g} | {'-' if st is None else f'{st:.2f} s'} | "
                       f"{m['estimates_at_onset'][n]:.4g} | "
                       f"{'-' if sf is None else f'{sf:.2f} s'} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0, help="episode length, s")
    parser.add_argument("--latencies", type=float, nargs="*", default=[0.0, 0.2, 0.5, 1.0, 2.0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    parser.add_argument("--fig2", type=Path, default=None,
                        help="also write the Fig. 2 rerun (mismatched model, identification "
                             "off and on) here")
    parser.add_argument("--no-identification", action="store_true")
    parser.add_argument("--onboard-model", default=None,
                        help="the policies' onboard_model option for every flight (e.g. fit)")
    parser.add_argument("--markdown", action="store_true", help="print the README table")
    args = parser.parse_args(argv)
    result = run(args.duration, args.latencies, True, args.out,
                 identification=not args.no_identification, fig2_path=args.fig2,
                 onboard_model=args.onboard_model)
    _print(result)
    if args.markdown:
        print()
        print(markdown(result))
    print(f"\nwrote {args.out / 'paper_experiment.png'} and {args.out / 'paper_experiment.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
