"""The ftfc-gym Gymnasium environment: a 747 on JSBSim with faults, FDI and composed tasks.

One class serves every task; what differs is data: the :class:`~ftfc_gym.envs.tasks.Task`
picks the tracked states, the references and the observation layout
(:mod:`ftfc_gym.envs.layout`), the reward is a tuple of terms (:mod:`ftfc_gym.envs.rewards`),
termination a tuple of conditions (:mod:`ftfc_gym.envs.terminations`), and the flight a
:class:`~ftfc_gym.envs.scenarios.Scenario`. Each other job has its own module: keyword checks
(:mod:`~ftfc_gym.envs.keyword_checks`), plant set-up (:mod:`~ftfc_gym.envs.plant_setup`), plant I/O
(:mod:`~ftfc_gym.envs.plant_io`), fault onsets (:mod:`~ftfc_gym.envs.fault_timeline`), the
observation and the FDI codec (:mod:`~ftfc_gym.envs.observation_builder`,
:mod:`~ftfc_gym.envs.fdi_codec`) and the recorder (:mod:`~ftfc_gym.envs.recorder`).

Action mapping: ``a_i`` in [-1, 1] spans effector ``i``'s travel (:meth:`Effector.denormalise`;
``a = 0`` is mid-travel, the trim is :meth:`FlightControlEnv.trim_action` and the observation's
``trim_action`` key); docs/environments.md, section Action, gives the whole map.

Observation regime: by default the observation holds only what a 747's sensors and avionics give
(:data:`~ftfc_gym.envs.layout.STATE_CHANNELS`, the measured surface positions, the references
and the env's own bookkeeping); ``privileged=True`` appends the truth channels thrust and alphadot
to the ``state`` key (:attr:`FlightControlEnv.observation_regime`). With ``sensor_noise`` on,
every measured channel has its sensor's lag, bias and noise (:mod:`~ftfc_gym.envs.sensors`). The
reward, the terminations and the recorded trajectory always see the truth, every channel of
:data:`~ftfc_gym.envs.layout.TRUTH_CHANNELS` included.

Timing: the policy acts every ``control_dt`` (default 0.02 s, 50 Hz as in Joosten et al. 2008);
JSBSim integrates ``control_dt / plant_dt`` substeps of ``plant_dt`` (default
:data:`PLANT_DT`). The episode ends ``truncated`` at the scenario's duration, ``terminated`` only
when a termination condition fires or the simulation becomes non-finite.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ftfc_gym._config import choice
from ftfc_gym.aircraft.effectors import Effector, resolve_effector_set
from ftfc_gym.aircraft.fdi_report import FdiReport
from ftfc_gym.aircraft.plant import Plant
from ftfc_gym.aircraft.plant_model import DEFAULT_PLANT_VERSION, PlantModel
from ftfc_gym.aircraft.trim import TrimResult
from ftfc_gym.aircraft.uncertainty import AeroPerturbation, draw_and_apply, resolve_uncertainty
from ftfc_gym.assessment.limits import AssessmentLimits
from ftfc_gym.assessment.metrics import summary_metrics
from ftfc_gym.assessment.trajectory import Event, Trajectory
from ftfc_gym.envs.disturbances import SensorNoise
from ftfc_gym.envs.fault_timeline import FdiTracker
from ftfc_gym.envs.keyword_checks import (
    apply_overrides,
    check_distribution_duration,
    check_effectors,
    check_kinds,
    check_plant_version,
    check_privileged,
    check_reset_options,
    check_timing,
    episode_scenario,
    make_overrides,
    normalised_action,
)
from ftfc_gym.envs.layout import (
    CONTROL_DT_S,
    STATE_CHANNELS,
    TASKS,
    ObservationLayout,
    observation_layout,
)
from ftfc_gym.envs.observation_builder import Observer
from ftfc_gym.envs.plant_io import PlantIO
from ftfc_gym.envs.plant_setup import start_episode
from ftfc_gym.envs.recorder import TrajectoryRecorder
from ftfc_gym.envs.rewards import StepData, resolve_reward
from ftfc_gym.envs.scenarios import FDI_MODES, Scenario, ScenarioDistribution, get_scenario
from ftfc_gym.envs.tasks import TASK_OBJECTS, Task, assessment_limits, get_task
from ftfc_gym.envs.terminations import resolve_terminations
from ftfc_gym.envs.tracking import References
from ftfc_gym.guidance import GuidanceConfig

_N_SENSORS = len(STATE_CHANNELS)

OBSERVATION_REGIMES: tuple[str, str] = ("sensors", "privileged")
"""The values of :attr:`FlightControlEnv.observation_regime`: sensor channels only, or with the
privileged truth channels (index: the ``privileged`` keyword)."""

PLANT_DT = 0.005
"""Default JSBSim step, s (200 Hz; 4 substeps per 50 Hz control step), project default: the
largest step whose integration error stays below the default sensor noise (docs/benchmarks.md
has the measurements, ``ftfc-gym bench env`` takes them)."""

class FlightControlEnv(gym.Env):
    """Fault-tolerant flight control of a Boeing 747-100/200 (JSBSim), one class for all tasks.

    Args:
        scenario: a catalogue name (:data:`~ftfc_gym.envs.scenarios.SCENARIO_NAMES`), a
            :class:`Scenario` or a :class:`ScenarioDistribution` (a new draw every reset);
            ``None``: the task's default (:attr:`Task.default_scenario`).
        task: ``"rate"``, ``"attitude"`` or ``"manoeuvre"``; ``None``: the scenario's task.
        effectors: ``"surfaces"`` (default: every control surface, the 11 of Joosten et al.
            then the 12 flight spoilers), ``"paper"`` (the 11 surfaces), ``"all"`` (adds the
            flaps and the engines) or a list of effector names: the action space, in that order.
        fdi_mode: ``"oracle"``, ``"delayed"`` or ``"none"``; ``None``: the scenario's.
        fdi_latency_s: FDI delay in ``"delayed"`` mode, s (0-60); ``None``: the scenario's.
        duration_s: episode length override, s (one control step to 3,600 s).
        disturbances: a :class:`Disturbances`, a mapping, or a turbulence preset name;
            overrides the scenario's.
        turbulence: shortcut for the turbulence preset (``none``/``light``/``moderate``/
            ``severe``).
        sensor_noise: shortcut: ``True``/``False``, a mapping or a :class:`SensorNoise`: the
            sensor errors (lag, bias and noise of every measured channel, docs/sensors.md);
            off, every measurement is the true value.
        reward: reward terms (objects or ``{"type": ...}`` mappings); ``None``: the default.
        terminations: termination conditions; ``None``: the default set.
        control_dt: policy step, s (at most 1).
        plant_dt: JSBSim step, s (must divide ``control_dt``; 0.0001 to 0.01).
        guidance: gains of the built-in outer loop (manoeuvre task).
        copy_obs: return fresh arrays every step (``False`` reuses the same arrays, faster;
            then copy an observation before keeping it).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        aero_uncertainty: plant uncertainty overriding the scenario's (a bound, a preset, a
            mapping or an ``AeroUncertainty``: :func:`~ftfc_gym.aircraft.uncertainty.
            resolve_uncertainty`); drawn every reset from ``np_random``, the draw in
            :attr:`aero_perturbation`. Only the plant changes; observations stay nominal.
        plant_version: the plant's physics, ``"v1"`` (default) or ``"v0"``
            (:data:`~ftfc_gym.aircraft.plant_model.PLANT_VERSIONS`), a
            :class:`~ftfc_gym.aircraft.plant_model.PlantModel` or the mapping of its fields;
            the model is :attr:`plant_model`.
        privileged: ``False`` (default): the ``state`` key holds the sensor channels only
            (:data:`~ftfc_gym.envs.layout.STATE_CHANNELS`); ``True``: the truth channels
            :data:`~ftfc_gym.envs.layout.PRIVILEGED_CHANNELS` (engine thrust, alphadot) follow,
            noise free. The regime is :attr:`observation_regime`.

    Every keyword is checked here (:mod:`~ftfc_gym.envs.keyword_checks`): a bad value raises at
    ``gym.make`` naming the keyword.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Scenario | ScenarioDistribution | None = None,
        task: str | None = None,
        effectors: str | Sequence[str] = "surfaces",
        fdi_mode: str | None = None,
        fdi_latency_s: float | None = None,
        duration_s: float | None = None,
        disturbances: Any = None,
        turbulence: str | None = None,
        sensor_noise: bool | SensorNoise | Mapping[str, Any] | None = None,
        reward: Sequence[Any] | None = None,
        terminations: Sequence[Any] | None = None,
        control_dt: float = CONTROL_DT_S,
        plant_dt: float = PLANT_DT,
        guidance: GuidanceConfig | Mapping[str, Any] | None = None,
        copy_obs: bool = True,
        render_mode: str | None = None,
        aero_uncertainty: Any = None,
        plant_version: str | PlantModel | Mapping[str, Any] = DEFAULT_PLANT_VERSION,
        privileged: bool = False,
    ) -> None:
        if task is not None:
            choice("task", task, TASKS)
        base = get_scenario(TASK_OBJECTS[task or "rate"].default_scenario if scenario is None
                            else scenario)
        self.task: str = task or base.task
        self.task_spec: Task = get_task(self.task)
        if render_mode is not None:
            choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_mode = render_mode
        self.control_dt, self.plant_dt, self.substeps = check_timing(control_dt, plant_dt)
        self.plant_model: PlantModel = check_plant_version(plant_version)
        self._privileged = check_privileged(privileged)
        self._overrides = make_overrides(fdi_mode, fdi_latency_s, duration_s, disturbances,
                                         turbulence, sensor_noise, FDI_MODES)
        self._base = base.for_task(self.task)
        if isinstance(self._base, Scenario):  # checked now, not at the first reset
            self._base = apply_overrides(self._base, self._overrides, self.control_dt)
        else:
            check_distribution_duration(self._base, self._overrides["duration_s"])
        self.effectors: tuple[Effector, ...] = resolve_effector_set(check_effectors(effectors))
        check_kinds(reward, terminations, guidance, copy_obs, (GuidanceConfig, Mapping))
        # plant uncertainty (overrides the scenario's; see ftfc_gym.aircraft.uncertainty)
        self._aero_uncertainty = resolve_uncertainty(aero_uncertainty)
        self.aero_perturbation: AeroPerturbation | None = None
        self._reward_terms = resolve_reward(reward)
        self._termination_spec = terminations
        resolve_terminations(terminations)  # validate now
        self.fdi_observed = (self._overrides["fdi_mode"] or self._base.fdi_mode) != "none"

        # ---- spaces and the hot path's fixed data
        self.tracked: tuple[str, ...] = self.task_spec.tracked
        self.layout: ObservationLayout = observation_layout(
            self.task, [e.name for e in self.effectors], self.fdi_observed, self._privileged)
        self.observation_space = self.task_spec.observation_space(self.layout)
        n = len(self.effectors)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        self._action_shape = (n,)
        self._autothrottle = self.task_spec.guided and not any(
            e.group == "engine" for e in self.effectors)
        self._data = StepData(self.tracked, n)
        self._refs = References(self.task_spec, self.control_dt, GuidanceConfig.from_dict(
            guidance) if isinstance(guidance, Mapping) else guidance)
        self._observer = Observer(self.layout, self.tracked, copy_obs, self.control_dt)
        self._io = PlantIO(Plant(dt=self.plant_dt, model=self.plant_model), self.effectors)
        self._fdi = FdiTracker(None, None, [])
        self._scenario: Scenario | None = None
        self._trim: TrimResult | None = None
        self._limits: AssessmentLimits | None = None
        self._recorder: TrajectoryRecorder | None = None
        self._events: list[Event] = []
        self._k = 0
        self._fig: Any = None
        self._window: Any = None

    # ------------------------------------------------------------------------------ API
    def _after_reset(self, value: Any, what: str = "") -> Any:
        if value is None:
            raise RuntimeError(f"call reset() first{what}")
        return value

    @property
    def observation_regime(self) -> str:
        """``"sensors"``: the observation holds sensor channels only (the default);
        ``"privileged"``: the truth channels thrust_1 .. thrust_4 and alphadot end the
        ``state`` key (``privileged=True``). ``info["observation_regime"]`` at reset and the
        trajectory's ``meta`` say the same."""
        return OBSERVATION_REGIMES[self._privileged]

    @property
    def plant(self) -> Plant:
        """The JSBSim plant of the current episode."""
        return self._io.plant

    @property
    def scenario(self) -> Scenario:
        """The scenario of the current episode (after :meth:`reset`)."""
        return self._after_reset(self._scenario)

    @property
    def time(self) -> float:
        """Episode time, s."""
        return self._k * self.control_dt

    @property
    def recorder(self) -> TrajectoryRecorder:
        """The trajectory recorder of the current episode (true values, one row per step)."""
        return self._after_reset(self._recorder)

    @property
    def events(self) -> tuple[Event, ...]:
        """The episode's events so far (fault onsets, FDI report changes, the end)."""
        return tuple(self._events)

    @property
    def fdi_report(self) -> FdiReport | None:
        """The FDI report the controller currently has (``None`` in FDI mode ``"none"``);
        ``info["fdi"]`` holds its dict form."""
        return self._fdi.report

    @property
    def trim_result(self) -> TrimResult:
        """The trim of the current episode (``info["trim"]`` holds its dict form)."""
        return self._after_reset(self._trim)

    def assessment_task(self) -> str:
        """The assessment task type of the current episode (after :meth:`reset`, see
        :meth:`Task.assessment_task`)."""
        return self.task_spec.assessment_task(self.scenario)

    def assessment_limits(self) -> AssessmentLimits:
        """The aircraft-dependent assessment limits of the current episode (after
        :meth:`reset`; see :func:`ftfc_gym.envs.tasks.assessment_limits`)."""
        trim = self._after_reset(self._trim, ": the limits depend on the flight condition")
        if self._limits is None:
            self._limits = assessment_limits(self.scenario.flight_condition, trim.positions,
                                             self.effectors)
        return self._limits

    def trim_action(self) -> np.ndarray:
        """The normalised action holding the trim positions (float32; after :meth:`reset`)."""
        self._after_reset(self._trim, ": the trim action depends on the scenario")
        return np.array(self._data.trim_action_values, dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode in trim at the scenario's flight condition: the healthy trim, or,
        with ``Scenario.start="trimmed-damaged"``, the trim with the faults of t = 0 in place
        (:mod:`~ftfc_gym.envs.plant_setup`); ``info["start_trim"]`` says whether the start is
        a trim and what it leaves unbalanced.

        ``options={"scenario": ...}`` flies another scenario (name or object) this episode;
        other keys are refused.
        """
        opts = check_reset_options(options)
        super().reset(seed=seed)
        rng = self.np_random
        base = self._base
        if "scenario" in opts:
            base = get_scenario(opts["scenario"]).for_task(self.task)
        self._scenario = sc = episode_scenario(base, self._overrides, self.control_dt, rng,
                                               self.fdi_observed)
        fc, dist = sc.flight_condition, sc.disturbances
        # a fresh JSBSim instance per episode: JSBSim carries rounding-level state
        # (engine spool, initial-condition object) from one trim to the next, and a fresh one
        # makes reset(seed) reproducible bit for bit
        plant = Plant(dt=self.plant_dt, model=self.plant_model)
        self._io = io = PlantIO(plant, self.effectors)
        ref = sc.resolved_reference()
        js_seed = int(rng.integers(1, 2**31 - 1))
        self.aero_perturbation = draw_and_apply(  # before the trim: it trims the true plant
            plant, self._aero_uncertainty if self._aero_uncertainty is not None
            else sc.aero_uncertainty, rng)
        # ---- the start trim (healthy, or damaged: Scenario.start), faults and FDI
        self._events = []
        start = start_episode(plant, sc, ref, js_seed, self._events, effectors=self.effectors,
                              autothrottle=self._autothrottle)
        self._trim, io.geo = start.trim, start.geo
        self._faults, self._fdi = start.faults, start.fdi
        trim, self._limits = self._trim, None

        # ---- commands: trim everywhere; the action effectors' trim as the trim action
        data = self._data
        data.trim_action_values = data.prev_action_values = data.action_values = io.start(
            trim.positions, self._faults)

        # ---- sensor errors (the recorder and the reward always see the truth)
        self._observer.start_episode(dist.sensor_noise, rng)

        # ---- rewards and terminations (the stall limit depends on the flaps)
        terms = resolve_terminations(self._termination_spec, fc.flap_deg)
        self._term_items = tuple((c.name, c.bind(data)) for c in terms)
        self._reward_items = tuple((t.name, t.bind(data)) for t in self._reward_terms)

        # ---- references
        self._k = 0
        self._n_steps = int(round(sc.duration_s / self.control_dt))
        self._read_state()
        self._refs.reset(ref, self._n_steps, trim.theta, trim.throttle, data.state_values,
                         io.ground_track)
        data.err_values = self._refs.errors
        self._recorder = TrajectoryRecorder(self._observer.record_names, self._n_steps,
                                            self.control_dt)
        self._terminated_by: str | None = None
        self._episode_done = False
        obs = self._publish(self._fdi.report)
        report = self._fdi.report
        info = {"t": 0.0, "scenario": sc.name,
                "active_faults": self._faults.active if self._faults else (),
                "fdi": None if report is None else report.to_dict(),
                "trim": trim.to_dict(), "trim_action": self.trim_action(),
                "start_trim": start.info, "observation_regime": self.observation_regime}
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool,
                                                 dict[str, Any]]:
        """Apply a normalised action for one control step; see the module docstring."""
        if self._episode_done or self._scenario is None:
            raise RuntimeError("call reset() before step() (the episode has ended)"
                               if self._episode_done else "call reset() before step()")
        act = normalised_action(action, self._action_shape)  # Python floats: the hot path
        data, io = self._data, self._io
        data.prev_action_values, data.action_values = data.action_values, act
        io.command(act, self._k * self.control_dt, self._faults,
                   self._refs.throttle if self._autothrottle else None)
        terminated = False
        for _ in range(self.substeps):
            if not io.run():
                terminated, self._terminated_by = True, "simulation_stopped"
                break
        self._k += 1
        t = self._k * self.control_dt
        if not self._read_state():
            terminated, self._terminated_by = True, "non_finite_state"
        changed = (self._fdi.model is not None and self._faults is not None  # (with a model)
                   and self._faults.active and self._fdi.update(t, self._faults.truth))
        self._refs.update(self._k, data.state_values, io.ground_track)
        data.err_values = self._refs.errors
        reward_terms = {name: fn() for name, fn in self._reward_items}
        constraints: dict[str, float] = {}
        for name, fn in self._term_items:
            constraints[name] = g = fn()
            if g > 0.0 and not terminated:
                terminated, self._terminated_by = True, name
        truncated = (not terminated) and self._k >= self._n_steps
        obs = self._publish(self._fdi.report if changed else None)
        info: dict[str, Any] = {"t": t, "constraints": constraints, "reward_terms": reward_terms,
                                "active_faults": self._faults.active if self._faults else ()}
        if changed:
            info["fdi"] = self._fdi.info
        if terminated or truncated:
            self._episode_done = True
            self._events.append(Event(t, "termination" if terminated else "truncation",
                                      self._terminated_by or "time limit"))
            info["terminated_by"] = self._terminated_by
            info["episode_summary"] = self.episode_summary()
        if self.render_mode == "human":
            self.render()
        return obs, float(sum(reward_terms.values())), terminated, truncated, info

    # ------------------------------------------------------------------------------ internals
    def _read_state(self) -> bool:
        finite = self._io.read()
        self._data.state_values = self._io.state
        return finite

    def _publish(self, fdi_report: FdiReport | None) -> dict[str, np.ndarray]:
        """Record the current step (true values) and return its observation."""
        d, refs = self._data, self._refs
        state = d.state_values
        if self._privileged:
            head = self.task_spec.head(state, refs.values, d.err_values, refs.targets,
                                       self._io.positions, d.action_values,
                                       d.trim_action_values)
        else:  # the observed channels, then the privileged truth (recorded, not observed)
            head = self.task_spec.head(state[:_N_SENSORS], refs.values, d.err_values,
                                       refs.targets, self._io.positions, d.action_values,
                                       d.trim_action_values)
            head += state[_N_SENSORS:]
        row = self.recorder.row(self._k)
        row[:] = head  # one conversion of the Python floats; the observer copies the row
        return self._observer.publish(row, refs.values, fdi_report)

    # ------------------------------------------------------------------------------ results
    def trajectory(self) -> Trajectory:
        """The episode so far as an assessment :class:`Trajectory` (true states, SI; see
        :meth:`TrajectoryRecorder.trajectory`)."""
        meta = {"scenario": self.scenario.summary(), "task": self.task,
                "effectors": [e.name for e in self.effectors], "control_dt": self.control_dt,
                "plant_dt": self.plant_dt, "terminated_by": self._terminated_by,
                "observation_regime": self.observation_regime,
                "env_id": self.spec.id if self.spec is not None else None}
        return self.recorder.trajectory(self.tracked, self.effectors, self.task_spec.guided,
                                        self._autothrottle, self._events, meta)

    def episode_summary(self) -> dict[str, Any]:
        """Summary metrics of the episode so far (nMAE per tracked state, survival, ...)."""
        limits = {e.name: (e.min_value, e.max_value) for e in self.effectors}
        out: dict[str, Any] = {"scenario": self.scenario.name, "task": self.task,
                               "terminated_by": self._terminated_by}
        out.update(summary_metrics(self.trajectory(), effector_limits=limits))
        return out

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an image (H, W, 3) of the tracked states against their references
        and the action effectors' positions so far; ``human``: the same in a window."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to "
                            "gym.make")
            return None
        if self.render_mode == "human":
            from ftfc_gym.envs.render import HumanWindow

            if self._window is None:
                self._window = HumanWindow(self.metadata["render_fps"])
            self._window.show(self)
            return None
        from ftfc_gym.envs.render import draw

        image, self._fig = draw(self, self._fig, False)
        return image

    def close(self) -> None:
        """Release the figure and the window (the JSBSim instance is freed with the env)."""
        if self._fig is not None:
            from ftfc_gym.envs.render import close

            close(self._fig)
            self._fig = None
        if self._window is not None:
            self._window.close()
            self._window = None
