"""Model cards of the shipped agents, and shipping a trained run into the package.

:func:`ship_agent` copies a run's ``best.zip`` (the held-out best, see
:mod:`ftfc_gym.training.train`) to ``ftfc_gym/controllers/agents/<name>/model.zip`` and writes
beside it:

* ``card.json``: algorithm, back end and versions, hyperparameters, env ID, keywords and
  scenario distribution, the plant version, plant-source hash and observation regime it was
  trained in (:func:`training_versions`) and those its evaluation flew (``evaluation_plant``),
  seed, timesteps, wall time and machine, the command that reproduces it, the learning curve,
  the evaluation table on every fixed scenario of its task (the evaluation runner's own
  episodes and criteria, seeds 0-4, sensor noise and light turbulence on), the quality bars
  with their outcome, and a reference episode (scenario, seed, nMAE) that the test suite
  re-flies;
* ``card.md``: the same for people;
* ``learning_curve.png``: held-out nMAE and survival rate against env steps.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shlex
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ftfc_gym.assessment.metrics import DVK_FLOOR_RAD
from ftfc_gym.assessment.report import Report
from ftfc_gym.controllers.agents import AGENTS, AGENTS_DIR
from ftfc_gym.controllers.rl.policy import read_model_member
from ftfc_gym.controllers.rl.versions import record_plant_version
from ftfc_gym.evaluation.records import VERSION_KEYS
from ftfc_gym.training.agents import recipe_command
from ftfc_gym.training.model_files import compact_model_zip
from ftfc_gym.training.serialise import jsonable

__all__ = ["EVAL_ENV_KWARGS", "EVAL_SEEDS", "LEGACY_OBSERVATION_REGIME", "REFERENCE_SCENARIO",
           "evaluate_agent_table", "kept_envelope", "refresh_card", "refresh_cards",
           "ship_agent", "training_versions"]

#: ``gym.make`` keywords of the card's evaluation (the campaigns' noisy defaults).
EVAL_ENV_KWARGS: Mapping[str, Any] = {"sensor_noise": True, "turbulence": "light"}
EVAL_SEEDS: tuple[int, ...] = (0, 1, 2)
"""Seeds of the card's evaluation table (the reference scenario of the task gets
:data:`BAR_SEEDS`)."""
BAR_SEEDS: tuple[int, ...] = (0, 1, 2, 3, 4)
"""Seeds of the reference scenario: the quality bar is a mean over 5 evaluation seeds."""

#: The reference episode of each task the test suite re-flies (scenario, seed 0).
REFERENCE_SCENARIO: Mapping[str, str] = {"rate": "nominal", "attitude": "nominal-attitude"}

#: The single-fault rate scenarios of the agents' survival bar (``rudder-hardover-both`` excluded:
#: no policy holds it).
SINGLE_FAULT_RATE_SCENARIOS: tuple[str, ...] = ("stabiliser-runaway", "elevator-stuck",
                                                "aileron-stuck", "rudder-hardover",
                                                "hydraulic-loss-1-4", "engine-failure")

_NMAE_BARS: Mapping[str, float] = {"rate": 0.03, "attitude": 0.08}
"""The agents' tracking bar per task: the largest mean nMAE over :data:`BAR_SEEDS` on the
task's :data:`REFERENCE_SCENARIO`, in :data:`EVAL_ENV_KWARGS` (project targets: 3 % on
``nominal``, where ``ndi-mpc`` scores about 2 %; 8 % on ``nominal-attitude``, where it scores
about 7 %)."""

LEGACY_OBSERVATION_REGIME = "privileged"
"""The regime of a training record that does not name one: before records named it, every
observation held every channel, the truth channels (thrust, alphadot) included."""


def training_versions(record: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`~ftfc_gym.evaluation.records.VERSION_KEYS` (what a card states of the plant
    and the observation an agent was trained in, at its top level, and evaluated in, under
    ``evaluation_plant``) of training record ``record``: its own, or for a record
    written before records named them, plant version
    :data:`~ftfc_gym.controllers.rl.versions.LEGACY_PLANT_VERSION` (or its ``plant_version``
    keyword), source hash ``None`` (not recorded) and :data:`LEGACY_OBSERVATION_REGIME`."""
    regime = record.get("observation_regime")
    return {"plant_version": record_plant_version(record),
            "plant_source_hash": record.get("plant_source_hash"),
            "observation_regime": regime if isinstance(regime, str)
            else LEGACY_OBSERVATION_REGIME}


def _fixed_scenarios(task: str, policy: str, fdi_mode: str | None) -> list[str]:
    """The fixed scenarios of ``task`` that ``policy`` can fly in its FDI regime."""
    from ftfc_gym.controllers.registry import policy_flies
    from ftfc_gym.envs.scenarios import get_scenario, list_scenarios

    out = []
    for s in list_scenarios():
        if s.get("randomised", False):
            continue
        sc = get_scenario(s["name"])
        if sc.task == task and policy_flies(policy, task, fdi_mode or sc.fdi_mode):
            out.append(s["name"])
    return out


def kept_envelope(report: Report, terminated: bool) -> bool:
    """True if an episode ended without a termination and its assessment ``report`` passed
    every envelope criterion (:attr:`~ftfc_gym.assessment.report.Report.envelope_kept`).

    The env terminates only past a departed-aircraft envelope (90 deg bank, for one); an
    aircraft that reaches the episode's end at 60 deg bank and rolling has survived it, but it
    is in an upset (the assessment's ``bank_max``, 45 deg), so it has not held the fault.
    """
    return not terminated and report.envelope_kept


def evaluate_agent_table(policy: str, env_id: str, task: str, fdi_mode: str | None,
                         seeds: Sequence[int] = EVAL_SEEDS, scenarios: Sequence[str] | None = None,
                         workers: int = 1) -> list[dict[str, Any]]:
    """One row per fixed scenario of ``task``: ``policy`` flown with the runner, ``seeds``,
    :data:`EVAL_ENV_KWARGS` (and ``fdi_mode``); mean and worst nMAE, and the counts of
    episodes passed, survived (no termination) and held (survived inside the flight envelope,
    :func:`kept_envelope`).
    ``workers`` episodes fly at once (:func:`~ftfc_gym.evaluation.runner.run_jobs`; the
    records do not depend on it)."""
    from ftfc_gym.evaluation.records import EvaluationJob
    from ftfc_gym.evaluation.runner import run_jobs

    kwargs = dict(EVAL_ENV_KWARGS)
    if fdi_mode is not None:
        kwargs["fdi_mode"] = fdi_mode
    names = list(scenarios or _fixed_scenarios(task, policy, fdi_mode))
    plan = [(sc, BAR_SEEDS if sc == REFERENCE_SCENARIO.get(task) else tuple(seeds))
            for sc in names]
    jobs = [EvaluationJob(policy=policy, env_id=env_id, scenario=sc, seed=int(seed),
                          env_kwargs=kwargs)
            for sc, run_seeds in plan for seed in run_seeds]
    records = iter(run_jobs(jobs, workers=workers, progress=False))
    rows = []
    for sc, run_seeds in plan:
        nmaes, dvk, passed, survived, held = [], [], 0, 0, 0
        for _ in run_seeds:
            rec = next(records)
            ep = rec.episode
            metrics = ep.get("metrics") or {}
            value = metrics.get("nmae_mean")
            if value is not None and math.isfinite(value):
                nmaes.append(float(value))
            value = metrics.get("nmae_dvk_mean")  # the attitude task's anchor definition
            if value is not None and math.isfinite(value):
                dvk.append(float(value))
            passed += bool(ep.get("passed"))
            survived += not bool(ep.get("terminated"))
            held += kept_envelope(rec.report, bool(ep.get("terminated")))
        rows.append({"scenario": sc, "episodes": len(run_seeds), "passed": passed,
                     "survived": survived, "held": held,
                     "nmae_mean": sum(nmaes) / len(nmaes) if nmaes else None,
                     "nmae_worst": max(nmaes) if nmaes else None,
                     **({"nmae_dvk_mean": sum(dvk) / len(dvk)} if dvk else {})})
    return rows


def _reference_episode(policy: str, env_id: str, task: str, fdi_mode: str | None
                       ) -> dict[str, Any]:
    from ftfc_gym.evaluation.records import EvaluationJob
    from ftfc_gym.evaluation.runner import run_episode

    kwargs = dict(EVAL_ENV_KWARGS)
    if fdi_mode is not None:
        kwargs["fdi_mode"] = fdi_mode
    sc = REFERENCE_SCENARIO[task]
    rec = run_episode(EvaluationJob(policy=policy, env_id=env_id, scenario=sc, seed=0,
                                    env_kwargs=kwargs))
    return {"scenario": sc, "seed": 0, "env_kwargs": kwargs,
            "nmae_mean": rec.episode["metrics"].get("nmae_mean"),
            **rec.versions}


def _plot_curve(curve: Sequence[Mapping[str, Any]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [c["timesteps"] for c in curve]
    nmae = [100 * c["nmae_mean"] if c.get("nmae_mean") is not None else math.nan for c in curve]
    surv = [c["survival_rate"] for c in curve]
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(steps, nmae, "o-", color="tab:blue", label="held-out nMAE")
    ax.set_xlabel("env steps")
    ax.set_ylabel("nMAE, %", color="tab:blue")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(steps, surv, "s--", color="tab:red", label="survival rate")
    ax2.set_ylim(0, 1.05)
    ax2.set_ylabel("survival rate", color="tab:red")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _segments_markdown(segments: Sequence[Mapping[str, Any]]) -> list[str]:
    """The run's segments with the code each ran (a run resumed across commits is not what
    one fresh run of the command gives: the card says so)."""
    lines = ["Training segments:", "", "| segment | steps | wall time | code |",
             "|---|---|---|---|"]
    codes = set()
    for seg in segments:
        code = seg.get("code") or {}
        rev = code.get("revision")
        codes.add(rev)
        shown = ("not recorded" if rev is None else
                 f"`{rev[:10]}`{' (uncommitted changes)' if code.get('dirty') else ''}")
        lines.append(f"| {seg['segment']} | {int(seg['start_step']):,}-"
                     f"{int(seg.get('end_step', seg['start_step'])):,} | "
                     f"{float(seg.get('wall_s', 0.0)) / 60:.0f} min | {shown} |")
    if len(codes) > 1:
        lines += ["", "The segments ran different code (revisions not recorded before the "
                  "segments recorded them), so one fresh run of the command above is not "
                  "the same training; see `docs/rl-baselines.md`."]
    return [*lines, ""]


def _reward_markdown(env_kwargs: Mapping[str, Any]) -> str:
    """The card's reward row: each term of the training reward (the ``reward`` keyword, else
    the env's :data:`~ftfc_gym.envs.rewards.DEFAULT_REWARD`) with its weight, and its error
    scales in deg or deg/s (the tracked states are angles and rates)."""
    from ftfc_gym.envs.rewards import resolve_reward

    spec = env_kwargs.get("reward")
    parts = []
    for term in resolve_reward(spec):
        text = f"{term.name} {getattr(term, 'bonus', getattr(term, 'weight', None)):g}"
        scales = getattr(term, "scales", None) or {}
        if scales:
            text += " (scales " + ", ".join(f"{k} {math.degrees(v):g}"
                                            for k, v in scales.items()) + ")"
        parts.append(text)
    return ("" if spec is not None else "the env's default: ") + "; ".join(parts)


def _plant_markdown(versions: Mapping[str, Any], env_id: str) -> str:
    """One card row's text: plant version, source hash (short) and observation regime."""
    from ftfc_gym.aircraft.plant_sources import short_hash

    sha = versions.get("plant_source_hash")
    text = (f"plant {versions.get('plant_version') or 'not recorded'}, source hash "
            + (f"`{short_hash(sha)}`" if sha else "not recorded (before records named it)"))
    regime = versions.get("observation_regime") or "not recorded"
    if not sha and regime == LEGACY_OBSERVATION_REGIME:  # trained before records named it
        return text + (f"; observation regime {regime} (the v0 observation contract: every "
                       "channel, thrust and alphadot included)")
    contract = env_id.rpartition("-")[2]
    return text + f"; observation regime {regime} (the {contract} observation contract)"


def _markdown(card: Mapping[str, Any]) -> str:
    t = card["training"]
    trained = {k: card[k] for k in VERSION_KEYS} if all(k in card for k in VERSION_KEYS) \
        else training_versions(t)
    evaluated = card.get("evaluation_plant") or trained
    lines = [f"# {card['name']}", "", card["description"], "",
             "| | |", "|---|---|",
             f"| algorithm | {card['algorithm']} ({card['backend']}) |",
             f"| env | `{card['env_id']}`, scenario `{card['scenario']}` |",
             f"| observation | FDI report {'seen' if card['sees_fdi'] else 'not seen'}; "
             f"sensor noise and light turbulence in training |",
             f"| trained on | {_plant_markdown(trained, card['env_id'])} |",
             f"| reward | {_reward_markdown(card['env_kwargs'])} |",
             f"| timesteps | {t['trained_timesteps']:,} trained; this model is the held-out best "
             f"at {card['checkpoint_timesteps']:,} |",
             f"| wall time | {t['wall_time_s'] / 3600:.2f} h in {len(t['segments'])} segment(s), "
             f"{t['machine'].get('cpu_count')} cores ({t['machine'].get('processor')}) |",
             f"| seed | {t['seed']} |", "",
             *_use_markdown(card),
             "Reproduce (a fresh run from this command; resumable):", "",
             f"```\n{card['command']}\n```", "",
             *_segments_markdown(t["segments"]),
             "![learning curve](learning_curve.png)", "",
             f"## Evaluation (runner and criteria of `ftfc-gym compare`, seeds "
             f"{', '.join(str(s) for s in card['evaluation_seeds'])} (the reference scenario "
             f"{', '.join(str(s) for s in BAR_SEEDS)}), sensor noise with its per-episode "
             f"biases and light turbulence, as in training; the benchmark card flies the noise "
             f"without the biases)", "",
             f"Flown on {_plant_markdown(evaluated, card['env_id'])}.", "",
             "(held: survived inside the flight envelope, every envelope criterion passed)"]
    dvk = any("nmae_dvk_mean" in r for r in card["evaluation"])
    if dvk:
        lines += ["", "nMAE (DvK): the mean nMAE under Dally & van Kampen (2022)'s definition "
                      f"(each error over the reference's range, at least "
                      f"{math.degrees(DVK_FLOOR_RAD):g} deg), the one their 2.64 % is quoted "
                      "under."]
    lines += ["", "| scenario | passed | survived | held | nMAE mean | nMAE worst |"
              + (" nMAE (DvK) |" if dvk else ""), "|---|---|---|---|---|---|"
              + ("---|" if dvk else "")]
    for r in card["evaluation"]:
        mean = "-" if r["nmae_mean"] is None else f"{100 * r['nmae_mean']:.2f} %"
        worst = "-" if r["nmae_worst"] is None else f"{100 * r['nmae_worst']:.2f} %"
        anchor = "-" if r.get("nmae_dvk_mean") is None else f"{100 * r['nmae_dvk_mean']:.2f} %"
        lines.append(f"| {r['scenario']} | {r['passed']}/{r['episodes']} | "
                     f"{r['survived']}/{r['episodes']} | {r['held']}/{r['episodes']} | "
                     f"{mean} | {worst} |" + (f" {anchor} |" if dvk else ""))
    lines += ["", "## Quality bars", ""]
    for b in card["quality_bars"]:
        lines.append(f"- {'met' if b['met'] else '**missed**'}: {b['bar']} ({b['measured']})")
    lines += ["", "Hyperparameters (from `ftfc_gym/training/hyperparams/"
              f"{card['algorithm']}.yml`):", "", "```json",
              json.dumps(t["settings"], indent=1), "```", ""]
    return "\n".join(lines)


def _use_markdown(card: Mapping[str, Any]) -> list[str]:
    """How to fly the agent: through ftfc-gym (its numpy actor) and through SB3's own calls."""
    name = card["name"]
    scenario = "nominal-attitude" if card["task"] == "attitude" else "nominal"
    return ["Fly it with ftfc-gym (`ftfc_gym.make_policy(\"" + name + "\", env)` on the plain "
            "env: the agent's numpy actor, which needs neither torch nor JAX), or with "
            "Stable-Baselines3's own tools:", "",
            "```python",
            "import gymnasium as gym, ftfc_gym.agents",
            f'model = ftfc_gym.agents.load("{name}")  # {card["algorithm"]} on '
            f'{card["backend"]}',
            f'env = gym.make(ftfc_gym.agents.env_id("{name}"), '
            f'**ftfc_gym.agents.env_kwargs("{name}", scenario="{scenario}"))',
            "```", "",
            "`model.predict(obs)` and `stable_baselines3.common.evaluation.evaluate_policy(model, "
            "env)` then work unchanged: the env is the training env behind the observation and "
            "action transform stored in the checkpoint.", ""]


def _bars(recipe: Any, table: Sequence[Mapping[str, Any]], zero_nominal: float | None
          ) -> list[dict[str, Any]]:
    """The agents' quality bars that apply to ``recipe``'s agent: tracking and beating trim
    hold on ``nominal`` (rate task), tracking on ``nominal-attitude`` (attitude task), and
    survival of the single faults (agents trained on a
    fault distribution, ``random-faults``)."""
    by = {r["scenario"]: r for r in table}
    bars = []
    task = recipe.task
    scenario = REFERENCE_SCENARIO.get(task)
    ref = by.get(scenario) if scenario is not None else None
    if task in _NMAE_BARS and ref is not None and ref["nmae_mean"] is not None:
        v, bar = ref["nmae_mean"], _NMAE_BARS[task]
        dvk = ref.get("nmae_dvk_mean")
        anchor = ("" if dvk is None else
                  f"; {100 * dvk:.2f} % under Dally & van Kampen's definition")
        bars.append({"bar": f"nMAE <= {100 * bar:g} % on {scenario}, mean over "
                            f"{len(BAR_SEEDS)} seeds",
                     "met": v <= bar, "measured": f"{100 * v:.2f} %{anchor}"})
        if task == "rate" and zero_nominal is not None:
            bars.append({"bar": f"beats trim hold (zero) on {scenario}", "met": v < zero_nominal,
                         "measured": f"{100 * v:.2f} % vs zero {100 * zero_nominal:.2f} %"})
    if task == "rate" and recipe.scenario == "random-faults":
        single = [r for r in table if r["scenario"] in SINGLE_FAULT_RATE_SCENARIOS]
        lost = [r["scenario"] for r in single if r["survived"] < r["episodes"]]
        upset = [r["scenario"] for r in single
                 if r["held"] < r["episodes"] and r["scenario"] not in lost]
        measured = "; ".join([*([f"departed in {lost}"] if lost else []),
                              *([f"left the flight envelope in {upset}"] if upset else [])])
        bars.append({"bar": "survives every fixed single-fault rate scenario except "
                            "rudder-hardover-both, inside the flight envelope (no "
                            "termination, every envelope criterion passed)",
                     "met": not lost and not upset, "measured": measured or "all held"})
    return bars


def _differing_settings(trained: Mapping[str, Any], want: Any) -> dict[str, Any]:
    """The settings of ``trained`` (a run record's ``settings``) that differ from ``want`` (a
    :class:`~ftfc_gym.training.hyperparams.TrainingSettings`), by ``--hyperparam`` key, with
    the trained value: algorithm keywords, ``n_envs``, the wrapper (``env_wrapper``) and the
    CAPS regulariser (``caps``)."""
    from ftfc_gym.envs.scaling import TransformConfig
    from ftfc_gym.training.hyperparams import WRAPPER_NAME

    out: dict[str, Any] = {}
    kwargs = dict(trained.get("kwargs") or {})
    for key in sorted({*kwargs, *want.kwargs}):
        if jsonable(kwargs.get(key)) != jsonable(want.kwargs.get(key)):
            out[key] = jsonable(kwargs.get(key))
    if "n_envs" in trained and int(trained["n_envs"]) != want.n_envs:
        out["n_envs"] = int(trained["n_envs"])
    if "transform" in trained:
        then = TransformConfig.from_dict(trained["transform"])
        if then != want.transform:
            out["env_wrapper"] = [{WRAPPER_NAME: then.to_dict()}]
    caps_now = None if want.caps is None else want.caps.to_dict()
    if trained.get("caps") != caps_now:  # a record written before caps existed has none
        out["caps"] = trained.get("caps")
    return out


def pinned_hyperparams(trained: Mapping[str, Any], recipe: Any) -> list[str]:
    """``--hyperparam`` options that make a card's command train what the run trained.

    ``trained`` is the run record's ``settings`` (:meth:`TrainingSettings.to_dict`). Every
    algorithm keyword, ``n_envs`` and the wrapper's transform that differ from the package's
    current hyperparameter file are pinned, so the command reproduces the agent after the
    file's defaults change (an agent trained before a change keeps its own settings).
    """
    from ftfc_gym.training.hyperparams import load_settings

    if not trained:
        return []
    now = load_settings(recipe.algorithm, recipe.env_id, recipe.backend)
    kwargs = dict(trained.get("kwargs") or {})
    out: list[str] = []
    for key, value in _differing_settings(trained, now).items():
        if key in kwargs or key in ("n_envs", "env_wrapper", "caps"):  # a key the run never set
            out += ["--hyperparam", f"{key}={json.dumps(value)}"]  # keeps the file's value
    return out


def _card_command(recipe: Any, record: Mapping[str, Any], run: str | Path) -> str:
    """The command that trains what ``record``'s run (folder ``run``) trained, its settings
    pinned (:func:`pinned_hyperparams`).

    Raises:
        ValueError: the run is a fine-tuning (``--init-from``): one command from scratch does
            not train it, and cards of fine-tuned runs are not supported.
    """
    if record.get("init_from"):
        raise ValueError(f"{run}: a fine-tuned run (--init-from {record['init_from']}); cards "
                         f"of fine-tuned runs are not supported")
    # the pins name every setting that differs from the file, the recipe's own overrides
    # included, so the recipe's --hyperparam options would only repeat them
    bare = dataclasses.replace(recipe, hyperparams={})
    return shlex.join(recipe_command(bare, f"results/agents/{recipe.name}",
                                     record["trained_timesteps"])
                      + pinned_hyperparams(record.get("settings") or {}, recipe))


def _check_recipe_env_kwargs(name: str, recipe: Any, record: Mapping[str, Any],
                             run: Path) -> None:
    """Refuse a run trained with other ``gym.make`` keywords (noise, FDI mode, reward) than
    the recipe's (the record's ``scenario`` is checked on its own)."""
    trained = {k: v for k, v in dict(record.get("env_kwargs") or {}).items() if k != "scenario"}
    if jsonable(trained) != jsonable(dict(recipe.env_kwargs)):
        raise ValueError(f"{run}: trained with env kwargs {jsonable(trained)}, the recipe "
                         f"of {name!r} has {jsonable(dict(recipe.env_kwargs))}")


def _check_recipe_settings(name: str, recipe: Any, record: Mapping[str, Any],
                           run: Path) -> None:
    """Refuse a run whose settings are not the recipe's: the package's hyperparameter file
    with the recipe's ``hyperparams`` applied (records without settings are not checked)."""
    from ftfc_gym.training.hyperparams import load_settings

    trained = record.get("settings")
    if not trained:
        return
    want = load_settings(recipe.algorithm, recipe.env_id, recipe.backend, recipe.hyperparams)
    diff = _differing_settings(trained, want)
    if diff:
        parts = ", ".join(k if k in ("n_envs", "env_wrapper") else
                          f"{k}: run {v!r}, recipe {jsonable(want.kwargs.get(k))!r}"
                          for k, v in diff.items())
        raise ValueError(f"{run}: trained with other hyperparameters than the recipe of "
                         f"{name!r} ({parts})")


def ship_agent(name: str, run_dir: str | Path, seeds: Sequence[int] = EVAL_SEEDS,
               scenarios: Sequence[str] | None = None, workers: int = 1) -> Path:
    """Copy the run's ``best.zip`` into the package as agent ``name`` and write its card
    (its evaluation flies ``workers`` episodes at once, with the observation and action
    contract of the run: a provisional card names the run's plant and keywords before the
    evaluation, since every evaluation of a shipped agent takes its contract from the card).
    If anything fails after the copy (the evaluation), the agent's previous files are put back.

    Raises:
        ValueError: unknown agent name, bad ``workers``, or a run folder without ``best.zip`` and
            ``train.json``, or one trained with another recipe than the agent's, or a
            fine-tuned run (``--init-from``: not supported). Raised before anything is copied.
    """
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; agents: {list(AGENTS)}")
    _check_workers(workers)  # before anything is copied into the package (run_jobs would
    # only say so after the model file had been replaced)
    recipe = AGENTS[name]
    run = Path(run_dir)
    best, record_file = run / "best.zip", run / "train.json"
    if not best.is_file() or not record_file.is_file():
        raise ValueError(f"{run}: not a finished run folder (needs best.zip and train.json)")
    record = _portable(json.loads(record_file.read_text()), run, name)
    for key, want in (("algorithm", recipe.algorithm), ("backend", recipe.backend),
                      ("env_id", recipe.env_id), ("scenario", recipe.scenario)):
        if record.get(key) != want:
            raise ValueError(f"{run}: trained with {key}={record.get(key)!r}, the recipe of "
                             f"{name!r} has {want!r}")
    _check_recipe_env_kwargs(name, recipe, record, run)
    _check_recipe_settings(name, recipe, record, run)
    command = _card_command(recipe, record, run)  # refuses a fine-tuned run, before copying
    member = read_model_member(best) or {}
    best_at = int((member.get("training") or {}).get("best_at_timesteps",
                                                     record["trained_timesteps"]))
    folder = AGENTS_DIR / name
    folder.mkdir(exist_ok=True)
    previous = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    try:
        shutil.copy(best, folder / "model.zip")
        # compacted (a run's best.zip may predate compaction), the run folder's path in the
        # stored training record replaced by the card's portable one
        compact_model_zip(folder / "model.zip", _portable_member(folder / "model.zip", run,
                                                                 name))
        _write_actor(folder, recipe.algorithm)  # the numpy actor every evaluation flies
        curve = (json.loads((run / "curve.json").read_text())
                 if (run / "curve.json").exists() else [])
        if curve:
            _plot_curve(curve, folder / "learning_curve.png",
                        f"{name}: held-out episodes of {recipe.scenario}")
        head = {"name": name, "env_kwargs": dict(recipe.env_kwargs),
                **training_versions(record)}
        # the evaluation flies the new model with the contract its card gives (plant v0 cards:
        # the paper's surfaces); without this it flew a v1 model with the old card's contract
        (folder / "card.json").write_text(json.dumps(jsonable(head), indent=1) + "\n")
        card = {
            **head, "description": recipe.description, "algorithm": recipe.algorithm,
            "backend": recipe.backend, "env_id": recipe.env_id, "scenario": recipe.scenario,
            "task": recipe.task, "sees_fdi": recipe.sees_fdi, "checkpoint_timesteps": best_at,
            "command": command, "recipe_timesteps": recipe.timesteps, "training": record,
            "learning_curve": curve,
            **_evaluation(name, seeds, scenarios, workers),
            "model_bytes": (folder / "model.zip").stat().st_size,
        }
        _write_card(folder, card)
    except BaseException:
        _restore(folder, previous)
        raise
    return folder


def _portable(data: Any, run: Path, name: str) -> Any:
    """``data`` (JSON) with every mention of the run folder ``run`` (as given and resolved)
    replaced by the path the card's command trains into, ``results/agents/<name>``: a shipped
    file names no folder of the machine it was trained on."""
    portable = f"results/agents/{name}"
    paths = sorted({str(run), str(run.resolve())}, key=len, reverse=True)
    if isinstance(data, str):
        for p in paths:
            data = data.replace(p, portable)
        return data
    if isinstance(data, Mapping):
        return {k: _portable(v, run, name) for k, v in data.items()}
    if isinstance(data, list):
        return [_portable(v, run, name) for v in data]
    return data


def _portable_member(model_zip: Path, run: Path, name: str) -> dict[str, bytes]:
    """The model's own record member (:data:`~ftfc_gym.controllers.rl.policy.MODEL_MEMBER`)
    made portable (:func:`_portable`), for :func:`compact_model_zip`; none if it has none."""
    import zipfile

    from ftfc_gym.controllers.rl.policy import MODEL_MEMBER

    with zipfile.ZipFile(model_zip) as archive:
        if MODEL_MEMBER not in archive.namelist():
            return {}
        member = json.loads(archive.read(MODEL_MEMBER))
    return {MODEL_MEMBER: json.dumps(_portable(member, run, name), indent=1).encode()}


def _write_actor(folder: Path, algorithm: str) -> None:
    """Take ``folder``'s ``model.zip`` apart into the numpy actor beside it (``actor.npz``,
    which shipped agents are flown by: :mod:`ftfc_gym.controllers.rl.numpy_actor`)."""
    from ftfc_gym.controllers.rl.numpy_actor import ACTOR_FILE, actor_arrays, save_actor
    from ftfc_gym.controllers.rl.policy import load_checkpoint

    model = load_checkpoint(algorithm, folder / "model.zip").model
    save_actor(actor_arrays(model), folder / ACTOR_FILE)


def _restore(folder: Path, files: Mapping[str, bytes]) -> None:
    """Put ``folder``'s files back to ``files`` (name -> content): the ones written since are
    removed."""
    for p in folder.iterdir():
        if p.is_file() and p.name not in files:
            p.unlink()
    for fname, data in files.items():
        (folder / fname).write_bytes(data)


def _evaluation(name: str, seeds: Sequence[int], scenarios: Sequence[str] | None,
                workers: int) -> dict[str, Any]:
    """The card entries that come from flying the packaged agent ``name``: its evaluation
    table, trim hold's score on ``nominal`` (rate task), the quality bars and the reference
    episode."""
    recipe = AGENTS[name]
    fdi = recipe.env_kwargs.get("fdi_mode")
    table = evaluate_agent_table(name, recipe.env_id, recipe.task, fdi, seeds, scenarios,
                                 workers)
    zero = None
    if recipe.task == "rate":
        zt = evaluate_agent_table("zero", recipe.env_id, "rate", fdi, BAR_SEEDS, ["nominal"])
        zero = zt[0]["nmae_mean"]
    reference = _reference_episode(name, recipe.env_id, recipe.task, fdi)
    return {"evaluation": table, "evaluation_seeds": list(seeds), "zero_nominal_nmae": zero,
            "quality_bars": _bars(recipe, table, zero),
            "evaluation_plant": {k: reference[k] for k in VERSION_KEYS},
            "reference_episode": reference}


def _write_card(folder: Path, card: Mapping[str, Any]) -> None:
    (folder / "card.json").write_text(json.dumps(jsonable(card), indent=1) + "\n")
    (folder / "card.md").write_text(_markdown(card))


def _check_workers(workers: Any) -> None:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")


def refresh_cards(names: Sequence[str], workers: int = 1) -> list[Path]:
    """Fly the shipped agents ``names`` again and rewrite each card's evaluation table, trim
    hold's score, quality bars and reference episode (after the criteria, the scenarios or the
    card's table changed); the model, the training record and the learning curve stay.
    Needs no run folder, so it works on any checkout. Returns the agents' folders.

    Raises:
        ValueError: no name, a name that is no shipped agent, or bad ``workers``; raised
            before the first card is rewritten.
    """
    from ftfc_gym.controllers.agents import shipped_agents

    if not names:
        raise ValueError("no agent named; shipped: " + ", ".join(shipped_agents()))
    for name in names:
        if name not in shipped_agents():
            raise ValueError(f"no shipped agent {name!r}; shipped: {list(shipped_agents())}")
    _check_workers(workers)
    folders = []
    for name in names:
        folder = AGENTS_DIR / name
        card = json.loads((folder / "card.json").read_text())
        seeds = tuple(int(s) for s in card.get("evaluation_seeds", EVAL_SEEDS))
        for k, v in training_versions(card.get("training") or {}).items():
            card.setdefault(k, v)  # a card written before cards named them: the legacy rule
        card.update(_evaluation(name, seeds, None, workers))
        _write_card(folder, card)
        folders.append(folder)
    return folders


def refresh_card(name: str, workers: int = 1) -> Path:
    """:func:`refresh_cards` of one agent."""
    return refresh_cards([name], workers)[0]
