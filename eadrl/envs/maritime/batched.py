"""Many sea scenes at once: :class:`BatchedSeaEnv`, a gymnasium ``VectorEnv`` that steps B scenes in stacked arrays.

``BatchedSeaEnv(64, "eadrl/SeaMultiVessel-v0")`` behaves as 64 copies of the single env side by side (a
``SyncVectorEnv`` of them with the same autoreset mode): with the same seeds and actions it gives the same
observations, rewards, terminations and truncations bit for bit, across autoresets too
(``tests/envs/maritime/test_batched.py``), and the same episode metrics and trace rows. It steps every scene in one
pass over (B, N) arrays (:class:`BatchedMaritimeTask`): the vessel dynamics
(:class:`~eadrl.envs.maritime.dynamics.StackedFleetDynamics`), LOS guidance
(:class:`~eadrl.envs.maritime.guidance.StackedPaths`), the pairwise risk and COLREGs classification (their functions
take a leading scene axis), the COLREGs monitor (:class:`~eadrl.envs.maritime.colregs.StackedColregsMonitor`),
scripted targets, outcomes, reward terms, observations and trace values. What stays per scene: drawing and setting
up a scene at reset (each scene keeps its own :class:`~eadrl.envs.maritime.task.MaritimeTask` for that, and for its
episode metrics at the end), scripted course changes when they fall due, the narrow-phase hull overlap test of
vessels that come within half their lengths, and building the info dicts of episodes that end.

Scenes are padded to ``max_vessels`` vessels; padding vessels never exist for the other vessels (they are treated as
having left the scene). Supported: :data:`SUPPORTED_ENVS` with vessels of the default model and size, no land, no
replayed tracks, a constant drift (or none) and no rendering; a scene that breaks this raises ``ValueError`` at
its reset.

Autoreset (``metadata["autoreset_mode"]``): gymnasium's :class:`~gymnasium.vector.AutoresetMode`, by default
``NEXT_STEP`` as in gymnasium's own vector envs. ``SAME_STEP`` resets a finished scene in the step it ends
(``infos["final_obs"]`` and ``infos["final_info"]`` hold its last observation and info; what SB3 needs,
:class:`~eadrl.envs.common.vec_env.VectorEnvAdapter`). ``DISABLED`` leaves resets to the caller
(``reset(options={"reset_mask": ...})``); until then a finished scene idles: its action is ignored, it returns its
final observation, reward 0 and no flags.

Infos (gymnasium's dict of arrays, each key with a ``_key`` mask of the scenes it is set for): ``reward_terms``
(term name -> the weighted contributions, (B,) for the one-vessel envs, (B, n_agents) for the joint env, 0 for
agents no longer acting) for the scenes that stepped; ``termination_reason`` and ``episode_metrics`` (what the single
env's info has) for the scenes whose episode ended; ``trace`` (the single env's trace rows) when ``trace=True``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from eadrl.envs.common.env import EpisodeBook, JointNavigationEnv, NavigationEnv
from eadrl.envs.common.features import BehaviourPartition, ClassicManoeuvres, ObservationLayout
from eadrl.envs.common.geometry import rectangles_overlap
from eadrl.envs.common.task import TRUNCATION_REASONS
from eadrl.envs.maritime.colregs import (
    ROLE_FLAGS,
    ROLE_TABLE,
    Encounter,
    Role,
    StackedColregsMonitor,
    classify_encounters_of,
    sense_compiled,
    sense_operands,
)
from eadrl.envs.maritime.compiled import observe as observe_compiled
from eadrl.envs.maritime.compiled import step_terms
from eadrl.envs.maritime.dynamics import StackedFleetDynamics
from eadrl.envs.maritime.envs import SeaEncounterEnv, SeaImazuEnv, SeaMultiVesselEnv
from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.guidance import PathErrors, StackedPaths
from eadrl.envs.maritime.imazu import imazu_scenario
from eadrl.envs.maritime.risk import PairwiseRisk, domain_coefficients, pairwise_risk_of
from eadrl.envs.maritime.task import (
    _N_OWN_FEATURES,
    SCRIPTED_GIVE_WAY_TURN_RAD,
    SLOT,
    STEP_TERM_COLUMNS,
    TARGET_FEATURES,
    TERM,
    MaritimeConfig,
    MaritimeTask,
    scenario_cases,
)

#: the single envs a BatchedSeaEnv batches, by gymnasium id
SUPPORTED_ENVS: dict[str, type[NavigationEnv] | type[JointNavigationEnv]] = {
    "eadrl/SeaEncounter-v0": SeaEncounterEnv,
    "eadrl/SeaImazu-v0": SeaImazuEnv,
    "eadrl/SeaMultiVessel-v0": SeaMultiVesselEnv,
}
#: outcome codes: 0 while an agent runs, then 1 + its index in MaritimeTask.termination_reasons
_REASONS: tuple[str, ...] = MaritimeTask.termination_reasons
_COLLISION, _GROUNDING, _OFF_PATH, _ARRIVED, _MISSED, _TIMEOUT = (1 + _REASONS.index(r) for r in _REASONS)
_TRUNCATION_CODES = np.array([False, *(reason in TRUNCATION_REASONS for reason in _REASONS)])
_GIVE_WAY, _STAND_ON, _NONE = int(Role.GIVE_WAY), int(Role.STAND_ON), int(Encounter.NONE)
#: the trace fields after (step, time_s, agent), as MaritimeTask.trace_rows writes them
_TRACE_FIELDS = MaritimeTask._TRACE_FIELDS


def batches(env_id: str, config: MaritimeConfig | Mapping[str, Any] | None = None) -> bool:
    """Whether :class:`BatchedSeaEnv` takes ``env_id`` with ``config`` (each scene is still checked at its reset).

    :raises ValueError: a bad config of a supported env
    """
    if env_id not in SUPPORTED_ENVS:
        return False
    drift = MaritimeConfig.resolve(config, SUPPORTED_ENVS[env_id].config_defaults).drift_model()
    return drift is None or drift.is_constant


def max_vessels_of(config: MaritimeConfig) -> int:
    """The most vessels a scene of ``config`` can have (generated encounters or the Imazu cases it draws from)."""
    cases = scenario_cases(config.scenario)
    if cases:
        return max(len(imazu_scenario(case).vessels) for case in cases)
    if config.n_vessels:
        return config.n_vessels
    return config.generator_config().multi_vessel_count_range[1] if "multi" in config.kinds() else 2


class BatchedMaritimeTask:
    """The maritime task of ``n_scenes`` scenes stepped together in stacked arrays.

    Every scene is one :class:`~eadrl.envs.maritime.task.MaritimeTask` episode: :meth:`reset_scene` draws it with that
    scene's own task and loads it into the stacks, :meth:`step` advances every scene one decision interval exactly as
    :meth:`MaritimeTask.step` would, :meth:`observe`, :meth:`reward_terms` and :meth:`outcome_codes` give what
    :meth:`MaritimeTask.observe`, :meth:`~MaritimeTask.reward_terms` and :meth:`~MaritimeTask.outcomes` give, with a
    leading scene axis, and :meth:`store_scene` writes a scene back into its task (for
    :meth:`MaritimeTask.episode_metrics`). Agents are the first ``n_agents`` vessels of every scene.

    :param config: the settings of every scene (a constant drift or none)
    :param n_scenes: number of scenes S
    :param max_vessels: most vessels in a scene N
    :raises ValueError: on a tidal drift
    """

    def __init__(self, config: MaritimeConfig, n_scenes: int, max_vessels: int) -> None:
        drift = config.drift_model()
        if drift is not None and not drift.is_constant:
            raise ValueError("BatchedMaritimeTask: the drift must be constant (no current_table)")
        self.config = config
        #: each scene's own task: it draws and sets up the scene at reset and reports its episode metrics
        self.tasks = [MaritimeTask(config) for _ in range(n_scenes)]
        template = self.tasks[0]
        self.model = template.model
        self.n_scenes, self.max_vessels = n_scenes, max_vessels
        self.n_agents = a = template.n_controlled
        if a > max_vessels:
            raise ValueError(f"BatchedMaritimeTask: {a} controlled vessels do not fit in max_vessels={max_vessels}")
        self.layout: ObservationLayout = template.layout
        self.reward_term_names = template.reward_term_names
        self.reward_weights = template.reward_weights
        self.heading_offset_rad = template.heading_offset_rad
        s, n = n_scenes, max_vessels
        self.dynamics = StackedFleetDynamics(
            s, n, self.model, config.autopilot_gains(), config.integration_step_s, compiled=template.compiled
        )
        self._compiled = template.compiled
        self._thresholds = template.colregs_thresholds
        self.paths = StackedPaths(s, n, compiled=template.compiled)
        self.colregs = StackedColregsMonitor(s, n, **config.colregs_settings(), compiled=template.compiled)
        bow, inv_ahead_starboard, inv_astern_port = domain_coefficients(
            np.full(n, self.model.length_m), np.full(n, self.model.beam_m)
        )
        self._domain = (bow, inv_ahead_starboard[:, None], inv_astern_port[:, None])  # the same for every scene
        if template.compiled:
            self._sense_operands = sense_operands(self._domain, config.risk_distance_m, template.colregs_thresholds)
        self._pairs = np.triu_indices(n, 1)
        self._touch_distance_m = self.model.length_m  # half the summed lengths of two default vessels
        self._exists = np.zeros((s, n), dtype=bool)  # real vessels (the others pad the scene)
        self.alive = np.zeros((s, n), dtype=bool)
        self.cruise_m_s = np.ones((s, n))
        self.speed_target_m_s = np.ones((s, n))
        self.held_course_rad = np.full((s, n), np.nan)
        self.evading = np.zeros((s, n), dtype=bool)
        self.compliant = np.zeros((s, n), dtype=bool)
        self.time_s = np.zeros(s)
        self.step_index = np.zeros(s, dtype=np.int64)
        self.budget_s = np.zeros(s)
        self._pending_manoeuvres: list[list[tuple[float, int, Any]]] = [[] for _ in range(s)]
        self._next_manoeuvre_s = np.full(s, np.inf)
        self.last_action = np.zeros((s, a, 2))
        self.prev_action = np.zeros((s, a, 2))
        self.final_codes = np.zeros((s, a), dtype=np.int64)
        self._codes = np.zeros((s, a), dtype=np.int64)
        self._terms = np.zeros((s, a, len(self.reward_term_names)))
        self.min_distance_m = np.full((s, a), np.inf)
        self.sum_abs_cross_track_m = np.zeros((s, a))
        self.path_length_m = np.zeros((s, a))
        self._last_position_m = np.zeros((s, a, 2))
        self._abs_cross_track_m = np.zeros((s, a))
        self._departing_s = np.zeros((s, a))
        self._goal_dist_prev = np.zeros((s, a))
        self._ctrl_length_m = np.ones((s, a))
        self._ctrl_cruise_m_s = np.ones((s, a))
        self._arrival_gate_m = np.ones((s, a))
        self._off_path_limit_m = np.ones((s, a))
        self._planned_step_m = np.ones((s, a))
        self._agent_rows = np.arange(a)
        self._absent_target = template._absent_target
        self._land_distance_m = float(config.observation_range_m)  # no land: the range cap
        self._land_distances_m = np.full((s, n), self._land_distance_m)  # of every vessel (the compiled observation)
        self.errors = PathErrors._make(
            [np.zeros((s, n), dtype=np.int64), *(np.zeros((s, n)) for _ in range(6)), np.zeros((s, n), dtype=bool)]
        )
        pairs = (s, n, n)
        self.risk = PairwiseRisk._make(
            [np.full(pairs, np.inf), *(np.zeros(pairs) for _ in range(4)), np.zeros(pairs, dtype=bool), np.zeros(pairs)]
        )
        self.encounters = np.zeros(pairs, dtype=np.int64)

    # ------------------------------------------------------------------ scenes
    def reset_scene(self, scene: int, rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> None:
        """Start a new episode in scene ``scene`` with its own task (:meth:`MaritimeTask.reset`) and load it.

        :raises ValueError: a scene this batch cannot carry (land, replayed vessels, another vessel size, more than
            ``max_vessels`` vessels, agents that are not the first vessels)
        """
        task = self.tasks[scene]
        task.reset(rng, options)
        self._load(scene, task)

    def _load(self, s: int, task: MaritimeTask) -> None:
        """Copy a freshly reset task's scene into the stacks at scene ``s``."""
        n, a, cfg = task.n_vessels, self.n_agents, self.config
        assert task.scenario is not None
        default = (task.length_m == self.model.length_m).all() and (task.beam_m == self.model.beam_m).all()
        if (
            task.land is not None
            or task.replayed.size
            or not default
            or n > self.max_vessels
            or not np.array_equal(task.controlled, np.arange(a))
        ):
            raise ValueError(
                f"BatchedSeaEnv: scenario {task.scenario.name!r} ({n} vessels) does not fit the batch: it needs at most "
                f"{self.max_vessels} vessels of the default size, no land, no replayed vessels and the agents first"
            )
        self.dynamics.load(s, task.dynamics)
        self.paths.load(s, task.paths)
        self.colregs.load(s, task.colregs)
        for mine, theirs in zip(self.errors, task.errors, strict=True):
            mine[s] = 0
            mine[s, :n] = theirs
        for name, mine in zip(PairwiseRisk._fields, self.risk, strict=True):
            mine[s] = np.inf if name == "distance_m" else 0
            mine[s, :n, :n] = getattr(task.risk, name)
        self.encounters[s] = _NONE
        self.encounters[s, :n, :n] = task.encounters
        per_vessel: tuple[tuple[NDArray[Any], Any, Any], ...] = (
            (self._exists, True, False),
            (self.alive, task.alive, False),
            (self.cruise_m_s, task.cruise_m_s, 1.0),
            (self.speed_target_m_s, task.speed_target_m_s, 1.0),
            (self.held_course_rad, task.held_course_rad, np.nan),
            (self.evading, task.evading, False),
            (self.compliant, task.compliant, False),
        )
        for mine, theirs, padding in per_vessel:
            mine[s] = padding
            mine[s, :n] = theirs
        self.time_s[s], self.step_index[s], self.budget_s[s] = task.time_s, task.step_index, task.budget_s
        vessels = task.scenario.vessels
        scripted = [i for i, vessel in enumerate(vessels) if vessel.role == "scripted"]
        pending = sorted(((m.time_s, i, m) for i in scripted for m in vessels[i].manoeuvres), key=lambda item: item[:2])
        self._pending_manoeuvres[s] = pending
        self._next_manoeuvre_s[s] = pending[0][0] if pending else np.inf
        self.last_action[s], self.prev_action[s] = task.last_action, task.prev_action
        self.final_codes[s] = 0
        self.min_distance_m[s], self.sum_abs_cross_track_m[s] = task.min_distance_m, task.sum_abs_cross_track_m
        self.path_length_m[s] = task.path_length_m
        self._last_position_m[s] = [vessels[i].waypoints_m[0] for i in range(a)]  # the reset keeps the drawn start
        self._abs_cross_track_m[s] = np.abs(task.errors.cross_track_m[:a])
        self._departing_s[s] = 0.0
        self._goal_dist_prev[s] = task.errors.distance_to_goal_m[:a]
        self._ctrl_length_m[s], self._ctrl_cruise_m_s[s] = task.length_m[:a], task.cruise_m_s[:a]
        self._arrival_gate_m[s] = cfg.arrival_gate_lengths * self._ctrl_length_m[s]
        self._off_path_limit_m[s] = cfg.off_path_lengths * self._ctrl_length_m[s]
        self._planned_step_m[s] = self._ctrl_cruise_m_s[s] * cfg.decision_interval_s

    def store_scene(self, scene: int) -> MaritimeTask:
        """Write scene ``scene``'s clock, outcomes, episode metrics and COLREGs record into its task.

        :return: the task, whose :meth:`MaritimeTask.episode_metrics` are then this scene's
        """
        task = self.tasks[scene]
        task.time_s, task.step_index = float(self.time_s[scene]), int(self.step_index[scene])
        task.final_reason = [_REASONS[code - 1] if code else None for code in self.final_codes[scene].tolist()]
        task.min_distance_m = self.min_distance_m[scene].copy()
        task.sum_abs_cross_track_m = self.sum_abs_cross_track_m[scene].copy()
        task.path_length_m = self.path_length_m[scene].copy()
        self.colregs.store(scene, task.colregs)
        return task

    # ------------------------------------------------------------------ step
    def step(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """Advance every scene one decision interval (:meth:`MaritimeTask.step`).

        :param actions: (S, n_agents, 2) normalised actions in [-1, 1]; rows of inactive agents are ignored
        :param active: (S, n_agents) agents still running
        """
        cfg, a = self.config, self.n_agents
        self.prev_action, self.last_action = self.last_action, np.where(active[..., None], actions, 0.0)
        heading_ref = self._script_targets()
        heading_ref[:, :a] = self.errors.los_heading_rad[:, :a] + self.heading_offset_rad(self.last_action[..., 0])
        speed_ref = self.speed_target_m_s.copy()
        speed_ref[:, :a] = np.minimum(
            np.maximum(self._ctrl_cruise_m_s + cfg.max_speed_change_m_s * self.last_action[..., 1], cfg.min_speed_m_s),
            self.model.top_speed_m_s,
        )
        moving = self.alive.copy()
        moving[:, :a] &= active
        self.dynamics.advance(wrap_angle_rad(heading_ref), speed_ref, cfg.decision_interval_s, moving)
        self.time_s = self.time_s + cfg.decision_interval_s
        self.step_index += 1
        self._sense()
        state = self.dynamics.state
        penalties = self.colregs.update_of(
            self.encounters, self.risk, state[..., 2], self.dynamics.speed_m_s, self.time_s[:, None, None],
            self.errors.path_angle_rad,
        )  # fmt: skip
        self._resolve_outcomes(active, penalties)

    def _script_targets(self) -> NDArray[np.float64]:
        """Heading references of every vessel as :meth:`MaritimeTask._script_targets` sets the scripted ones' (the
        agents' are overwritten)."""
        heading = self.dynamics.state[..., 2]
        for s in np.flatnonzero(self.time_s >= self._next_manoeuvre_s).tolist():
            pending = self._pending_manoeuvres[s]
            while pending and self.time_s[s] >= pending[0][0]:
                _, i, manoeuvre = pending.pop(0)
                self.held_course_rad[s, i] = heading[s, i] + manoeuvre.heading_change_rad
                if manoeuvre.speed_m_s is not None:
                    self.speed_target_m_s[s, i] = manoeuvre.speed_m_s
            self._next_manoeuvre_s[s] = pending[0][0] if pending else np.inf
        give_way = ROLE_TABLE[self.colregs.latched] == _GIVE_WAY
        starts = (give_way & (self.risk.collision_risk > self.config.give_way_risk_threshold)).any(axis=-1) & self.compliant
        self.evading = (self.evading | starts) & give_way.any(axis=-1)
        errors = self.errors
        course = np.where(np.isnan(self.held_course_rad), errors.los_heading_rad, self.held_course_rad)
        evasion = errors.path_angle_rad + SCRIPTED_GIVE_WAY_TURN_RAD
        return np.where(self.evading & np.isnan(self.held_course_rad), evasion, course)

    def _sense(self) -> None:
        """Path errors, pairwise risk and COLREGs encounters of the current state (vessels gone or padding masked)."""
        dynamics = self.dynamics
        state = dynamics.state
        position, heading = state[..., 0:2], state[..., 2]
        self.errors = self.paths.update(position)
        if self._compiled:  # one kernel call: the risk, the encounters and the masks
            self.risk, self.encounters = sense_compiled(state, dynamics.velocity_ned_m_s, self.alive, self._sense_operands)
            return
        positions_and_velocities = np.stack((position, dynamics.velocity_ned_m_s)).view(np.complex128)[..., 0]
        risk = pairwise_risk_of(positions_and_velocities, heading, self._domain, self.config.risk_distance_m)
        dead = ~self.alive
        gone = dead[..., :, None] | dead[..., None, :]
        self.risk = risk._replace(
            distance_m=np.where(gone, np.inf, risk.distance_m),
            collision_risk=np.where(gone, 0.0, risk.collision_risk),
            in_domain=risk.in_domain & ~gone,
        )
        self.encounters = classify_encounters_of(positions_and_velocities, heading, self.risk, self._thresholds)
        self.encounters[gone] = _NONE

    def _collided(self) -> NDArray[np.bool_]:
        """(S, N) vessels whose hull outlines overlap another's (broad phase on the centre distance)."""
        first, second = self._pairs
        near = self.risk.distance_m[:, first, second] < self._touch_distance_m
        collided = np.zeros((self.n_scenes, self.max_vessels), dtype=bool)
        if near.any():
            state = self.dynamics.state
            length, beam = self.model.length_m, self.model.beam_m
            for s, pair in np.argwhere(near).tolist():  # rare: only hulls within half their summed lengths
                i, j = int(first[pair]), int(second[pair])
                hull_i = (state[s, i, 0], state[s, i, 1]), state[s, i, 2], length, beam
                hull_j = (state[s, j, 0], state[s, j, 1]), state[s, j, 2], length, beam
                if rectangles_overlap(*hull_i, *hull_j):
                    collided[s, [i, j]] = True
        return collided

    def _resolve_outcomes(self, active: NDArray[np.bool_], colregs_penalty: NDArray[np.float64]) -> None:
        """Outcomes, reward terms and episode metrics of the step (:meth:`MaritimeTask._resolve_outcomes`)."""
        cfg, a = self.config, self.n_agents
        risk, errors = self.risk, self.errors
        interval = cfg.decision_interval_s
        collided = self._collided()
        abs_cross = np.abs(errors.cross_track_m[:, :a])
        past_goal = errors.past_final_waypoint[:, :a]
        terms = np.zeros((self.n_scenes, a, len(self.reward_term_names)))
        if self._compiled:
            off_path = self._step_terms_compiled(active, colregs_penalty, terms)
        else:
            closing = (risk.tcpa_s[:, :a] > 0.0) & (risk.dcpa_m[:, :a] < risk.domain_radius_m[:, :a])
            closing &= self._exists[:, None, :]
            giving_way = self.colregs.has_give_way_duty[:, :a, 0]
            departing = abs_cross > np.maximum(self._abs_cross_track_m, self._off_path_limit_m)
            departing &= ~giving_way & ~closing.any(axis=-1)
            self._departing_s = np.where(departing, self._departing_s + interval, 0.0)
            off_path = self._departing_s >= cfg.off_path_grace_s
            self._abs_cross_track_m = abs_cross
        timeout = self.time_s >= self.budget_s - 1e-9
        inside_gate = abs_cross <= self._arrival_gate_m
        # The first reason that applies, in MaritimeTask._end_episodes' order (no land: no grounding).
        codes = np.select(
            (
                collided[:, :a],
                past_goal & inside_gate,
                past_goal & ~inside_gate,
                off_path,
                np.broadcast_to(timeout[:, None], off_path.shape),
            ),
            (_COLLISION, _ARRIVED, _MISSED, _OFF_PATH, _TIMEOUT),
            0,
        )
        codes[~active] = 0
        ended = codes != 0
        self.final_codes[ended] = codes[ended]
        self.alive &= ~collided
        self.alive[:, :a] &= ~ended
        self._codes = codes
        terms[..., TERM["arrival"]] = codes == _ARRIVED
        terms[..., TERM["collision"]] = -((codes == _COLLISION) | (codes == _GROUNDING)).astype(np.float64)
        terms[..., TERM["navigation_failure"]] = -((codes == _MISSED) | (codes == _OFF_PATH)).astype(np.float64)
        if not self._compiled:
            self._step_terms(active, colregs_penalty, terms, abs_cross, closing)
        terms[~active] = 0.0
        self._terms = terms

    def _step_terms(
        self,
        active: NDArray[np.bool_],
        colregs_penalty: NDArray[np.float64],
        terms: NDArray[np.float64],
        abs_cross: NDArray[np.float64],
        closing: NDArray[np.bool_],
    ) -> None:
        """The continuous reward terms of the step into ``terms``, and the episode metrics
        (:meth:`MaritimeTask._step_terms`)."""
        a, risk = self.n_agents, self.risk
        goal_dist = self.errors.distance_to_goal_m[:, :a]
        progress = (self._goal_dist_prev - goal_dist) / self._planned_step_m
        self._goal_dist_prev = goal_dist
        speed = self.dynamics.speed_m_s[:, :a]
        cruise = self._ctrl_cruise_m_s
        terms[..., TERM["path_keeping"]] = np.expm1(-abs_cross / self._ctrl_length_m)
        terms[..., TERM["progress"]] = progress
        terms[..., TERM["speed_keeping"]] = -(((speed - cruise) / cruise) ** 2)
        terms[..., TERM["collision_risk"]] = -np.where(closing, risk.collision_risk[:, :a], 0.0).max(axis=-1, initial=0.0)
        terms[..., TERM["colregs"]] = -colregs_penalty[:, :a]
        change = self.last_action - self.prev_action
        terms[..., TERM["control_smoothness"]] = -(change * change).sum(axis=-1) / 8.0
        nearest = risk.distance_m[:, :a].min(axis=-1, initial=np.inf)
        position = self.dynamics.state[:, :a, 0:2].copy()
        moved = position - self._last_position_m
        travelled = np.hypot(moved[..., 0], moved[..., 1])
        self._last_position_m = position
        self.min_distance_m = np.where(active, np.minimum(self.min_distance_m, nearest), self.min_distance_m)
        self.sum_abs_cross_track_m += np.where(active, abs_cross, 0.0)
        self.path_length_m += np.where(active, travelled, 0.0)

    def _step_terms_compiled(
        self, active: NDArray[np.bool_], colregs_penalty: NDArray[np.float64], terms: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """The departure test, the continuous terms and the episode metrics by the compiled kernel
        (:meth:`MaritimeTask._step_terms_compiled`, the agents' state in place).

        :return: (S, n_agents) agents off their path
        """
        dynamics, errors, risk = self.dynamics, self.errors, self.risk
        off_path = np.empty(active.shape, dtype=bool)
        agent_state = (
            self._abs_cross_track_m, self._departing_s, self._goal_dist_prev, self.min_distance_m,
            self.sum_abs_cross_track_m, self.path_length_m, self._last_position_m,
        )  # fmt: skip
        step_terms(
            self._agent_rows,
            (dynamics.state, dynamics.speed_m_s, errors.cross_track_m, errors.distance_to_goal_m, colregs_penalty),
            (risk.distance_m, risk.dcpa_m, risk.tcpa_s, risk.domain_radius_m, risk.collision_risk),
            (self._exists, errors.past_final_waypoint, self.colregs.has_give_way_duty[..., 0], active),
            agent_state,
            (self._off_path_limit_m, self._planned_step_m, self._ctrl_length_m, self._ctrl_cruise_m_s),
            (self.last_action, self.prev_action),
            (self.config.decision_interval_s, self.config.off_path_grace_s),
            STEP_TERM_COLUMNS,
            terms,
            off_path,
        )
        return off_path

    # ------------------------------------------------------------------ outputs
    def outcome_codes(self) -> NDArray[np.int64]:
        """(S, n_agents) the step's outcome of every agent: 0 if it goes on, else 1 + the index of its reason in
        :attr:`MaritimeTask.termination_reasons`."""
        return self._codes

    def reward_terms(self) -> NDArray[np.float64]:
        """(S, n_agents, n_terms) the unweighted reward terms of the step."""
        return self._terms

    def observe(self) -> NDArray[np.float64]:
        """(S, n_agents, D) raw observations, as :meth:`MaritimeTask.observe` gives them."""
        dynamics, errors, risk = self.dynamics, self.errors, self.risk
        s, a, n = self.n_scenes, self.n_agents, self.max_vessels
        state = dynamics.state
        if self._compiled:
            out = np.empty((s, a, len(self.layout)))
            own_fields = (
                state, dynamics.speed_m_s, dynamics.rudder_rad, errors.cross_track_m, errors.path_angle_rad,
                errors.los_heading_rad, errors.distance_to_goal_m, self._land_distances_m,
                self._ctrl_cruise_m_s, self.last_action,
            )  # fmt: skip
            risk_fields = (
                risk.distance_m, risk.relative_bearing_rad, risk.dcpa_m, risk.tcpa_s, risk.domain_radius_m,
                risk.collision_risk,
            )  # fmt: skip
            observe_compiled(
                own_fields, risk_fields, self.colregs.latched, self._agent_rows, ROLE_FLAGS, self._absent_target,
                _N_OWN_FEATURES, out,
            )  # fmt: skip
            return out
        own_state = state[:, :a]
        heading = own_state[..., 2]
        own = np.empty((s, a, _N_OWN_FEATURES))
        own[..., 0:2] = own_state[..., 3:5]
        np.rad2deg(own_state[..., 5], out=own[..., 2])
        np.subtract(dynamics.speed_m_s[:, :a], self._ctrl_cruise_m_s, out=own[..., 3])
        own[..., 4] = errors.cross_track_m[:, :a]
        own[..., 5] = wrap_angle_rad(heading - errors.path_angle_rad[:, :a])
        own[..., 6] = wrap_angle_rad(errors.los_heading_rad[:, :a] - heading)
        own[..., 7] = errors.distance_to_goal_m[:, :a]
        own[..., 8] = self._land_distance_m
        np.rad2deg(dynamics.rudder_rad[:, :a], out=own[..., 9])
        own[..., 10:12] = self.last_action
        k = self.config.n_observed_targets
        cr, distance = risk.collision_risk[:, :a].copy(), risk.distance_m[:, :a]
        cr[:, self._agent_rows, self._agent_rows] = -1.0  # a vessel is never its own target
        cr[distance == np.inf] = -1.0  # vessels that left the scene, and padding
        # Targets by decreasing collision risk, ties by distance; absent slots keep the "far, no risk" values.
        order = np.lexsort((distance, -cr), axis=-1)[..., :k]
        slots = order.shape[-1]
        rows = (np.arange(s)[:, None, None] * n + self._agent_rows[:, None]) * n
        flat = rows + order  # of (scene, own ship, target) in the (S, N, N) arrays
        targets = np.empty((s, a, k, len(TARGET_FEATURES)))
        targets[:] = self._absent_target
        roles = ROLE_TABLE[self.colregs.latched.ravel().take(flat)]
        filled = targets[:, :, :slots]
        filled[..., SLOT["present"]] = 1.0
        filled[..., SLOT["clearance_m"]] = risk.distance_m.ravel().take(flat) - risk.domain_radius_m.ravel().take(flat)
        filled[..., SLOT["relative_bearing_rad"]] = risk.relative_bearing_rad.ravel().take(flat)
        target_of = np.arange(s)[:, None, None] * n + order  # of (scene, target) in the (S, N) arrays
        filled[..., SLOT["relative_course_rad"]] = wrap_angle_rad(state[..., 2].ravel().take(target_of) - heading[..., None])
        filled[..., SLOT["speed_m_s"]] = dynamics.speed_m_s.ravel().take(target_of)
        filled[..., SLOT["dcpa_m"]] = risk.dcpa_m.ravel().take(flat)
        filled[..., SLOT["tcpa_s"]] = risk.tcpa_s.ravel().take(flat)
        filled[..., SLOT["collision_risk"]] = risk.collision_risk.ravel().take(flat)
        filled[..., SLOT["give_way"]] = roles == _GIVE_WAY
        filled[..., SLOT["stand_on"]] = roles == _STAND_ON
        absent = np.take_along_axis(cr, order, axis=-1) < 0.0
        if absent.any():
            filled[absent] = self._absent_target
        return np.concatenate((own, targets.reshape(s, a, -1)), axis=-1)

    def trace_values(self) -> NDArray[np.float64]:
        """(S, n_agents, 17) the values of the trace fields (:meth:`MaritimeTask.trace_rows` after step, time and
        agent), of every agent."""
        dynamics, errors, risk, a = self.dynamics, self.errors, self.risk, self.n_agents
        values = np.empty((self.n_scenes, a, len(_TRACE_FIELDS)))
        values[..., 0:6] = dynamics.state[:, :a]
        values[..., 6] = dynamics.speed_m_s[:, :a]
        values[..., 7] = dynamics.rudder_rad[:, :a]
        values[..., 8] = dynamics.thrust_n[:, :a]
        values[..., 9] = errors.cross_track_m[:, :a]
        values[..., 10] = wrap_angle_rad(values[..., 2] - errors.path_angle_rad[:, :a])
        values[..., 11] = errors.distance_to_goal_m[:, :a]
        distance = risk.distance_m[:, :a]
        distance.min(axis=-1, initial=np.inf, out=values[..., 12])
        (distance - risk.domain_radius_m[:, :a]).min(axis=-1, initial=np.inf, out=values[..., 13])
        risk.collision_risk[:, :a].max(axis=-1, initial=0.0, out=values[..., 14])
        values[..., 15:17] = self.last_action
        return values


class BatchedSeaEnv(VectorEnv):
    """``num_envs`` scenes of one sea env (:data:`SUPPORTED_ENVS`) as a gymnasium vector env (module docstring).

    Seeds and options as gymnasium's ``SyncVectorEnv``: ``reset(seed=s)`` seeds scene i with ``s + i``, a list gives one
    seed per scene, each scene draws from its own generator from then on; ``options`` go to every scene reset
    (``"reset_mask"`` picks the scenes to reset).

    :param num_envs: number of scenes B
    :param env_id: the single env
    :param config: its settings (a MaritimeConfig or a mapping of overrides of the env's defaults)
    :param autoreset_mode: gymnasium's autoreset mode
    :param trace: whether infos carry the trace rows (``infos["trace"]``)
    :param max_vessels: most vessels in a scene (default: what the config can generate, :func:`max_vessels_of`)
    :raises ValueError: an unsupported env id or setting
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium's class attribute

    def __init__(
        self,
        num_envs: int,
        env_id: str = "eadrl/SeaEncounter-v0",
        config: MaritimeConfig | Mapping[str, Any] | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        trace: bool = False,
        max_vessels: int | None = None,
    ) -> None:
        if env_id not in SUPPORTED_ENVS:
            raise ValueError(f"BatchedSeaEnv: env_id must be one of {', '.join(SUPPORTED_ENVS)}, got {env_id!r}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"BatchedSeaEnv: num_envs must be an int >= 1, got {num_envs!r}")
        env_class = SUPPORTED_ENVS[env_id]
        cfg = MaritimeConfig.resolve(config, env_class.config_defaults)
        self.env_id, self.config, self.num_envs = env_id, cfg, num_envs
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.trace = trace
        self.task = BatchedMaritimeTask(cfg, num_envs, max_vessels_of(cfg) if max_vessels is None else max_vessels)
        self.joint = issubclass(env_class, JointNavigationEnv)
        template = self.task.tasks[0]
        self._agent_names = template.agent_names
        if not self.joint and len(self._agent_names) != 1:
            raise ValueError(f"BatchedSeaEnv: {env_id} drives one vessel, the config controls {len(self._agent_names)}")
        a, dim = self.task.n_agents, len(self.task.layout)
        self.single_observation_space = (
            spaces.Box(-1.0, 1.0, shape=(a * dim,), dtype=np.float32) if self.joint else self.task.layout.space()
        )
        self._action_shape = (num_envs, a * len(template.action_features))
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=self._action_shape[1:], dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._manoeuvres = template.manoeuvres if not self.joint or a == 1 else None
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._books = [EpisodeBook(a) for _ in range(num_envs)]
        self._returns = np.zeros((num_envs, a))
        self._lengths = np.zeros((num_envs, a), dtype=np.int64)
        self._active = np.zeros((num_envs, a), dtype=bool)  # agents still running (none before the first reset)
        self._reasons = np.zeros((num_envs, a), dtype=np.int64)
        self._agent_obs = np.zeros((num_envs, a, dim), dtype=np.float32)  # each agent's latest observation
        self._started = np.zeros(num_envs, dtype=bool)  # scenes reset at least once
        self._autoreset = np.zeros(num_envs, dtype=bool)  # NEXT_STEP: scenes that reset at the next step

    # ------------------------------------------------------------------ declarations
    @property
    def behaviour_partition(self) -> BehaviourPartition | None:
        """The task's declared behaviour partition (read by the EADRL classifier)."""
        return self.task.tasks[0].partition

    @property
    def classic_manoeuvres(self) -> ClassicManoeuvres | None:
        """The single env's classic manoeuvres (None for the joint env of several vessels)."""
        return self._manoeuvres

    @property
    def observation_layout(self) -> ObservationLayout:
        """The declared observation features of one vessel."""
        return self.task.layout

    # ------------------------------------------------------------------ reset
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset every scene, or those of ``options["reset_mask"]`` (gymnasium's ``SyncVectorEnv`` semantics).

        :raises ValueError: seeds of the wrong number, a bad reset mask, a scene the batch cannot carry
        """
        n = self.num_envs
        seeds = [None] * n if seed is None else [seed + i for i in range(n)] if isinstance(seed, int) else list(seed)
        if len(seeds) != n:
            raise ValueError(f"BatchedSeaEnv.reset: expected {n} seeds, got {len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", np.ones(n, dtype=bool))
        if not isinstance(mask, np.ndarray) or mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
            raise ValueError(f"BatchedSeaEnv.reset: reset_mask must be a bool array of shape ({n},) with a True entry")
        scenes = np.flatnonzero(mask).tolist()
        for scene in scenes:
            self._reset_scene(scene, seeds[scene], options or None)
        self._autoreset[scenes] = False
        self._started[scenes] = True
        # The single env's reset info: the agent's name, or all of them (the joint env).
        key, value = ("agents", self._agent_names) if self.joint else ("agent", self._agent_names[0])
        names = np.empty(n, dtype=object)
        for scene in scenes:
            names[scene] = value
        return self._observations(), {key: names, f"_{key}": mask.copy()}

    def _reset_scene(self, scene: int, seed: int | None, options: dict[str, Any] | None) -> None:
        """Start scene ``scene``'s next episode: seeded like ``gym.Env.reset`` (a seed makes a new generator, else the
        scene's own goes on), its book cleared, its agents' first observations taken."""
        if seed is not None or self._rngs[scene] is None:
            self._rngs[scene] = seeding.np_random(seed)[0]
        rng = self._rngs[scene]
        assert rng is not None
        self.task.reset_scene(scene, rng, options)
        self._returns[scene] = 0.0
        self._lengths[scene] = 0
        self._active[scene] = True
        self._reasons[scene] = 0
        self._agent_obs[scene] = self.task.layout.normalise(self.task.tasks[scene].observe())

    def _observations(self) -> NDArray[np.float32]:
        """(B, obs_dim) every scene's observation: its agents' latest, concatenated."""
        return self._agent_obs.reshape(self.num_envs, -1).copy()

    # ------------------------------------------------------------------ step
    def step(
        self, actions: Any
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        """Step every scene (module docstring for the autoreset and the infos).

        :param actions: (B, action_dim) normalised actions; entries outside [-1, 1] are clipped
        :raises ValueError: actions of the wrong shape, NaN or infinite actions (naming the scenes)
        :raises RuntimeError: before the first reset
        """
        if not self._started.all():
            raise RuntimeError(f"BatchedSeaEnv.step(): scene(s) {np.flatnonzero(~self._started).tolist()} never reset")
        n, a = self.num_envs, self.task.n_agents
        array = np.asarray(actions, dtype=np.float64)
        if array.shape != self._action_shape:
            raise ValueError(f"actions must have shape {self._action_shape}, got {array.shape}")
        finite = np.isfinite(array).all(axis=1)
        if not finite.all():
            bad = np.flatnonzero(~finite).tolist()
            raise ValueError(f"actions must be finite, got NaN or inf for scene(s) {bad}: {array[bad].tolist()}")
        clipped = np.minimum(np.maximum(array, -1.0), 1.0).reshape(n, a, -1)
        stepping: NDArray[np.bool_] = np.logical_or.reduce(self._active, axis=1)  # episodes going on (the rest idle)
        active = self._active.copy()
        task = self.task
        task.step(clipped, active)
        contributions = task.reward_terms() * task.reward_weights
        rewards = contributions.sum(axis=-1)
        codes = task.outcome_codes()
        self._returns += np.where(active, rewards, 0.0)
        self._lengths += active
        ended = codes != 0
        self._reasons[ended] = codes[ended]
        self._active &= ~ended
        observations = task.layout.normalise(task.observe())
        np.copyto(self._agent_obs, observations, where=active[..., None])
        done: NDArray[np.bool_] = stepping & ~self._active.any(axis=1)
        truncated: NDArray[np.bool_]
        if self.joint:
            reward = _sum_of_active(rewards, active)
            truncated = done & _TRUNCATION_CODES[self._reasons].all(axis=1, where=self._reasons != 0)
        else:
            reward = rewards[:, 0].copy()
            truncated = done & _TRUNCATION_CODES[self._reasons[:, 0]]
        terminated: NDArray[np.bool_] = done & ~truncated
        infos = self._step_infos(contributions, active, stepping, done)
        reward[~stepping] = 0.0
        return self._finish_step(reward, terminated, truncated, infos)

    def _finish_step(
        self,
        reward: NDArray[np.float64],
        terminated: NDArray[np.bool_],
        truncated: NDArray[np.bool_],
        infos: dict[str, Any],
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        """The step's outputs after the autoreset of the scenes due (module docstring)."""
        done = terminated | truncated
        mode = self.autoreset_mode
        if mode == AutoresetMode.SAME_STEP and done.any():
            scenes = np.flatnonzero(done).tolist()
            final_obs = np.full(self.num_envs, None, dtype=object)
            final_obs[scenes] = list(self._observations()[scenes])
            infos = {**infos, "final_obs": final_obs, "_final_obs": done.copy(), "final_info": dict(infos)}
            infos["_final_info"] = done.copy()
            for scene in scenes:
                self._reset_scene(scene, None, None)
        elif mode == AutoresetMode.NEXT_STEP:
            due = np.flatnonzero(self._autoreset).tolist()
            for scene in due:
                self._reset_scene(scene, None, None)
            reward[due] = 0.0
            terminated[due] = truncated[due] = False
            self._autoreset = done
        return self._observations(), reward, terminated, truncated, infos

    def _step_infos(
        self,
        contributions: NDArray[np.float64],
        active: NDArray[np.bool_],
        stepping: NDArray[np.bool_],
        done: NDArray[np.bool_],
    ) -> dict[str, Any]:
        """The infos of the scenes that stepped (``reward_terms``, ``trace``) and of those whose episode ended."""
        n = self.num_envs
        terms = contributions if self.joint else contributions[:, 0]
        infos: dict[str, Any] = {
            "reward_terms": {name: terms[..., j] for j, name in enumerate(self.task.reward_term_names)},
            "_reward_terms": stepping.copy(),
        }
        if self.trace:
            infos["trace"] = self._trace(contributions.sum(axis=-1), active, stepping)
            infos["_trace"] = stepping.copy()
        if done.any():
            reasons = np.full(n, None, dtype=object)
            metrics = np.full(n, None, dtype=object)
            for scene in np.flatnonzero(done).tolist():
                reasons[scene], metrics[scene] = self._episode_end(scene)
            infos.update(termination_reason=reasons, _termination_reason=done.copy())
            infos.update(episode_metrics=metrics, _episode_metrics=done.copy())
        return infos

    def _episode_end(self, scene: int) -> tuple[Any, Any]:
        """(termination reason, episode metrics) of a scene whose episode ended, as the single env reports them."""
        task = self.task.store_scene(scene)
        book = self._books[scene]
        book.returns[:] = self._returns[scene]
        book.lengths[:] = self._lengths[scene]
        book.reasons = [_REASONS[code - 1] if code else None for code in self._reasons[scene].tolist()]
        if not self.joint:
            return book.reasons[0], book.metrics(task, 0)
        reasons = dict(zip(self._agent_names, book.reasons, strict=True))
        return reasons, book.all_metrics(task)

    def _trace(
        self, rewards: NDArray[np.float64], active: NDArray[np.bool_], stepping: NDArray[np.bool_]
    ) -> NDArray[np.object_]:
        """(B,) the trace of every scene that stepped: the single env's row, or the list of the acting agents' rows."""
        values = self.task.trace_values().tolist()
        rewards_list, steps, times = rewards.tolist(), self.task.step_index.tolist(), self.task.time_s.tolist()
        keys = MaritimeTask._TRACE_KEYS
        traces = np.full(self.num_envs, None, dtype=object)
        for scene in np.flatnonzero(stepping).tolist():
            rows = [
                {**dict(zip(keys, (steps[scene], times[scene], name, *row), strict=False)), "reward": reward}
                for name, row, reward, acting in zip(
                    self._agent_names, values[scene], rewards_list[scene], active[scene].tolist(), strict=True
                )
                if acting
            ]
            traces[scene] = rows if self.joint else rows[0]
        return traces


def _sum_of_active(rewards: NDArray[np.float64], active: NDArray[np.bool_]) -> NDArray[np.float64]:
    """(B,) per row the sum of the active agents' rewards, added as ``rewards[active].sum()`` adds them.

    numpy adds fewer than 8 terms one after the other from 0.0 (its pairwise summation starts at 8), so with fewer
    than 8 agents the columns are added in turn, an inactive one as 0.0 (which changes no partial sum: one that
    starts at +0.0 is never -0.0); with more, each row is summed over exactly its active entries.
    """
    if rewards.shape[1] < 8:
        total = np.zeros(len(rewards))
        for column, acting in zip(rewards.T, active.T, strict=True):
            total += np.where(acting, column, 0.0)
        return total
    counts = active.sum(axis=1)
    packed = np.take_along_axis(rewards, np.argsort(~active, axis=1, kind="stable"), axis=1)  # active ones first
    total = np.zeros(len(rewards))
    for count in np.unique(counts).tolist():
        rows = counts == count
        total[rows] = packed[rows, :count].sum(axis=1)
    return total
