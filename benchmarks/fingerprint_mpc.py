"""Fingerprint of seeded campaign episodes of the NDI + MPC controller (results must not move).

    python benchmarks/fingerprint_mpc.py --out /tmp/fp_new            # record
    python benchmarks/fingerprint_mpc.py --out /tmp/fp_new --compare /tmp/fp_base
    python benchmarks/fingerprint_mpc.py --out /tmp/t_new --timing 3     # CPU per simulated s

Flies ``ndi-mpc`` and ``ndi-pinv`` (seeds 0 and 1, the campaign's disturbances,
:func:`~ftfc_gym.evaluation.compare.campaign_env_kwargs`) on ``nominal``, ``hydraulic-loss-1-4``,
``elevator-stuck``, ``aggressive-roll-pitch-reduced-fc6`` and the first 20 s of
``nominal-attitude``, and records per episode: sha256 of the actions and of the observed state,
sha256 of ``ndi-mpc``'s own float64 commands (``NdiMpcCore.step``'s ``u_cmd``, rad) and of its
per-step diagnostics (OSQP iterations, status, fallback, refactorisations), and the assessed
metrics and pass/fail. ``--compare DIR`` compares against a recorded run: per episode "bitwise"
or the largest command difference (rad) and metric difference, and every pass/fail.

Writes ``DIR/fingerprint.json`` (the table) and ``DIR/commands.npz`` (the float64 commands, for
the comparison). The script imports the ``ftfc_gym`` of the worktree it lies in (run it from
that worktree's root), so two worktrees give a before/after pair.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import ftfc_gym  # noqa: E402
from ftfc_gym.assessment import assess  # noqa: E402
from ftfc_gym.controllers.ndi_mpc import core as ndi_mpc_core  # noqa: E402
from ftfc_gym.evaluation.compare import campaign_env_kwargs, default_env_id  # noqa: E402
from ftfc_gym.evaluation.episode import (  # noqa: E402
    assessment_limits,
    assessment_task,
    make_env,
)
from ftfc_gym.evaluation.policies import make_policy  # noqa: E402

SCENARIOS: dict[str, float | None] = {
    "nominal": None,
    "hydraulic-loss-1-4": None,
    "elevator-stuck": None,
    "aggressive-roll-pitch-reduced-fc6": None,
    "nominal-attitude": 20.0,
}
"""Scenario -> duration override (s; ``None``: the scenario's own)."""

POLICIES = ("ndi-mpc", "ndi-pinv")
SEEDS = (0, 1)


def _sha(arrays: list[np.ndarray]) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


class _CommandTap:
    """Records ``NdiMpcCore.step``'s commands and diagnostics (wraps the method for a run)."""

    def __init__(self) -> None:
        self.commands: list[np.ndarray] = []
        self.diag: list[tuple[Any, ...]] = []
        self._orig = ndi_mpc_core.NdiMpcCore.step

    def __enter__(self) -> _CommandTap:
        orig, tap = self._orig, self

        def step(core: Any, *args: Any, **kwargs: Any) -> Any:
            u, d = orig(core, *args, **kwargs)
            tap.commands.append(np.array(u, dtype=float))
            tap.diag.append((d.iterations, d.status, str(d.fallback), d.refactorisations,
                             d.limits_changed, d.moment_attained))
            return u, d

        ndi_mpc_core.NdiMpcCore.step = step
        return self

    def __exit__(self, *exc: object) -> None:
        ndi_mpc_core.NdiMpcCore.step = self._orig


def fly(policy_name: str, scenario: str, seed: int, duration: float | None
        ) -> tuple[dict[str, Any], np.ndarray]:
    """One episode: its fingerprint entry and the float64 commands (empty for ndi-pinv)."""
    kwargs = campaign_env_kwargs({}, True)
    if duration is not None:
        kwargs["duration_s"] = duration
    env = make_env(default_env_id(scenario), scenario, kwargs)
    actions, states = [], []
    with _CommandTap() as tap:
        try:
            policy = make_policy(policy_name, env, None)
            obs, _ = env.reset(seed=seed)
            policy.reset()
            start = np.ones((1,), dtype=bool)
            done = False
            c0 = time.process_time()
            while not done:
                states.append(np.array(obs["state"], dtype=np.float64))
                action, _ = policy.predict(obs, episode_start=start, deterministic=True)
                start = np.zeros((1,), dtype=bool)
                actions.append(np.array(action))
                obs, _, term, trunc, _ = env.step(action)
                done = term or trunc
            cpu = time.process_time() - c0
            traj = env.unwrapped.trajectory()
            report = assess(traj, assessment_task(env), limits=assessment_limits(env)).to_dict()
        finally:
            env.close()
    commands = np.array(tap.commands) if tap.commands else np.zeros((0, 0))
    metrics = {k: (float(v) if isinstance(v, (int, float)) else v)
               for k, v in report["metrics"].items()}
    entry = {
        "policy": policy_name, "scenario": scenario, "seed": seed, "steps": len(actions),
        "sim_s": traj.duration, "cpu_s": cpu,
        "actions_sha256": _sha(actions), "state_sha256": _sha(states),
        "commands_sha256": _sha([commands]),
        "diagnostics_sha256": hashlib.sha256(repr(tap.diag).encode()).hexdigest(),
        "iterations_total": int(sum(d[0] for d in tap.diag)),
        "passed": report["passed"],
        "criteria": {c["name"] if isinstance(c, dict) and "name" in c else str(i):
                     (c.get("passed") if isinstance(c, dict) else c)
                     for i, c in enumerate(report["criteria"])}
        if isinstance(report["criteria"], list) else
        {k: (v.get("passed") if isinstance(v, dict) else v)
         for k, v in report["criteria"].items()},
        "metrics": metrics,
    }
    return entry, commands


def _key(e: dict[str, Any]) -> str:
    return f"{e['policy']}|{e['scenario']}|{e['seed']}"


def compare(new: list[dict[str, Any]], new_cmd: dict[str, np.ndarray], base_dir: Path
            ) -> tuple[list[str], bool]:
    """Lines of the comparison and whether every episode agrees (bitwise, or commands within
    1e-12 rad, metrics within 1e-9 and every pass/fail the same)."""
    base = {_key(e): e for e in json.loads((base_dir / "fingerprint.json").read_text())}
    base_cmd = dict(np.load(base_dir / "commands.npz"))
    lines, ok_all = [], True
    for e in new:
        k = _key(e)
        b = base.get(k)
        if b is None:
            lines.append(f"{k:52s} not in the base run")
            ok_all = False
            continue
        same = all(e[f] == b[f] for f in ("actions_sha256", "state_sha256", "commands_sha256",
                                          "diagnostics_sha256"))
        if same:
            lines.append(f"{k:52s} bitwise identical")
            continue
        du = float("nan")
        if k in new_cmd and k in base_cmd and new_cmd[k].shape == base_cmd[k].shape:
            du = float(np.max(np.abs(new_cmd[k] - base_cmd[k]))) if new_cmd[k].size else 0.0
        dm = max((abs(float(e["metrics"][m]) - float(b["metrics"][m]))
                  for m in e["metrics"] if isinstance(e["metrics"][m], float)
                  and isinstance(b["metrics"].get(m), float)), default=0.0)
        pf = e["passed"] == b["passed"] and e["criteria"] == b["criteria"]
        ok = pf and du <= 1e-12 and dm <= 1e-9
        ok_all &= ok
        lines.append(f"{k:52s} DIFFERS: max command diff {du:.3g} rad, max metric diff "
                     f"{dm:.3g}, pass/fail {'same' if pf else 'CHANGED'}"
                     f"{'' if ok else '  <-- outside tolerance'}")
    return lines, ok_all


TIMING_SCENARIOS = ("nominal", "hydraulic-loss-1-4", "elevator-stuck",
                    "aggressive-roll-pitch-reduced-fc6")


def timing(reps: int, policies: list[str]) -> list[dict[str, Any]]:
    """CPU time (``time.process_time``) per simulated second of the control loop (policy and
    env step) of seed 0 of each policy on :data:`TIMING_SCENARIOS`, the least of ``reps``
    flights (the policies alternate, so both see the same load), and the MPC-specific cost
    (``ndi-mpc`` minus ``ndi-pinv``)."""
    best: dict[tuple[str, str], float] = {}
    for _ in range(reps):
        for scenario in TIMING_SCENARIOS:
            for policy in policies:
                e, _ = fly(policy, scenario, 0, SCENARIOS.get(scenario))
                rate = e["cpu_s"] / e["sim_s"]
                key = (policy, scenario)
                best[key] = min(best.get(key, rate), rate)
    rows = []
    for scenario in TIMING_SCENARIOS:
        row: dict[str, Any] = {"scenario": scenario}
        for policy in policies:
            row[policy] = best[(policy, scenario)]
        if "ndi-mpc" in row and "ndi-pinv" in row:
            row["mpc_specific"] = row["ndi-mpc"] - row["ndi-pinv"]
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="directory for the results")
    ap.add_argument("--compare", type=Path, default=None, help="a recorded run's directory")
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--timing", type=int, default=0, metavar="REPS",
                    help="instead of the fingerprint: CPU s per simulated s, least of REPS")
    args = ap.parse_args(argv)
    print(f"ftfc_gym from {Path(ftfc_gym.__file__).parent}")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.timing > 0:
        rows = timing(args.timing, [p for p in args.policies.split(",") if p])
        cols = [c for c in rows[0] if c != "scenario"]
        print("CPU s per simulated s (least of", args.timing, "flights, seed 0)")
        print(f"{'scenario':36s}" + "".join(f"{c:>14s}" for c in cols))
        for r in rows:
            print(f"{r['scenario']:36s}" + "".join(f"{r[c]:14.4f}" for c in cols))
        (args.out / "timing.json").write_text(json.dumps(rows, indent=1))
        return 0
    entries, cmds = [], {}
    for policy in [p for p in args.policies.split(",") if p]:
        for scenario, duration in SCENARIOS.items():
            for seed in SEEDS:
                e, c = fly(policy, scenario, seed, duration)
                entries.append(e)
                cmds[_key(e)] = c
                print(f"{_key(e):52s} steps {e['steps']:5d} passed {e['passed']!s:5s} "
                      f"actions {e['actions_sha256'][:12]} commands "
                      f"{e['commands_sha256'][:12]} iters {e['iterations_total']:7d} "
                      f"cpu {e['cpu_s']:6.2f} s", flush=True)
    (args.out / "fingerprint.json").write_text(json.dumps(entries, indent=1))
    np.savez(args.out / "commands.npz", **cmds)
    if args.compare is not None:
        lines, ok = compare(entries, cmds, args.compare)
        print("\n".join(lines))
        print("ALL AGREE" if ok else "SOME DIFFER")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
