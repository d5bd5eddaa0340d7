"""The benchmark card: the scenario x policy matrix of a comparison, from its ``results.json``.

Each cell aggregates the seeded episodes of one policy on one scenario: the pass rate (episodes
that passed every criterion), and each key metric's mean, sample standard deviation and 95 %
confidence interval of the mean (Student's t, ``n - 1`` degrees of freedom). The card is
written as markdown (``card.md``) and as a heat map (``card.png``: colour = pass rate, text =
passes and nMAE). Policies are columns in the order given, named generically, so RL agents
(``sac:PATH``) join like the built-in controllers; each column says whether the policy uses the
FDI report (:func:`fdi_use`). The header names the plant version, its plant-source hash and the
observation regime the results flew (:func:`plant_line`); results that mix plant versions are
refused (:func:`~ftfc_gym.evaluation.summary.check_plants`).

:func:`separating_scenarios` counts the scenarios on which one policy passes and another fails:
the number a benchmark is worth.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "CARD_METRICS",
    "CARD_POLICIES",
    "CellStats",
    "MetricStats",
    "card_heatmap",
    "card_markdown",
    "describe_env_kwargs",
    "cell_stats",
    "fdi_use",
    "load_results",
    "parse_sees_fdi",
    "plant_line",
    "metric_stats",
    "SeparationTargets",
    "cell_differences",
    "separating_scenarios",
    "separation_targets",
    "spread_table",
    "sweep_policies",
    "write_card",
]

CARD_POLICIES: tuple[str, ...] = (
    "ndi-mpc", "ndi-mpc-id", "indi", "ndi-pinv", "conventional", "zero",
    "sac-rate-faults", "sac-rate-nominal", "sac-rate-faults-nofdi", "ppo-rate",
    "ppo-rate-nofdi", "sac-attitude")
"""The card's policies, in its column order: every built-in controller but ``ndi-pinv-id`` (the
pseudo-inverse twin of ``ndi-mpc-id``, which isolates the identification's effect in
``docs/identification.md``) and every shipped agent (an agent flies its own task only)."""


def sweep_policies(policies: Sequence[str] = CARD_POLICIES) -> tuple[str, ...]:
    """Those of ``policies`` the card's breaking-point table sweeps: every built-in controller
    and the shipped agents of the rate task that read the FDI report (the swept scenarios are
    rate-task scenarios with the report; an agent trained without it flies only the card's
    scenarios without one, an attitude agent only its task's)."""
    from ftfc_gym.controllers.agents import AGENTS
    from ftfc_gym.envs import ENV_KWARGS

    return tuple(p for p in policies if p not in AGENTS
                 or (ENV_KWARGS[AGENTS[p].env_id]["task"] == "rate" and AGENTS[p].sees_fdi))

#: Metrics aggregated per cell: key of the episode's ``metrics`` -> (label, display factor,
#: unit).
CARD_METRICS: Mapping[str, tuple[str, float, str]] = {
    "nmae_mean": ("nMAE", 100.0, "%"),
    "recovery_time_s": ("recovery", 1.0, "s"),
    "control_activity": ("control activity", 1.0, ""),
}

# Student's t 0.975 quantiles for 1..30 degrees of freedom (standard tables); above: 1.96.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)

#: Built-in policies that never read the FDI report whatever their configuration.
_NO_FDI = {"zero": "trim hold", "conventional": "fixed gains, by design"}


@dataclass(frozen=True)
class MetricStats:
    """Mean, sample standard deviation and 95 % confidence half-width of one metric over the
    episodes that produced it (``n`` of them; episodes where it was ``None`` are left out and
    counted in ``missing``)."""

    n: int
    mean: float | None
    std: float | None
    ci95: float | None
    missing: int = 0

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {"n": self.n, "mean": self.mean, "std": self.std, "ci95": self.ci95,
                "missing": self.missing}


def metric_stats(values: Sequence[float | None]) -> MetricStats:
    """Statistics of ``values`` (``None`` entries are counted as missing)."""
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    missing = len(values) - len(vals)
    n = len(vals)
    if n == 0:
        return MetricStats(0, None, None, None, missing)
    mean = sum(vals) / n
    if n == 1:
        return MetricStats(1, mean, 0.0, None, missing)
    std = math.sqrt(sum((v - mean) ** 2 for v in vals) / (n - 1))
    t = _T975[n - 2] if n - 1 <= len(_T975) else 1.96
    return MetricStats(n, mean, std, t * std / math.sqrt(n), missing)


@dataclass(frozen=True)
class CellStats:
    """One policy on one scenario over its seeded episodes.

    Attributes:
        scenario, policy: names as in the results.
        episodes: number of episodes.
        passes: episodes that passed every criterion.
        seeds: their seeds.
        metrics: metric key -> :class:`MetricStats` (keys of :data:`CARD_METRICS`).
        failed: criterion name -> number of episodes that failed it.
        task: the assessment task.
    """

    scenario: str
    policy: str
    episodes: int
    passes: int
    seeds: tuple[int, ...]
    metrics: Mapping[str, MetricStats]
    failed: Mapping[str, int]
    task: str

    @property
    def pass_rate(self) -> float:
        """``passes / episodes``."""
        return self.passes / self.episodes if self.episodes else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {"scenario": self.scenario, "policy": self.policy, "episodes": self.episodes,
                "passes": self.passes, "pass_rate": self.pass_rate, "seeds": list(self.seeds),
                "metrics": {k: v.to_dict() for k, v in self.metrics.items()},
                "failed": dict(self.failed), "task": self.task}


def cell_stats(record: Mapping[str, Any]) -> CellStats:
    """Aggregate one evaluate record (``{"policy", "scenario", "episodes", ...}``)."""
    eps = list(record.get("episodes") or [])
    if not eps:
        raise ValueError(f"record of {record.get('policy')!r} on {record.get('scenario')!r} has "
                         "no episodes")
    # a metric absent from an episode does not apply (no fault: no recovery time); a metric
    # present as None never happened (never recovered) and is counted as missing
    metrics = {k: metric_stats([e["metrics"][k] for e in eps if k in e["metrics"]])
               for k in CARD_METRICS}
    failed: dict[str, int] = {}
    for e in eps:
        for c in e.get("criteria", []):
            if c.get("passed") is False:
                failed[c["name"]] = failed.get(c["name"], 0) + 1
    prov = record.get("provenance") or {}
    return CellStats(scenario=str(record.get("scenario")), policy=str(record["policy"]),
                     episodes=len(eps), passes=sum(bool(e.get("passed")) for e in eps),
                     seeds=tuple(int(e.get("seed", 0)) for e in eps), metrics=metrics,
                     failed=failed, task=str(prov.get("assessment_task", "")))


def load_results(path: str | Path) -> list[dict[str, Any]]:
    """Read a comparison's ``results.json`` (a file, or the directory holding it)."""
    p = Path(path)
    if p.is_dir():
        p = p / "results.json"
    if not p.is_file():
        raise FileNotFoundError(f"no results.json at {p} (run ftfc-gym compare --out DIR first)")
    data = json.loads(p.read_text(encoding="utf-8"))
    if not isinstance(data, list):
        raise ValueError(f"{p}: expected a list of evaluate records")
    for k, rec in enumerate(data):
        _check_record(rec, f"{p}: entry {k}")
    return data


def _check_record(rec: Any, where: str) -> None:
    """Refuse what is not an evaluate record (so that a wrong file fails here, named, and not
    as a ``KeyError`` deep in the statistics)."""
    eps = rec.get("episodes") if isinstance(rec, Mapping) else None
    if not isinstance(rec, Mapping) or not isinstance(rec.get("policy"), str) or \
            "scenario" not in rec or not isinstance(eps, list) or \
            not all(isinstance(e, Mapping) and isinstance(e.get("metrics"), Mapping)
                    for e in eps):
        raise ValueError(f"{where} is not an evaluate record (an object with policy, scenario "
                         "and episodes, each episode with its metrics)")


def _matrix(results: Sequence[Mapping[str, Any]]
            ) -> tuple[list[str], list[str], dict[tuple[str, str], CellStats]]:
    scenarios: list[str] = []
    policies: list[str] = []
    cells: dict[tuple[str, str], CellStats] = {}
    for rec in results:
        c = cell_stats(rec)
        if c.scenario not in scenarios:
            scenarios.append(c.scenario)
        if c.policy not in policies:
            policies.append(c.policy)
        cells[(c.scenario, c.policy)] = c
    return scenarios, policies, cells


def fdi_use(results: Sequence[Mapping[str, Any]], policy: str,
            stated: Mapping[str, bool] | None = None) -> str:
    """Whether ``policy`` reads the FDI report, from ``stated`` (a caller's own statement, e.g.
    for an RL agent whose observation has the ``fdi`` key), the recorded configuration
    (``use_fdi`` at the top level or under ``mpc``) or the built-ins that never do; else
    ``"not recorded"``. The env gives the report only when the scenario's FDI mode is not
    ``none``."""
    if stated and policy in stated:
        return "yes" if stated[policy] else "no"
    if policy in _NO_FDI:
        return f"no ({_NO_FDI[policy]})"
    for rec in results:
        if rec.get("policy") != policy:
            continue
        cfg = ((rec.get("provenance") or {}).get("policy") or {}).get("config") or {}
        for where in (cfg, cfg.get("mpc") if isinstance(cfg.get("mpc"), Mapping) else {}):
            if isinstance(where, Mapping) and "use_fdi" in where:
                return "yes" if where["use_fdi"] else "no"
    return "not recorded"


def describe_env_kwargs(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The env keywords of a run, with a sensor-noise mapping summarised (``"white noise, no
    bias"`` when every bias is zero) so the card's header stays one line."""
    out = dict(env_kwargs)
    sn = out.get("sensor_noise")
    if isinstance(sn, Mapping):
        bias = sn.get("bias_std") or {}
        no_bias = bool(bias) and all(float(v) == 0.0 for v in bias.values())
        if sn.get("enabled") and no_bias and set(sn) <= {"enabled", "bias_std"}:
            out["sensor_noise"] = "white noise, no bias"
    return out


def plant_line(results: Sequence[Mapping[str, Any]]) -> str:
    """The card's sentence on what the results flew: plant version, short plant-source
    hash(es) and observation regime (per policy when the policies flew different ones).

    Raises:
        UserInputError: the results mix plant versions
            (:func:`~ftfc_gym.evaluation.summary.check_plants`).
    """
    from ftfc_gym.aircraft.plant_sources import short_hash
    from ftfc_gym.evaluation.summary import check_plants, plant_of, regimes

    check_plants(results)
    version = plant_of(results[0])[0] if results else None
    hashes = sorted({short_hash(h) for h in (plant_of(r)[1] for r in results) if h})
    if version is None:
        text = "Plant version not recorded (results written before records named it)"
    else:
        text = (f"Plant {version}, plant-source hash "
                f"{', '.join(f'`{h}`' for h in hashes) or 'not recorded'}")
    by_policy = regimes(results)
    shown = {r for rs in by_policy.values() for r in rs}
    if len(shown) == 1:
        text += f"; observation regime {shown.pop()}."
    else:
        text += "; observation regime per policy: " + ", ".join(
            f"`{p}` {'/'.join(rs)}" for p, rs in by_policy.items()) + "."
    return text


def _fmt(stats: MetricStats, factor: float, unit: str, digits: int = 1) -> str:
    if stats.mean is None:
        return "–"
    text = f"{factor * stats.mean:.{digits}f}"
    if stats.n > 1 and stats.std is not None:
        text += f" ± {factor * stats.std:.{digits}f}"
    return text + (f" {unit}" if unit else "")


def _cell_text(c: CellStats) -> str:
    mark = "✓" if c.passes == c.episodes else ("✗" if c.passes == 0 else "~")
    return f"{mark} {c.passes}/{c.episodes} · {_fmt(c.metrics['nmae_mean'], 100.0, '%')}"


def separating_scenarios(results: Sequence[Mapping[str, Any]], passes: str, fails: str,
                         threshold: float = 0.5) -> list[str]:
    """Scenarios on which ``passes`` passes and ``fails`` fails, by pass rate over seeds
    (``> threshold`` and ``<= threshold`` respectively; with one episode: passed / failed)."""
    scenarios, _, cells = _matrix(results)
    out = []
    for s in scenarios:
        a, b = cells.get((s, passes)), cells.get((s, fails))
        if a is None or b is None:
            continue
        if a.pass_rate > threshold and b.pass_rate <= threshold:
            out.append(s)
    return out


#: The card's targets: at least this many fixed scenarios in which the fault-tolerant
#: controller passes and the classical baseline fails ...
TARGET_SEPARATING = 6
#: ... and at least this many in which the fault-tolerant controller fails.
TARGET_FAULT_TOLERANT_FAILS = 1


@dataclass(frozen=True)
class SeparationTargets:
    """How well a comparison separates a fault-tolerant controller from a classical baseline,
    against the card's targets (computed from a compare run by :func:`separation_targets`).

    Attributes:
        fault_tolerant, baseline: the two policies.
        separating: scenarios where ``fault_tolerant`` passes and ``baseline`` fails.
        fault_tolerant_fails: scenarios where ``fault_tolerant`` fails.
        target_separating, target_fails: the targets (:data:`TARGET_SEPARATING`,
            :data:`TARGET_FAULT_TOLERANT_FAILS`).
    """

    fault_tolerant: str
    baseline: str
    separating: tuple[str, ...]
    fault_tolerant_fails: tuple[str, ...]
    target_separating: int = TARGET_SEPARATING
    target_fails: int = TARGET_FAULT_TOLERANT_FAILS

    @property
    def met(self) -> bool:
        """Both targets reached."""
        return (len(self.separating) >= self.target_separating
                and len(self.fault_tolerant_fails) >= self.target_fails)

    def summary(self) -> str:
        """One markdown line with both counts and their targets."""
        verdict = "met" if self.met else "not met"
        return (f"`{self.fault_tolerant}` passes and `{self.baseline}` fails on "
                f"{len(self.separating)} scenario(s) (target >= {self.target_separating}); "
                f"`{self.fault_tolerant}` fails on {len(self.fault_tolerant_fails)} (target >= "
                f"{self.target_fails}): {verdict}.")


def separation_targets(results: Sequence[Mapping[str, Any]], fault_tolerant: str = "ndi-mpc",
                       baseline: str = "conventional", threshold: float = 0.5
                       ) -> SeparationTargets:
    """Count, from a compare run's results, the scenarios that separate ``fault_tolerant``
    from ``baseline`` and those ``fault_tolerant`` fails (pass rate over seeds ``<=
    threshold``); scenarios either policy did not fly are left out. Raises if a policy is
    absent."""
    scenarios, policies, cells = _matrix(results)
    for p in (fault_tolerant, baseline):
        if p not in policies:
            raise ValueError(f"policy {p!r} is not in the results; policies there: "
                             f"{policies}")
    flown = [s for s in scenarios if (s, fault_tolerant) in cells and (s, baseline) in cells]
    fails = tuple(s for s in flown if cells[(s, fault_tolerant)].pass_rate <= threshold)
    return SeparationTargets(fault_tolerant, baseline,
                             tuple(separating_scenarios(results, fault_tolerant, baseline,
                                                        threshold)), fails)


def cell_differences(results: Sequence[Mapping[str, Any]], a: str, b: str,
                     metric: str = "nmae_mean") -> dict[str, tuple[float, float | None]]:
    """Per scenario flown by both: (pass rate of ``a`` minus that of ``b``, mean ``metric`` of
    ``a`` minus that of ``b``, ``None`` if either is missing), e.g. ``ndi-mpc`` against
    ``ndi-pinv`` on the constraint-binding scenarios."""
    scenarios, _, cells = _matrix(results)
    out: dict[str, tuple[float, float | None]] = {}
    for s in scenarios:
        ca, cb = cells.get((s, a)), cells.get((s, b))
        if ca is None or cb is None:
            continue
        ma, mb = ca.metrics[metric].mean, cb.metrics[metric].mean
        out[s] = (ca.pass_rate - cb.pass_rate,
                  None if ma is None or mb is None else ma - mb)
    return out


def feasibility_label(row: Mapping[str, Any] | None) -> str:
    """The card's words for one scenario's feasibility row (``benchmarks/feasibility.py``'s
    JSON, ``scenarios`` entries): its label, or one derived from the trim (``shown
    infeasible`` when no trim was found, else ``open challenge`` with the smallest per-axis
    margin); ``no feasibility analysis`` without a row."""
    if row is None:
        return "no feasibility analysis"
    result = row.get("result") or {}
    margins = result.get("margins") or {}
    values = [m.get("margin") for m in margins.values() if isinstance(m, Mapping)]
    worst = min((v for v in values if isinstance(v, (int, float))), default=None)
    label = row.get("label") or ("shown infeasible" if not result.get("feasible")
                                 else "open challenge")
    text = f"{label} (trim: {row.get('trim', '?')}"
    if result.get("feasible") and worst is not None:
        text += f", smallest margin {worst:.2f}"
    return text + ")"


def unpassed_lines(results: Sequence[Mapping[str, Any]],
                   feasibility: Mapping[str, Mapping[str, Any]] | None) -> list[str]:
    """The card's section on the scenarios that no policy passes in any episode, each with
    its feasibility label (:func:`feasibility_label`; ``feasibility``: scenario -> row)."""
    scenarios, policies, cells = _matrix(results)
    none = [s for s in scenarios
            if all(cells[(s, p)].passes == 0 for p in policies if (s, p) in cells)]
    if not none:
        return []
    rows = feasibility or {}
    return ["", "Scenarios no policy passes in any episode, with their feasibility "
            "([feasibility](feasibility.md): can the damaged aircraft be trimmed with what is "
            "left, and with what margin):", ""] + [
        f"- {s}: {feasibility_label(rows.get(s))}" for s in none]


def card_markdown(results: Sequence[Mapping[str, Any]],
                  sees_fdi: Mapping[str, bool] | None = None, title: str = "Benchmark card",
                  image: str | None = None,
                  feasibility: Mapping[str, Mapping[str, Any]] | None = None,
                  sweeps: Sequence[Mapping[str, Any]] = ()) -> str:
    """The card as markdown: the scenario x policy matrix (pass rate, nMAE mean ± std over
    seeds), which policies read the FDI report, the scenarios no policy passes with their
    feasibility (``feasibility``: scenario -> row of ``benchmarks/feasibility.py``'s JSON),
    the sweeps' breaking points and lowest airspeeds (``sweeps``: :func:`load_sweeps`), the
    separating-scenario counts, and per cell the 95 % interval and the criteria that
    failed."""
    scenarios, policies, cells = _matrix(results)
    if not cells:
        raise ValueError("no results to make a card of")
    n_eps = sorted({c.episodes for c in cells.values()})
    seeds = sorted({s for c in cells.values() for s in c.seeds})
    env_kwargs = describe_env_kwargs((results[0].get("provenance") or {}).get("env_kwargs")
                                     or {})
    lines = [f"# {title}", "",
             f"{len(scenarios)} scenarios x {len(policies)} policies, {'/'.join(map(str, n_eps))}"
             f" seeded episode(s) per cell (seeds {seeds[0]}..{seeds[-1]}), env keywords "
             f"`{json.dumps(env_kwargs, sort_keys=True)}`. Cell: ✓ every episode passed every "
             "criterion, ✗ none did, ~ some did; passes/episodes; mean nMAE over the tracked "
             "states, mean ± sample standard deviation over the seeds. Generated by "
             "`ftfc-gym card` from a `ftfc-gym compare` run.", "", plant_line(results), ""]
    if image:
        lines += [f"![benchmark card]({image})", ""]
    lines += ["| scenario | " + " | ".join(f"`{p}`" for p in policies) + " |",
              "|---|" + "---|" * len(policies)]
    for s in scenarios:
        row = [_cell_text(cells[(s, p)]) if (s, p) in cells else "–" for p in policies]
        lines.append(f"| {s} | " + " | ".join(row) + " |")
    lines += unpassed_lines(results, feasibility)
    lines += ["", "Which policies read the FDI report (the `fdi` observation key):", ""]
    lines += [f"- `{p}`: {fdi_use(results, p, sees_fdi)}" for p in policies]
    lines += ["", "Scenarios that separate two policies (the first passes, the second fails; "
              "pass rate over seeds > 0.5 vs <= 0.5):", ""]
    for a in policies:
        for b in policies:
            if a != b:
                sep = separating_scenarios(results, a, b)
                if sep:
                    lines.append(f"- `{a}` passes, `{b}` fails: {len(sep)} ({', '.join(sep)})")
    if "ndi-mpc" in policies and "conventional" in policies:
        lines += ["", "Against the card's targets: "
                  + separation_targets(results).summary()]
    lines += smoothness_lines(results, policies)
    rank = {p: i for i, p in enumerate(policies)}  # the sweeps' columns in the card's order
    lines += sweep_lines(sorted(sweeps, key=lambda w: rank.get(str(w.get("policy")),
                                                                len(rank))))
    lines += ["", "## Per cell", "",
              "| scenario | policy | passes | nMAE (95 % CI of the mean) | recovery, s | "
              "failed criteria (episodes) |", "|---|---|---|---|---|---|"]
    for s in scenarios:
        for p in policies:
            c = cells.get((s, p))
            if c is None:
                continue
            nm = c.metrics["nmae_mean"]
            ci = (f" ({100 * (nm.mean - nm.ci95):.1f} .. {100 * (nm.mean + nm.ci95):.1f})"
                  if nm.mean is not None and nm.ci95 is not None else "")
            rec = c.metrics["recovery_time_s"]
            rec_txt = _fmt(rec, 1.0, "") + (f" ({rec.missing} never)" if rec.missing else "")
            failed = ", ".join(f"{k} ({v})" for k, v in sorted(c.failed.items())) or "–"
            lines.append(f"| {s} | `{p}` | {c.passes}/{c.episodes} | "
                         f"{_fmt(nm, 100.0, '%')}{ci} | {rec_txt} | {failed} |")
    return "\n".join(lines) + "\n"


_SMOOTH_GROUPS = ("aileron", "elevator", "stabiliser", "rudder", "spoiler")


def smoothness_table(results: Sequence[Mapping[str, Any]], policies: Sequence[str]
                     ) -> dict[str, dict[str, float | None]]:
    """Per policy, over all its episodes that record one: the mean FFT smoothness of the
    surface commands and the mean command rate per surface group (normalised units per
    second; :mod:`ftfc_gym.assessment.smoothness`); ``None`` where no episode says."""
    out: dict[str, dict[str, float | None]] = {}
    for p in policies:
        sms: list[float] = []
        rates: dict[str, list[float]] = {g: [] for g in _SMOOTH_GROUPS}
        for rec in results:
            if rec.get("policy") != p:
                continue
            for ep in rec.get("episodes") or ():
                sm = ep.get("smoothness") if isinstance(ep, Mapping) else None
                if not isinstance(sm, Mapping):
                    continue
                sms.append(float(sm["fft_smoothness"]))
                for g, v in (sm.get("command_rate") or {}).items():
                    if g in rates:
                        rates[g].append(float(v))
        row: dict[str, float | None] = {"fft_smoothness": sum(sms) / len(sms) if sms else None}
        row.update({g: (sum(v) / len(v) if v else None) for g, v in rates.items()})
        out[p] = row
    return out


def smoothness_lines(results: Sequence[Mapping[str, Any]], policies: Sequence[str]
                     ) -> list[str]:
    """The card's smoothness table (nothing when no episode records smoothness)."""
    table = smoothness_table(results, policies)
    if all(row["fft_smoothness"] is None for row in table.values()):
        return []
    groups = [g for g in _SMOOTH_GROUPS if any(row[g] is not None for row in table.values())]
    lines = ["", "Smoothness of the surface commands, mean over every episode (FFT smoothness of "
             "Mysore et al. 2021, x 1000; mean command rate per surface group in normalised "
             "travel per second; lower is smoother):", "",
             "| policy | FFT smoothness | " + " | ".join(groups) + " |",
             "|---|---|" + "---|" * len(groups)]
    for p, row in table.items():
        sm = row["fft_smoothness"]
        cells = [f"{1000 * sm:.2f}" if sm is not None else "–"]
        cells += [f"{row[g]:.2f}" if row[g] is not None else "–" for g in groups]
        lines.append(f"| `{p}` | " + " | ".join(cells) + " |")
    return lines


def spread_table(records: Sequence[Mapping[str, Any]]) -> str:
    """Markdown table of one scenario's policies over their seeds: pass rate and, per metric of
    :data:`CARD_METRICS`, mean ± standard deviation [95 % interval of the mean]."""
    head = ["policy", "pass rate"] + [f"{lab}{f' ({u})' if u else ''}"
                                      for lab, _, u in CARD_METRICS.values()]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for rec in records:
        c = cell_stats(rec)
        row = [f"`{c.policy}`", f"{c.passes}/{c.episodes} ({100 * c.pass_rate:.0f} %)"]
        for key, (_, factor, _) in CARD_METRICS.items():
            st = c.metrics[key]
            txt = _fmt(st, factor, "", digits=2)
            if st.ci95 is not None and st.mean is not None:
                txt += (f" [{factor * (st.mean - st.ci95):.2f}, "
                        f"{factor * (st.mean + st.ci95):.2f}]")
            if st.missing:
                txt += f" ({st.missing} never)"
            row.append(txt)
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def card_heatmap(results: Sequence[Mapping[str, Any]], path: str | Path,
                 sees_fdi: Mapping[str, bool] | None = None) -> Path:
    """The card as a heat map PNG: one row per scenario, one column per policy; colour = pass
    rate (red 0 to green 1), text = passes/episodes and nMAE mean ± std. Columns of policies
    that read the FDI report are marked "(FDI)"."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LinearSegmentedColormap
    from matplotlib.figure import Figure

    scenarios, policies, cells = _matrix(results)
    if not cells:
        raise ValueError("no results to make a card of")
    rates = [[cells[(s, p)].pass_rate if (s, p) in cells else math.nan for p in policies]
             for s in scenarios]
    fig = Figure(figsize=(2.0 + 1.9 * len(policies), 1.0 + 0.42 * len(scenarios)),
                 layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    cmap = LinearSegmentedColormap.from_list("pass", ["#d7301f", "#fdd49e", "#1a9850"])
    img = ax.imshow(rates, cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
    for i, s in enumerate(scenarios):
        for j, p in enumerate(policies):
            c = cells.get((s, p))
            if c is None:
                continue
            nm = c.metrics["nmae_mean"]
            txt = f"{c.passes}/{c.episodes}"
            if nm.mean is not None:
                txt += f"\n{100 * nm.mean:.1f}" + (f"±{100 * nm.std:.1f}" if c.episodes > 1
                                                  and nm.std is not None else "") + " %"
            ax.text(j, i, txt, ha="center", va="center", fontsize=7)
    labels = [p if not fdi_use(results, p, sees_fdi).startswith("yes") else f"{p}\n(FDI)"
              for p in policies]
    ax.set_xticks(range(len(policies)), labels, fontsize=8)
    ax.set_yticks(range(len(scenarios)), scenarios, fontsize=8)
    ax.xaxis.tick_top()
    fig.colorbar(img, ax=ax, label="pass rate over seeds", shrink=0.6)
    import io

    from ftfc_gym.evaluation.files import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format="png")
    return atomic_write_bytes(Path(path), buf.getvalue())


def load_sweeps(paths: Sequence[str | Path]) -> list[dict[str, Any]]:
    """The sweep JSONs (``ftfc-gym sweep --json``, ``benchmarks/breaking_points.py``'s
    ``sweeps/``) in ``paths``: files, or folders whose ``*.json`` files are read in name
    order (the folder's other JSON files are skipped).

    Raises:
        UserInputError: a path that does not exist, or a file given by name that is not a
            sweep's JSON (named)."""
    from ftfc_gym.errors import UserInputError

    def read(path: Path) -> dict[str, Any] | None:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise UserInputError(f"--sweeps {str(path)!r}: cannot read it ({exc})") from None
        ok = isinstance(data, dict) and {"policy", "scenario", "over", "points"} <= set(data)
        return data if ok else None

    out: list[dict[str, Any]] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            out += [d for f in sorted(path.glob("*.json")) if (d := read(f)) is not None]
        elif path.is_file():
            data = read(path)
            if data is None:
                raise UserInputError(f"--sweeps {str(path)!r}: not the JSON of a sweep "
                                     "(ftfc-gym sweep --json)")
            out.append(data)
        else:
            raise UserInputError(f"--sweeps {str(path)!r}: no such file or folder")
    return out


def sweep_lines(sweeps: Sequence[Mapping[str, Any]]) -> list[str]:
    """The card's sections of sweep results: the breaking severity per graded failure kind
    (GTM resilience studies' margin, Matsutani et al. 2009) and the lowest airspeed each
    policy passes, per scenario; each says how a value passes."""
    from ftfc_gym.evaluation.sweep import (
        breaking_point_markdown,
        breaking_point_table,
        lowest_passing_markdown,
    )

    lines: list[str] = []
    for over, title, fmt in (("severity", "Breaking points: failure severity",
                              breaking_point_markdown),
                             ("airspeed", "Lowest airspeed passed", lowest_passing_markdown)):
        group = [s for s in sweeps if s.get("over") == over]
        if not group:
            continue
        rules = sorted({str(s.get("passing_rule", "")) for s in group})
        ranges = sorted({tuple(s.get("range") or ()) for s in group})
        lines += ["", f"## {title}", "",
                  ("The severity (0: no failure, 1: the failure at its full magnitude) at "
                   "which each policy first fails, found by `ftfc-gym sweep --over severity`; "
                   "`passes all`: it passes at full severity."
                   if over == "severity" else
                   "The lowest calibrated airspeed at which each policy passes, found by "
                   "`ftfc-gym sweep --over airspeed` from the fast end of the range down."),
                  f"Range{'s' if len(ranges) > 1 else ''}: "
                  + "; ".join(" to ".join(f"{v:g}" for v in r) for r in ranges)
                  + ". " + " ".join(r[0].upper() + r[1:] + "." for r in rules if r), "",
                  fmt(breaking_point_table(group)).rstrip("\n")]
    return lines


def load_feasibility(path: str | Path) -> dict[str, dict[str, Any]]:
    """``benchmarks/feasibility.py``'s JSON as scenario -> row.

    Raises:
        UserInputError: the file cannot be read or is not that JSON (named)."""
    from ftfc_gym.errors import UserInputError

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        rows = data["scenarios"]
        return {str(r["scenario"]): dict(r) for r in rows}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserInputError(f"--feasibility {str(path)!r}: not the JSON of "
                             f"benchmarks/feasibility.py ({exc})") from None


def write_card(results: Sequence[Mapping[str, Any]] | str | Path, out_dir: str | Path,
               sees_fdi: Mapping[str, bool] | None = None, name: str = "card",
               feasibility: Mapping[str, Mapping[str, Any]] | None = None,
               sweeps: Sequence[Mapping[str, Any]] = ()) -> list[Path]:
    """Write ``<name>.md``, ``<name>.png`` and ``<name>.json`` (the cell statistics) into
    ``out_dir`` from a results list or a ``results.json`` path, with the feasibility rows
    (:func:`load_feasibility`) and sweep results (:func:`load_sweeps`) if given; returns the
    paths."""
    from ftfc_gym.evaluation.store import atomic_write_bytes

    res = load_results(results) if isinstance(results, (str, Path)) else list(results)
    out = Path(out_dir)
    png = card_heatmap(res, out / f"{name}.png", sees_fdi)
    md = atomic_write_bytes(out / f"{name}.md",
                            card_markdown(res, sees_fdi, image=png.name,
                                          feasibility=feasibility,
                                          sweeps=sweeps).encode("utf-8"))
    _, _, cells = _matrix(res)
    stats = [c.to_dict() for c in cells.values()]
    js = atomic_write_bytes(out / f"{name}.json",
                            (json.dumps(stats, indent=1, allow_nan=False) + "\n").encode())
    return [md, png, js]


def parse_sees_fdi(text: str) -> dict[str, bool]:
    """``"sac:a.zip=yes,ppo:b.zip=no"`` -> ``{"sac:a.zip": True, "ppo:b.zip": False}``."""
    out: dict[str, bool] = {}
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        name, sep, value = item.rpartition("=")
        if not sep or not name or value.lower() not in ("yes", "no", "true", "false"):
            raise ValueError(f"bad --sees-fdi entry {item!r}; give POLICY=yes or POLICY=no, "
                             "comma-separated")
        out[name] = value.lower() in ("yes", "true")
    return out

