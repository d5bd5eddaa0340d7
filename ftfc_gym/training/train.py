"""Training an RL baseline: resumable, checkpointed, with a held-out learning curve.

:func:`train` trains one algorithm on one env ID (through the public
:class:`~ftfc_gym.envs.wrappers.ScaledObservationAction` wrapper) and writes a run folder::

    <out>/model.zip            the final model, with its transform and training record inside
    <out>/best.zip             the model with the best held-out nMAE so far (same format)
    <out>/train.json           the training record (settings, versions, speed, segments)
    <out>/curve.json           held-out evaluation after every eval_every steps
    <out>/checkpoint/          latest model, replay buffer and state (resume from here)
    <out>/monitor/             SB3 Monitor CSVs, one per env and segment

:func:`train` builds a :class:`TrainingRun` from its arguments (a :class:`TrainingConfig`) and
runs its steps, after rl-zoo3's ``ExperimentManager``: :meth:`~TrainingRun.validate` checks
every argument and the folders it reads and makes no file; :meth:`~TrainingRun.set_up` makes
the run folder (or takes up the one it resumes); :meth:`~TrainingRun.build` builds the envs and
the model (new, resumed or the parent's); :meth:`~TrainingRun.learn` trains, with the held-out
evaluations and checkpoints on the way; :meth:`~TrainingRun.finalise` writes the final files.

A run stopped at any point (a session that ends, a kill) resumes from its last checkpoint when
:func:`train` is called again with the same arguments: the model, its optimiser and the replay
buffer are restored and the step counter continues. A call whose settings differ from the
checkpoint's is refused with the differing keys, so two configurations never mix. A resumed run
is not bit-identical to an uninterrupted one (the envs are re-seeded at each segment, with
``seed + 7919 * segment``); the record lists the segments.

A *fine-tuning* run (``init_from``: another run folder) starts from that run's checkpoint
(model, optimiser state and replay buffer, at its step count) instead of from scratch, with
other values of :data:`FINETUNE_KEYS` (a lower learning rate, say); every other setting must
be the parent's. Its record keeps the parent's segments (marked ``"run": "parent"``) and the
parent's record under ``"init_record"``, so its wall time and history are the whole training's.

The learning curve evaluates the deterministic policy on ``eval_episodes`` held-out episodes of
the training scenario (seeds 1,000,000 + i, never used in training) and records their mean nMAE
and survival rate against env steps.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, SupportsFloat

import numpy as np

from ftfc_gym.controllers.rl.policy import ALGORITHMS, BACKENDS, algorithm_class
from ftfc_gym.envs.scaling import ObservationActionTransform
from ftfc_gym.evaluation.provenance import cpu_model, git_revision, machine
from ftfc_gym.training.caps import caps_algorithm
from ftfc_gym.training.hyperparams import TrainingSettings, load_settings
from ftfc_gym.training.model_files import (
    STATE_FILE,
    load_checkpoint,
    write_checkpoint,
    write_json,
    write_model,
)
from ftfc_gym.training.run_records import (
    FINETUNE_KEYS,
    check_resume,
    command_line,
    parent_record,
    plant_fields,
    regime_field,
)
from ftfc_gym.training.schedules import algorithm_kwargs
from ftfc_gym.training.serialise import jsonable, versions

__all__ = ["DEFAULT_ENV_ID", "EPISODE_INFO_KEYS", "EVAL_SEED_BASE", "FINETUNE_KEYS", "MAX_SEED",
           "RunPlan", "TrainingConfig", "TrainingRun", "evaluate_model", "train"]

DEFAULT_ENV_ID = "ftfc_gym/B747-RateTracking-v1"
"""The env ID :func:`train` trains on unless told otherwise."""

EVAL_SEED_BASE = 1_000_000
"""Held-out evaluation seeds are ``EVAL_SEED_BASE + i``; training seeds stay far below."""

MAX_SEED = 2**32 - 1
"""The largest seed of a segment (NumPy's seed range, which SB3's ``set_random_seed`` uses)."""

#: Monitor ``info_keywords``: episode metrics lifted from ``info["episode_summary"]``.
EPISODE_INFO_KEYS: tuple[str, ...] = ("nmae_mean", "survived", "duration_s")

_SEGMENT_SEED_STRIDE = 7919

_MAX_TIMESTEPS = 100_000_000


def _episode_metrics_wrapper() -> type:
    import gymnasium as gym

    class EpisodeMetricsInfo(gym.Wrapper):
        """Copies :data:`EPISODE_INFO_KEYS` from ``info["episode_summary"]`` to the final
        step's info (NaN when absent), where SB3's ``Monitor(info_keywords=...)`` reads them."""

        def step(self, action: Any
                 ) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
            obs, reward, terminated, truncated, info = self.env.step(action)
            if terminated or truncated:
                summary = info.get("episode_summary") or {}
                for key in EPISODE_INFO_KEYS:
                    v = summary.get(key, math.nan)
                    info[key] = float(v) if isinstance(v, bool | int | float) else math.nan
            return obs, reward, terminated, truncated, info

    return EpisodeMetricsInfo


def _make_env(env_id: str, env_kwargs: Mapping[str, Any], settings: TrainingSettings,
              monitor_file: str | None = None) -> Any:
    import gymnasium as gym

    import ftfc_gym.envs  # noqa: F401  registers the IDs
    from ftfc_gym.envs.wrappers import ScaledObservationAction

    env = gym.make(env_id, **dict(env_kwargs))
    env = ScaledObservationAction(_episode_metrics_wrapper()(env),
                                  **settings.transform.to_dict())
    if monitor_file is not None:
        from stable_baselines3.common.monitor import Monitor

        env = Monitor(env, filename=monitor_file, info_keywords=EPISODE_INFO_KEYS)
    return env


def evaluate_model(model: Any, env_id: str, env_kwargs: Mapping[str, Any],
                   settings: TrainingSettings, episodes: int, seed_base: int = EVAL_SEED_BASE
                   ) -> dict[str, Any]:
    """Fly ``episodes`` deterministic episodes with seeds ``seed_base + i``; mean nMAE (over
    the episodes that have one), survival rate and mean return."""
    env = _make_env(env_id, env_kwargs, settings)
    nmaes, survived, returns = [], [], []
    try:
        for i in range(episodes):
            obs, _ = env.reset(seed=seed_base + i)
            done, total, info = False, 0.0, {}
            while not done:
                action, _ = model.predict(obs, deterministic=True)
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                done = terminated or truncated
            summary = info.get("episode_summary") or {}
            if summary.get("nmae_mean") is not None and math.isfinite(summary["nmae_mean"]):
                nmaes.append(float(summary["nmae_mean"]))
            survived.append(bool(summary.get("survived", not terminated)))
            returns.append(total)
    finally:
        env.close()
    return {"episodes": episodes,
            "nmae_mean": float(np.mean(nmaes)) if nmaes else None,
            "survival_rate": float(np.mean(survived)), "return_mean": float(np.mean(returns))}


@dataclass(frozen=True)
class TrainingConfig:
    """The arguments of one training run (those of :func:`train`), checked by
    :meth:`TrainingRun.validate`.

    Attributes:
        algo: a key of :data:`~ftfc_gym.controllers.rl.policy.ALGORITHMS`.
        env_id: a registered ftfc-gym ID.
        backend: ``"sbx"`` (JAX) or ``"sb3"`` (PyTorch).
        scenario: a catalogue scenario or training distribution; ``None``: the ID's default.
        env_kwargs: further ``gym.make`` keywords (``sensor_noise``, ``turbulence``...).
        timesteps: total env steps (``None``: the hyperparameter file's ``n_timesteps``).
        seed: seeds the learner and the envs (``seed + i`` for env ``i``), in
            [0, :data:`MAX_SEED`].
        out_dir: the run folder.
        hyperparams: overrides of the hyperparameter file's entry (:func:`load_settings`).
        checkpoint_every: env steps between checkpoints (>= 1).
        eval_every: env steps between held-out evaluations (>= 1).
        eval_episodes: held-out episodes per evaluation (0: no learning curve).
        fresh: discard an existing checkpoint instead of resuming from it.
        init_from: a finished run folder to fine-tune from; ``None``: from scratch.
        verbose: print progress.
    """

    algo: str
    env_id: str = DEFAULT_ENV_ID
    backend: str = "sbx"
    scenario: str | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    timesteps: int | None = None
    seed: int = 0
    out_dir: str | Path = "results/train"
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    checkpoint_every: int = 50_000
    eval_every: int = 25_000
    eval_episodes: int = 5
    fresh: bool = False
    init_from: str | Path | None = None
    verbose: bool = True


@dataclass(frozen=True)
class RunPlan:
    """What :meth:`TrainingRun.validate` found; nothing has been written yet.

    Attributes:
        settings: the hyperparameter file's entry with the overrides applied.
        timesteps: the whole training's budget, env steps.
        env_kwargs: the ``gym.make`` keywords of every env (``scenario`` included).
        out: the run folder.
        record: the run's record before this segment: arguments, settings, versions, machine,
            command, and the segments of earlier sessions (or of the parent).
        resume: the run resumes the checkpoint in ``out``.
        fine_tune: the run starts from the checkpoint of ``init_from``.
        segment: this segment's number (earlier segments, the parent's included).
        segment_seed: this segment's seed, ``seed + 7919 * segment``.
    """

    settings: TrainingSettings
    timesteps: int
    env_kwargs: Mapping[str, Any]
    out: Path
    record: Mapping[str, Any]
    resume: bool
    fine_tune: bool
    segment: int
    segment_seed: int

    @property
    def checkpoint(self) -> Path:
        """The run's checkpoint folder."""
        return self.out / "checkpoint"


@dataclass(frozen=True)
class _Session:
    """What :meth:`TrainingRun.build` made: the vectorised env, the model and the segment."""

    venv: Any
    model: Any
    transform: ObservationActionTransform
    off_policy: bool
    done_steps: int
    segment: Mapping[str, Any]
    t_start: float
    wall_before: float


@dataclass
class _Cadence:
    """When the next held-out evaluation and checkpoint fall due (env steps), and where the
    speed is measured from."""

    next_checkpoint: int
    next_eval: int
    t0: float
    s0: int


def _check_names(config: TrainingConfig) -> None:
    """Refuse an unknown algorithm, back end, env ID or scenario, naming the valid ones."""
    from ftfc_gym.envs import ENV_IDS
    from ftfc_gym.envs.scenarios import SCENARIO_NAMES

    if config.algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {config.algo!r}; valid algorithms: "
                         f"{list(ALGORITHMS)}")
    if config.backend not in BACKENDS:
        raise ValueError(f"unknown backend {config.backend!r}; valid backends: "
                         f"{list(BACKENDS)}")
    if config.env_id not in ENV_IDS:
        raise ValueError(f"unknown env ID {config.env_id!r}; valid env IDs: {list(ENV_IDS)}")
    if config.scenario is not None and config.scenario not in SCENARIO_NAMES:
        raise ValueError(f"unknown scenario {config.scenario!r}; valid scenarios: "
                         f"{list(SCENARIO_NAMES)}")


def _check_counts(config: TrainingConfig) -> None:
    """Refuse a seed, interval or episode count that is no integer in its range."""
    for name, value, low in (("seed", config.seed, 0),
                             ("checkpoint_every", config.checkpoint_every, 1),
                             ("eval_every", config.eval_every, 1),
                             ("eval_episodes", config.eval_episodes, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if config.seed > MAX_SEED:
        raise ValueError(f"seed must be an integer in [0, {MAX_SEED}] (NumPy's seed range), "
                         f"got {config.seed!r}")


def _budget(settings: TrainingSettings, timesteps: int | None) -> int:
    """The training's env steps: ``timesteps``, or the file's ``n_timesteps`` when ``None``."""
    total = settings.n_timesteps if timesteps is None else timesteps
    if isinstance(total, bool) or not isinstance(total, int) or not 1 <= total <= _MAX_TIMESTEPS:
        raise ValueError(f"timesteps must be an integer in [1, 1e8], got {timesteps!r}")
    return total


def _checked_env_kwargs(config: TrainingConfig, settings: TrainingSettings) -> dict[str, Any]:
    """The ``gym.make`` keywords of the run (``scenario`` included), checked by building one
    env through the training wrapper (a bad name raises ``TypeError``, a bad value
    ``ValueError`` or ``TypeError``, each naming it)."""
    from ftfc_gym.envs.factory import check_make_keywords

    kwargs = dict(config.env_kwargs)
    if config.scenario is not None:
        kwargs["scenario"] = config.scenario
    check_make_keywords(kwargs)
    _make_env(config.env_id, kwargs, settings).close()  # every value, as the training gets it
    return kwargs


def _checked_out(out_dir: str | Path) -> Path:
    """``out_dir`` as a path, refused if it is a file."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} is a file; give a folder for the run")
    return out


_STEPS: tuple[str, ...] = ("validate", "set_up", "build", "learn", "finalise")


class TrainingRun:
    """One training run of :func:`train`, in steps (module docstring).

    :meth:`run` calls the steps in order; each step runs once, after the one before it:

    1. :meth:`validate`: every argument, the checkpoint it would resume and the parent it would
       fine-tune from are checked; no file or folder is made or changed.
    2. :meth:`set_up`: the run folder is made (or taken up), an old checkpoint discarded with
       ``fresh``, and the record and learning curve of earlier segments taken over.
    3. :meth:`build`: the segment's seed is set and its envs and model built (new, or loaded
       from the checkpoint or the parent's, with its replay buffer).
    4. :meth:`learn`: the model trains up to the budget, evaluated on held-out episodes every
       ``eval_every`` and checkpointed every ``checkpoint_every`` env steps.
    5. :meth:`finalise`: the last checkpoint, ``model.zip``, ``best.zip`` and ``train.json``.

    Args:
        config: the run's arguments.
    """

    def __init__(self, config: TrainingConfig) -> None:
        self.config = config
        self._done = 0  # steps completed, in the order of _STEPS
        self._plan: RunPlan | None = None
        self._built: _Session | None = None
        self._record: dict[str, Any] = {}
        self._curve: list[dict[str, Any]] = []
        self._best = math.inf

    # ------------------------------------------------------------------------------ steps
    def run(self) -> Path:
        """Run every step; the path of ``model.zip``."""
        self.validate()
        self.set_up()
        self.build()
        self.learn()
        return self.finalise()

    def validate(self) -> RunPlan:
        """Check the arguments, the checkpoint in the run folder (resumed unless ``fresh``)
        and the ``init_from`` run, before any side effect; the plan of the run.

        Raises:
            ValueError: bad names or numbers (named, with the valid choices), a bad
                ``gym.make`` value, ``out_dir`` a file, a checkpoint in ``out_dir`` trained
                with other settings (unless ``fresh``), or an ``init_from`` run that is no
                finished run, was trained with other settings than those outside
                :data:`FINETUNE_KEYS`, or has reached the budget already.
            TypeError: a ``gym.make`` keyword the environment does not take, or a value of
                the wrong kind.
        """
        self._enter("validate")
        c = self.config
        _check_names(c)
        _check_counts(c)
        overrides = dict(c.hyperparams)
        settings = load_settings(c.algo, c.env_id, c.backend, overrides)
        total = _budget(settings, c.timesteps)
        out = _checked_out(c.out_dir)
        kwargs = _checked_env_kwargs(c, settings)
        record: dict[str, Any] = {
            "algorithm": c.algo, "backend": c.backend, "env_id": c.env_id,
            "scenario": c.scenario, "env_kwargs": jsonable(kwargs), "seed": c.seed,
            "settings": settings.to_dict(), "timesteps": total,
            "command": command_line(c.algo, c.backend, c.env_id, c.scenario, kwargs, total,
                                    c.seed, out, overrides, c.init_from),
            "versions": versions(), "machine": machine(), "segments": [],
            **plant_fields(c.env_id, kwargs),
        }
        resume = (out / "checkpoint" / STATE_FILE).exists() and not c.fresh
        fine_tune = self._take_over_history(record, out, resume, total)
        segment = len(record["segments"])
        seed = c.seed + _SEGMENT_SEED_STRIDE * segment
        if seed > MAX_SEED:
            raise ValueError(f"segment {segment}'s seed {c.seed} + {_SEGMENT_SEED_STRIDE} x "
                             f"{segment} = {seed} exceeds {MAX_SEED}; give a smaller seed")
        self._plan = RunPlan(settings, total, kwargs, out, record, resume, fine_tune, segment,
                             seed)
        self._done += 1
        return self._plan

    def set_up(self) -> None:
        """Make the run folder (or take up the one resumed), discard its checkpoint with
        ``fresh``, and start from the record and learning curve of the earlier segments."""
        self._enter("set_up")
        plan = self.plan
        plan.out.mkdir(parents=True, exist_ok=True)
        if self.config.fresh and plan.checkpoint.exists():
            shutil.rmtree(plan.checkpoint)
        self._record = {**plan.record, "segments": list(plan.record["segments"])}
        curve_file = plan.out / "curve.json"
        self._curve = (json.loads(curve_file.read_text())
                       if plan.resume and curve_file.exists() else [])
        self._done += 1

    def build(self) -> None:
        """Seed the segment, build its envs (with their Monitor files) and the model: new,
        or loaded from the run's checkpoint or the parent's with the :data:`FINETUNE_KEYS`
        of this run."""
        self._enter("build")
        from stable_baselines3.common.utils import set_random_seed
        from stable_baselines3.common.vec_env import DummyVecEnv

        plan, c = self.plan, self.config
        cls = (algorithm_class(c.algo, c.backend) if plan.settings.caps is None
               else caps_algorithm(c.algo, c.backend, plan.settings.caps))
        set_random_seed(plan.segment_seed)
        (plan.out / "monitor").mkdir(exist_ok=True)
        venv = DummyVecEnv([self._env_factory(i) for i in range(plan.settings.n_envs)])
        venv.seed(plan.segment_seed)
        transform: ObservationActionTransform = venv.envs[0].get_wrapper_attr("transform")
        self._record.update(regime_field(venv.envs[0]))
        off_policy = "buffer_size" in plan.settings.kwargs
        if plan.resume or plan.fine_tune:
            src = plan.checkpoint if plan.resume else Path(str(c.init_from)) / "checkpoint"
            # the fine-tuning keys replace the saved ones (the optimisers are rebuilt with them)
            built = algorithm_kwargs(plan.settings.kwargs)
            custom = {k: built[k] for k in FINETUNE_KEYS if k in built}
            model = load_checkpoint(cls, src, venv, custom, off_policy)
            done_steps = int(model.num_timesteps)
        else:
            # a deep copy: the algorithms add keys to policy_kwargs, the record keeps the file's
            model = cls(plan.settings.policy, venv, seed=c.seed, device="cpu", verbose=0,
                        **algorithm_kwargs(plan.settings.kwargs))
            done_steps = 0
        self._best = min((r["nmae_mean"] for r in self._curve if r.get("nmae_mean") is not None),
                         default=math.inf)
        t_start = time.perf_counter()
        # the code of each segment: a run resumed across commits (e.g. a corrected training
        # distribution) says which steps came from which code
        segment = {"segment": plan.segment, "start_step": done_steps, "seed": plan.segment_seed,
                   "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                   "code": git_revision(), "processor": cpu_model()}
        wall_before = sum(float(s.get("wall_s", 0.0)) for s in self._record["segments"])
        self._built = _Session(venv, model, transform, off_policy, done_steps, segment,
                                 t_start, wall_before)
        self._done += 1

    def learn(self) -> None:
        """Train up to the budget, with a held-out evaluation every ``eval_every`` and a
        checkpoint every ``checkpoint_every`` env steps (counted over the whole training)."""
        self._enter("learn")
        session, plan, c = self._session, self.plan, self.config
        if c.verbose:
            how = (f"resuming at step {session.done_steps}" if plan.resume else
                   f"fine-tuning {c.init_from} from its step {session.done_steps}"
                   if plan.fine_tune else "from scratch")
            print(f"ftfc-gym train: {c.algo} ({c.backend}) on {c.env_id}, scenario "
                  f"{c.scenario or 'default'}, {plan.timesteps} steps, seed {c.seed}, "
                  f"{plan.settings.n_envs} env(s), {how}; run folder {plan.out}", flush=True)
        remaining = max(plan.timesteps - session.done_steps, 0)
        if remaining:
            session.model.learn(total_timesteps=remaining, callback=self._callback(),
                                reset_num_timesteps=False, progress_bar=False)
        self._done += 1

    def finalise(self) -> Path:
        """Save the last checkpoint, ``model.zip`` (with the whole record), ``best.zip`` (the
        final model if no held-out evaluation gave one) and ``train.json``; the path of
        ``model.zip``."""
        self._enter("finalise")
        session, out = self._session, self.plan.out
        steps = int(session.model.num_timesteps)
        self._save_checkpoint(steps)
        wall = time.perf_counter() - session.t_start
        record = self._record
        record["segments"].append({**session.segment, "end_step": steps, "wall_s": wall})
        total_wall = sum(float(s["wall_s"]) for s in record["segments"])
        record.update({
            "trained_timesteps": steps, "wall_time_s": total_wall,
            "env_steps_per_s": steps / total_wall if total_wall > 0 else None,
            "final_eval": self._curve[-1] if self._curve else None,
            "best_eval": min((r for r in self._curve if r.get("nmae_mean") is not None),
                             key=lambda r: r["nmae_mean"], default=None),
        })
        session.venv.close()
        write_model(session.model, out / "model.zip", session.transform, record)
        if not (out / "best.zip").exists():
            shutil.copy(out / "model.zip", out / "best.zip")
        write_json(out / "train.json", record)
        if self.config.verbose:
            print(f"trained {steps} steps in {total_wall:.0f} s in {len(record['segments'])} "
                  f"segment(s); saved {out / 'model.zip'} and {out / 'best.zip'}; evaluate "
                  f"with ftfc-gym evaluate --policy {self.config.algo}:{out / 'best.zip'}",
                  flush=True)
        self._done += 1
        return out / "model.zip"

    # ---------------------------------------------------------------------------- state
    @property
    def plan(self) -> RunPlan:
        """The plan :meth:`validate` made.

        Raises:
            RuntimeError: :meth:`validate` has not run.
        """
        if self._plan is None:
            raise RuntimeError("TrainingRun.plan: call validate() first")
        return self._plan

    @property
    def model(self) -> Any:
        """The model (an SB3 or SBX algorithm) :meth:`build` made.

        Raises:
            RuntimeError: :meth:`build` has not run.
        """
        return self._session.model

    @property
    def _session(self) -> _Session:
        """The envs and model :meth:`build` made (``RuntimeError`` before)."""
        if self._built is None:
            raise RuntimeError("TrainingRun: call build() first")
        return self._built

    def _enter(self, step: str) -> None:
        """Refuse ``step`` unless every step before it, and not itself, has run."""
        index = _STEPS.index(step)
        if self._done != index:
            done = list(_STEPS[:self._done]) or "none"
            raise RuntimeError(f"TrainingRun.{step}() runs once, after "
                               f"{list(_STEPS[:index]) or 'nothing'}; steps done: {done}")

    # ---------------------------------------------------------------------------- helpers
    def _take_over_history(self, record: dict[str, Any], out: Path, resume: bool,
                           total: int) -> bool:
        """Check the checkpoint resumed (``resume``) or the ``init_from`` parent against
        ``record`` and give ``record`` their segments; True if the run fine-tunes the parent.
        Reads files only."""
        init_from = self.config.init_from
        parent = None
        if init_from is not None:
            record["init_from"] = str(init_from)
            # resuming the fine-tuning's own checkpoint: its record holds the parent's
            # (init_record), and the parent may have trained on or gone since
            if not resume:  # checked before --fresh discards anything
                parent = parent_record(Path(init_from), record, total)
        if resume:
            state = json.loads((out / "checkpoint" / STATE_FILE).read_text())
            check_resume(state["record"], record, out)
            record["segments"] = list(state["record"].get("segments", []))
            if "init_record" in state["record"]:
                record["init_record"] = state["record"]["init_record"]
        elif parent is not None:
            record["init_record"] = parent
            record["segments"] = [{**s, "run": "parent"} for s in parent.get("segments", [])]
        return parent is not None

    def _env_factory(self, index: int) -> Callable[[], Any]:
        """The builder of env ``index`` of the segment, with its Monitor file."""
        plan = self.plan
        monitor = str(plan.out / "monitor" / f"seg{plan.segment}_env{index}")

        def make() -> Any:
            return _make_env(self.config.env_id, plan.env_kwargs, plan.settings, monitor)

        return make

    def _record_now(self, steps: int) -> dict[str, Any]:
        """The record with the running segment up to ``steps`` as its last segment."""
        session = self._session
        running = {**session.segment, "end_step": steps,
                   "wall_s": time.perf_counter() - session.t_start}
        return {**self._record, "segments": [*self._record["segments"], running]}

    def _save_checkpoint(self, steps: int) -> None:
        """Write the checkpoint at ``steps``: model, replay buffer (off-policy) and state."""
        session = self._session
        write_checkpoint(session.model, self.plan.checkpoint,
                         {"num_timesteps": steps, "record": self._record_now(steps)},
                         session.off_policy)

    def _callback(self) -> Any:
        """The SB3 callback that calls :meth:`_after_step` after every env step."""
        from stable_baselines3.common.callbacks import BaseCallback

        c, done = self.config, self._session.done_steps
        cadence = _Cadence((done // c.checkpoint_every + 1) * c.checkpoint_every,
                           (done // c.eval_every + 1) * c.eval_every, time.perf_counter(), done)
        after_step = self._after_step

        class _Loop(BaseCallback):
            def _on_step(self) -> bool:
                after_step(self.model, self.num_timesteps, cadence)
                return True

        return _Loop()

    def _after_step(self, model: Any, steps: int, cadence: _Cadence) -> None:
        """Evaluate and checkpoint the model at ``steps`` when each falls due."""
        c = self.config
        if c.eval_episodes and steps >= cadence.next_eval:
            cadence.next_eval += c.eval_every
            self._evaluate(model, steps, cadence)
        if steps >= cadence.next_checkpoint:
            cadence.next_checkpoint += c.checkpoint_every
            self._save_checkpoint(steps)

    def _evaluate(self, model: Any, steps: int, cadence: _Cadence) -> None:
        """Fly the held-out episodes, extend ``curve.json`` and keep ``best.zip`` when the
        nMAE is the lowest yet at the highest survival rate yet."""
        c, plan, session = self.config, self.plan, self._session
        res = evaluate_model(model, c.env_id, plan.env_kwargs, plan.settings, c.eval_episodes)
        wall = session.wall_before + time.perf_counter() - session.t_start
        self._curve.append({"timesteps": steps, "wall_s": wall, **res})
        write_json(plan.out / "curve.json", self._curve)
        if res["nmae_mean"] is not None and res["nmae_mean"] < self._best \
                and res["survival_rate"] >= max(r["survival_rate"] for r in self._curve):
            self._best = res["nmae_mean"]
            # the segments up to this model, the running one included
            write_model(model, plan.out / "best.zip", session.transform,
                        {**self._record_now(steps), "best_at_timesteps": steps,
                         "best_eval": res})
        if c.verbose:
            rate = (steps - cadence.s0) / max(time.perf_counter() - cadence.t0, 1e-9)
            nm = "n/a" if res["nmae_mean"] is None else f"{100 * res['nmae_mean']:.2f} %"
            print(f"  step {steps}/{plan.timesteps}: held-out nMAE {nm}, survival "
                  f"{res['survival_rate']:.2f} ({rate:.0f} env steps/s)", flush=True)


def train(algo: str, env_id: str = DEFAULT_ENV_ID, *,
          backend: str = "sbx", scenario: str | None = None,
          env_kwargs: Mapping[str, Any] | None = None, timesteps: int | None = None,
          seed: int = 0, out_dir: str | Path = "results/train",
          hyperparams: Mapping[str, Any] | None = None, checkpoint_every: int = 50_000,
          eval_every: int = 25_000, eval_episodes: int = 5, fresh: bool = False,
          init_from: str | Path | None = None, verbose: bool = True) -> Path:
    """Train (or resume) ``algo`` on ``env_id`` and save the run folder (module docstring):
    :meth:`TrainingRun.run` of these arguments.

    Args:
        algo: a key of :data:`~ftfc_gym.controllers.rl.policy.ALGORITHMS`.
        env_id: a registered ftfc-gym ID.
        backend: ``"sbx"`` (JAX, default: fastest per wall-clock hour, see ``bench train``)
            or ``"sb3"`` (PyTorch).
        scenario: a catalogue scenario or training distribution (``random-faults``...);
            ``None``: the ID's default.
        env_kwargs: further ``gym.make`` keywords (``sensor_noise``, ``turbulence``,
            ``fdi_mode``...).
        timesteps: total env steps (``None``: the file's ``n_timesteps``).
        seed: seeds the learner and the envs (``seed + i`` for env ``i``), in
            [0, :data:`MAX_SEED`].
        out_dir: the run folder.
        hyperparams: overrides of the file's entry (:func:`load_settings`).
        checkpoint_every: env steps between checkpoints.
        eval_every: env steps between held-out evaluations.
        eval_episodes: held-out episodes per evaluation (0: no learning curve).
        fresh: discard an existing checkpoint instead of resuming from it.
        init_from: a finished run folder to fine-tune from (module docstring); ``None``: from
            scratch. Ignored when ``out_dir`` holds a checkpoint of this fine-tuning already.
        verbose: print progress.

    Returns:
        The path of ``model.zip``.

    Raises:
        ValueError: bad names or numbers (named, with the valid choices), a bad ``gym.make``
            value, or a checkpoint in ``out_dir`` trained with other settings (unless
            ``fresh``), or an ``init_from`` run that is no finished run, was trained with
            other settings than those outside :data:`FINETUNE_KEYS`, or has already reached
            ``timesteps`` (checked when the fine-tuning starts, not when it resumes from its
            own checkpoint). Every refusal comes before the run folder is made or changed.
        TypeError: an ``env_kwargs`` key the environment does not take (named, with the
            valid keywords), or a value of the wrong kind.
    """
    config = TrainingConfig(
        algo, env_id, backend=backend, scenario=scenario, env_kwargs=dict(env_kwargs or {}),
        timesteps=timesteps, seed=seed, out_dir=out_dir, hyperparams=dict(hyperparams or {}),
        checkpoint_every=checkpoint_every, eval_every=eval_every, eval_episodes=eval_episodes,
        fresh=fresh, init_from=init_from, verbose=verbose)
    return TrainingRun(config).run()
