"""The maritime navigation task: several vessels on preset paths, COLREGs-aware collision avoidance.

Every vessel of a scene (controlled by the policy or scripted) shares one 3-DOF state array and one RK4
integrator (:class:`~eadrl.envs.maritime.dynamics.FleetDynamics`), each with its own model: the supply vessel
scaled to the vessel's length and beam (:meth:`~eadrl.envs.maritime.vessel.VesselModel.scaled`, e.g. from AIS).
The policy acts at the guidance level, as the EADRL paper's decision network does through a tracking controller:
its normalised action (a heading change and a speed change) offsets the LOS course and the cruise speed, and the
heading/speed autopilot carries it out.

Action (our choice; the paper does not publish its mapping): ``a[0]`` in [-1, 1] sets the heading reference to
the LOS course plus ``a[0]**3 * max_heading_offset_deg`` (positive = to starboard; ``heading_action_map="linear"``
drops the cube); ``a[1]`` sets the speed reference to the cruise speed plus ``a[1] * max_speed_change_m_s``. A
zero action is plain LOS path following, which makes LOS the natural no-avoidance baseline. The cube gives the
actor a wide flat region around "follow the path" (|a[0]| < 0.3 offsets the course by under 1.7 deg) while still
reaching the full offset: with the linear map half of TD3's no-threat steps had saturated heading actions and
the bundled model's heading swung by 25 deg; the cube alone took TD3 from success 0.62 to 0.85 (issue 9).
The classic manoeuvres (:attr:`MaritimeTask.manoeuvres`, EADRL's classic actions) are actions of this map: hold
course (the zero action), 10, 20 and 35 deg to starboard and 20 deg to port of the LOS course at cruise speed, slow
down and stop on the LOS course (``a[1]`` = -0.5 and -1: the cruise speed less half and all of
``max_speed_change_m_s``).

Reward, term by term (unweighted values; weights in ``config.reward_weights``, sum = the step reward):

* ``progress``: distance made good along the path in the step over the distance at planned speed, about +1 per
  step on the path at planned speed. It telescopes, so an episode's total is the path covered, whatever the
  speed: going fast earns nothing by itself.
* ``path_keeping``: ``-(1 - exp(-|y_e| / L))`` for cross-track error ``y_e`` and ship length ``L``: 0 on the path,
  towards -1 far from it. A penalty only; no per-step bonus for sitting on the path.
* ``speed_keeping``: ``-((U - U_plan) / U_plan)**2`` (U over ground), symmetric around the planned (cruise)
  speed: a moderate slow-down to give way (Rule 8(e)) costs little, running at full speed the whole way costs
  more than the safety it buys in encounters timed for the planned speed.
* ``collision_risk``: ``-max CR`` (Chun et al. 2021 index) over targets that are *closing* (TCPA > 0) with a
  DCPA inside the ship domain; a target that will pass clear, or has passed, costs nothing.
* ``colregs``: the COLREGs monitor's penalty for the vessel's latched roles (give-way that fails to act or turns
  to port, stand-on that manoeuvres without need); the latched roles are in the observation (``give_way`` /
  ``stand_on`` of every target slot), so the policy sees what it is charged for.
* ``arrival``: 1 on arrival (crossing the line abeam of the final way-point within the arrival gate).
* ``collision``: -1 on collision or grounding.
* ``navigation_failure``: -1 on a missed destination (crossing that line outside the gate) or on leaving the
  path (beyond ``off_path_lengths`` and still moving away while no give-way duty is latched).
* ``control_smoothness``: ``-|a_t - a_{t-1}|^2 / 8``, in [-1, 0].
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.common.config import EnvConfig, setting
from eadrl.envs.common.features import BehaviourPartition, ClassicManoeuvres, Feature, FeatureBins, ObservationLayout
from eadrl.envs.common.geometry import rectangles_overlap
from eadrl.envs.common.task import NavigationTask
from eadrl.envs.maritime.autopilot import SUPPLY_VESSEL_GAINS, AutopilotGains, HeadingSpeedAutopilot, default_gains
from eadrl.envs.maritime.colregs import (
    ROLE_FLAGS,
    ROLE_TABLE,
    ColregsMonitor,
    ColregsThresholds,
    Encounter,
    Role,
    classify_encounters_of,
    sense_compiled,
    sense_operands,
)
from eadrl.envs.maritime.compiled import KERNELS, step_terms, trace_values, use_compiled
from eadrl.envs.maritime.compiled import observe as observe_compiled
from eadrl.envs.maritime.drift import Drift
from eadrl.envs.maritime.dynamics import FleetDynamics
from eadrl.envs.maritime.generator import ENCOUNTER_KINDS, EncounterGenerator, GeneratorConfig
from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.guidance import PathErrors, WaypointPaths
from eadrl.envs.maritime.imazu import IMAZU_CASE_IDS, imazu_scenario
from eadrl.envs.maritime.risk import (
    domain_coefficients,
    pairwise_risk_of,
    vessel_arrays,
)
from eadrl.envs.maritime.scenario import Scenario
from eadrl.envs.maritime.vessel import SUPPLY_VESSEL

DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    "path_keeping": 0.3,
    "progress": 1.0,
    "speed_keeping": 5.0,
    "collision_risk": 1.0,
    "colregs": 0.5,
    "arrival": 20.0,
    "collision": 50.0,
    "navigation_failure": 20.0,
    "control_smoothness": 0.1,
}
_Settings = TypeVar("_Settings")
#: column of each reward term in :meth:`MaritimeTask.reward_terms`
TERM = {name: column for column, name in enumerate(DEFAULT_REWARD_WEIGHTS)}
#: the columns of the terms the compiled kernel computes (:func:`eadrl.envs.maritime.compiled.step_terms`)
STEP_TERM_COLUMNS = np.array(
    [TERM[name] for name in ("path_keeping", "progress", "speed_keeping", "collision_risk", "colregs", "control_smoothness")],
    dtype=np.intp,
)
#: features of one target slot of the observation, in order
TARGET_FEATURES: tuple[str, ...] = (
    "present", "clearance_m", "relative_bearing_rad", "relative_course_rad", "speed_m_s", "dcpa_m", "tcpa_s",
    "collision_risk", "give_way", "stand_on",
)  # fmt: skip
#: column of each feature inside a target slot
SLOT = {name: column for column, name in enumerate(TARGET_FEATURES)}

#: gives-way roles, used in the observation and the off-path rule
_GIVE_WAY, _STAND_ON = int(Role.GIVE_WAY), int(Role.STAND_ON)
#: course of a COLREGs-compliant scripted vessel while it gives way, from its path tangent (our choice: a turn
#: clearly apparent to the other vessel, Rule 8, and large enough to pass astern in the generated crossings)
SCRIPTED_GIVE_WAY_TURN_RAD = np.deg2rad(35.0)
#: the course changes among the classic manoeuvres: offset from the LOS course at cruise speed, positive to
#: starboard [deg] (turns of about 10, 20 and 35 deg to starboard, Rules 8 and 14-16, and one to port)
CLASSIC_TURNS_DEG: dict[str, float] = {"starboard_10": 10.0, "starboard_20": 20.0, "starboard_35": 35.0, "port_20": -20.0}
#: ``a[1]`` of the classic ``slow_down`` and ``stop`` on the LOS course: half and all of the action's speed range
CLASSIC_SLOW_DOWN_ACTION, CLASSIC_STOP_ACTION = -0.5, -1.0
#: observation of an empty target slot: not present, far (scaled by the observation range), no risk, CPA in the past
_ABSENT_TARGET = np.zeros(len(TARGET_FEATURES))
_ABSENT_TARGET[[SLOT["clearance_m"], SLOT["dcpa_m"]]] = 1.0  # times the observation range (set per task)
_ABSENT_TARGET[SLOT["tcpa_s"]] = -600.0
#: own-ship features at the head of an observation (the target slots follow)
_N_OWN_FEATURES = 12


@dataclass(frozen=True)
class MaritimeConfig(EnvConfig):
    """Settings of the maritime task (every vessel is :data:`~eadrl.envs.maritime.vessel.SUPPLY_VESSEL` scaled to
    its length and beam)."""

    scenario: str = setting(
        "generator",
        "where episodes come from: 'generator' (seeded encounters), 'imazu' (a random Imazu case per episode), "
        "'imazu-<n>' (Imazu case n, 1-22)",
    )
    encounter_kinds: str = setting("all", "comma-separated generator kinds to draw from, or 'all'")
    generator: dict[str, Any] = setting(
        {},
        "settings of the encounter generator over its defaults (GeneratorConfig fields, e.g. adverse_probability: "
        "the share of generated episodes that are adverse encounters, 0.25)",
    )
    controlled: str = setting("first", "'first': vessel 0 is controlled, the rest scripted; 'all': every vessel")
    n_vessels: int = setting(0, "vessels per generated scene ('multi' kind); 0 lets the generator choose 2-5", "1", 0, 50)
    decision_interval_s: float = setting(5.0, "simulated time between two actions", "s", 0.5, 120.0)
    integration_step_s: float = setting(
        1.0, "RK4 step of the vessel dynamics (divides the decision interval)", "s", 0.05, 10.0
    )
    max_heading_offset_deg: float = setting(
        60.0,
        "heading offset from the LOS course at |a[0]| = 1; a held offset settles at a cross-track error of "
        "lookahead * tan(offset) (4.3 L at the defaults)",
        "deg",
        1.0,
        89.0,
    )
    heading_action_map: str = setting("cubic", "a[0] to heading offset: 'cubic' (offset ~ a[0]**3) or 'linear'")
    max_speed_change_m_s: float = setting(2.5, "speed change from cruise at |a[1]| = 1", "m/s", 0.0, 6.0)
    min_speed_m_s: float = setting(1.0, "lowest speed reference", "m/s", 0.0, 5.0)
    lookahead_lengths: float = setting(2.5, "LOS look-ahead distance in ship lengths", "L", 0.5, 20.0)
    switch_radius_m: float = setting(200.0, "waypoint switching radius", "m", 1.0, 2000.0)
    arrival_gate_lengths: float = setting(
        3.0,
        "half-width of the arrival gate: crossing the line abeam of the final waypoint within this cross-track "
        "error is arrival, outside it a missed destination",
        "L",
        0.1,
        100.0,
    )
    off_path_lengths: float = setting(
        4.0,
        "cross-track error beyond which moving further away ends the episode (off_path), unless the vessel gives "
        "way or a target is closing inside her domain",
        "L",
        0.5,
        1000.0,
    )
    off_path_grace_s: float = setting(
        30.0, "how long a vessel may keep moving away beyond the off-path limit before the episode ends", "s", 0.0, 3600.0
    )
    give_way_risk_threshold: float = setting(
        0.2, "collision-risk index above which a compliant scripted vessel starts its give-way turn", "1", 0.0, 1.0
    )
    time_budget_factor: float = setting(1.0, "episode budget as a multiple of the scenario duration", "1", 0.1, 10.0)
    n_observed_targets: int = setting(3, "targets in the observation, sorted by collision risk (K)", "1", 1, 20)
    risk_distance_m: float = setting(3704.0, "distance scale d_R of the collision-risk index (2 NM)", "m", 100.0, 20000.0)
    observation_range_m: float = setting(
        6000.0, "clearance / DCPA range mapped to the top of the observation", "m", 500.0, 50000.0
    )
    reward_weights: dict[str, float] = setting(DEFAULT_REWARD_WEIGHTS, "weight per named reward term")
    autopilot: dict[str, Any] = setting(
        {},
        "heading/speed autopilot gains of the 82.45 m supply vessel over its defaults (AutopilotGains fields), "
        "Froude-scaled to every vessel",
    )
    drift: dict[str, Any] = setting(
        {},
        "water current and wind drift, off by default (Drift keyword arguments: current_knots, "
        "current_direction_deg (setting towards), or current_table rows (time_s, knots, direction_deg); "
        "wind_knots, wind_from_deg, leeway_fraction)",
    )
    colregs: dict[str, Any] = setting(
        {},
        "settings of the COLREGs monitor over its defaults (ColregsMonitor keyword arguments, e.g. "
        "early_action_tcpa_s; 'thresholds': a mapping of ColregsThresholds fields)",
    )
    kernels: str = setting(
        "numpy",
        "how the sea step is computed: 'numpy' (the recorded reference) or 'numba' (compiled kernels for the "
        "dynamics, guidance, sensing, COLREGs monitor, reward terms, observation and trace; the fast extra; agree "
        "with numpy up to rounding; numpy with a warning without numba)",
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.controlled not in ("first", "all"):
            raise ValueError(f"MaritimeConfig.controlled: expected 'first' or 'all', got {self.controlled!r}")
        if self.heading_action_map not in ("cubic", "linear"):
            raise ValueError(
                f"MaritimeConfig.heading_action_map: expected 'cubic' or 'linear', got {self.heading_action_map!r}"
            )
        if self.kernels not in KERNELS:
            raise ValueError(f"MaritimeConfig.kernels: expected one of {KERNELS}, got {self.kernels!r}")
        self.generator_config()  # validates the generator settings
        ColregsMonitor(2, **self.colregs_settings())  # validates the monitor settings
        self.autopilot_gains()
        self.drift_model()
        steps = self.decision_interval_s / self.integration_step_s
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(
                f"MaritimeConfig: decision_interval_s ({self.decision_interval_s}) must be a multiple of "
                f"integration_step_s ({self.integration_step_s})"
            )
        scenario_cases(self.scenario)  # validates the name
        self.kinds()  # validates the kinds

    def generator_config(self) -> GeneratorConfig:
        """The encounter generator's settings (``generator`` over the GeneratorConfig defaults)."""
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in self.generator.items()}  # YAML lists
        return _dataclass_from(GeneratorConfig, GeneratorConfig(), values, "generator")

    def autopilot_gains(self) -> AutopilotGains:
        """Autopilot gains of the supply vessel: ``autopilot`` over :data:`SUPPLY_VESSEL_GAINS`."""
        return _dataclass_from(AutopilotGains, SUPPLY_VESSEL_GAINS, self.autopilot, "autopilot")

    def drift_model(self) -> Drift | None:
        """The current and wind of ``drift``, or None when it is empty."""
        return _dataclass_from(Drift, Drift(), self.drift, "drift") if self.drift else None

    def colregs_settings(self) -> dict[str, Any]:
        """Keyword arguments of :class:`ColregsMonitor` from ``colregs`` (``thresholds`` as a ColregsThresholds)."""
        accepted = set(inspect.signature(ColregsMonitor).parameters) - {"n_vessels", "compiled"}  # compiled: kernels
        unknown = sorted(set(self.colregs) - accepted)
        if unknown:
            raise ValueError(f"MaritimeConfig.colregs: unknown setting(s) {unknown}; valid: {', '.join(sorted(accepted))}")
        settings = dict(self.colregs)
        if "thresholds" in settings:
            thresholds = settings["thresholds"]
            if not isinstance(thresholds, Mapping):
                raise ValueError(f"MaritimeConfig.colregs['thresholds']: expected a mapping, got {thresholds!r}")
            settings["thresholds"] = _dataclass_from(ColregsThresholds, ColregsThresholds(), thresholds, "colregs.thresholds")
        return settings

    def kinds(self) -> tuple[str, ...]:
        """The generator's encounter kinds this config draws from."""
        if self.encounter_kinds == "all":
            return ENCOUNTER_KINDS
        kinds = tuple(k.strip() for k in self.encounter_kinds.split(",") if k.strip())
        unknown = [k for k in kinds if k not in ENCOUNTER_KINDS]
        if unknown or not kinds:
            raise ValueError(f"MaritimeConfig.encounter_kinds: unknown kind(s) {unknown}; valid: {', '.join(ENCOUNTER_KINDS)}")
        return kinds


def _dataclass_from(kind: type[_Settings], base: _Settings, changes: Mapping[str, Any], name: str) -> _Settings:
    """``base`` with ``changes`` applied, an unknown field or a bad value named in one clear error."""
    fields = {f.name for f in dataclasses.fields(kind) if f.init}  # type: ignore[arg-type]
    unknown = sorted(set(changes) - fields)
    if unknown:
        raise ValueError(f"MaritimeConfig.{name}: unknown setting(s) {unknown}; valid: {', '.join(sorted(fields))}")
    try:
        return dataclasses.replace(base, **changes)  # type: ignore[type-var]
    except (TypeError, ValueError) as error:
        raise ValueError(f"MaritimeConfig.{name}: {error}") from None


def scenario_cases(scenario: str) -> tuple[int, ...]:
    """Imazu case numbers named by a ``scenario`` setting (empty for the generator)."""
    if scenario == "generator":
        return ()
    if scenario == "imazu":
        return IMAZU_CASE_IDS
    if scenario.startswith("imazu-"):
        number = scenario.removeprefix("imazu-")
        if number.isdigit() and int(number) in IMAZU_CASE_IDS:
            return (int(number),)
    raise ValueError(f"MaritimeConfig.scenario: expected 'generator', 'imazu' or 'imazu-1'..'imazu-22', got {scenario!r}")


class MaritimeTask(NavigationTask):
    """Vessels following preset paths among each other, with COLREGs-aware collision avoidance.

    Vessels are *controlled* (by the policy), *scripted* (LOS on their path, a starboard give-way turn when
    COLREGs-compliant, timed manoeuvres) or *replayed* (placed on their recorded track, e.g. AIS, at every
    decision time; outside the track's time span they are not in the scene).

    Termination (as the EADRL paper states it, made concrete): collision or grounding; departing from the preset
    path (beyond ``off_path_lengths`` ship lengths and still moving away for ``off_path_grace_s``) while the vessel
    has no give-way duty latched and no target closing inside her domain (a stand-on vessel keeps her course, Rule
    17(a), unless collision is near, 17(b)); arriving at the destination (crossing the line abeam of the
    final way-point within ``arrival_gate_lengths``) or missing it (crossing that line outside the gate: LOS would
    otherwise steer on along the extended last leg for ever); end of the exploration budget (timeout, a truncation).
    """

    config_class: ClassVar[type[EnvConfig]] = MaritimeConfig
    config: MaritimeConfig
    termination_reasons: ClassVar[tuple[str, ...]] = (
        "collision", "grounding", "off_path", "arrived", "missed_destination", "timeout",
    )  # fmt: skip
    reward_term_names: ClassVar[tuple[str, ...]] = tuple(DEFAULT_REWARD_WEIGHTS)

    def __init__(self, config: MaritimeConfig | Mapping[str, Any] | None = None, scenario: Scenario | None = None) -> None:
        super().__init__(config)
        cfg = self.config
        self.model = SUPPLY_VESSEL
        #: whether the step runs the compiled kernels (``config.kernels`` "numba", numba installed)
        self.compiled = use_compiled(cfg.kernels)
        self.generator = EncounterGenerator(cfg.generator_config(), compiled=self.compiled)
        # Built once from the (frozen) config, used at every reset.
        self._autopilot_gains, self._drift = cfg.autopilot_gains(), cfg.drift_model()
        self._colregs_settings = cfg.colregs_settings()
        self._dynamics: FleetDynamics | None = None  # the last episode's, reused for the same vessel models
        #: the encounter sectors of the classification (``colregs.thresholds``), as the monitor's
        self.colregs_thresholds: ColregsThresholds = self._colregs_settings.get("thresholds", ColregsThresholds())
        self.fixed_scenario = scenario
        self._cases = scenario_cases(cfg.scenario)
        self._n_controlled = self._count_controlled()
        self.action_features = (
            Feature(
                "heading_offset", "deg", -cfg.max_heading_offset_deg, cfg.max_heading_offset_deg, "offset from the LOS course"
            ),
            Feature(
                "speed_change", "m/s", -cfg.max_speed_change_m_s, cfg.max_speed_change_m_s, "change from the cruise speed"
            ),
        )
        self._cubic_heading_map = cfg.heading_action_map == "cubic"
        self._max_heading_offset_rad = np.deg2rad(cfg.max_heading_offset_deg)
        self.layout = self._build_layout()
        self.partition = self._build_partition()
        self._manoeuvres = self._build_manoeuvres()
        far = cfg.observation_range_m
        self._absent_scale = np.ones(len(TARGET_FEATURES))
        self._absent_scale[[SLOT["clearance_m"], SLOT["dcpa_m"]]] = far
        self._absent_target = _ABSENT_TARGET * self._absent_scale
        self.scenario: Scenario | None = None
        if scenario is not None:
            self._agent_names = tuple(scenario.vessels[i].name for i in scenario.controlled_indices)
        else:
            self._agent_names = tuple(f"vessel_{i}" for i in range(self._n_controlled))

    # ------------------------------------------------------------------ declaration
    def _count_controlled(self) -> int:
        cfg = self.config
        if self.fixed_scenario is not None:
            return len(self.fixed_scenario.controlled_indices)
        if cfg.controlled == "first":
            return 1
        if self._cases:
            counts = {len(imazu_scenario(c).vessels) for c in self._cases}
            if len(counts) != 1:
                raise ValueError(
                    "MaritimeConfig: controlled='all' over Imazu cases with different vessel counts; pick one case (imazu-<n>)"
                )
            return counts.pop()
        if cfg.n_vessels < 2:
            raise ValueError("MaritimeConfig: controlled='all' with the generator needs n_vessels >= 2")
        return cfg.n_vessels

    def _build_layout(self) -> ObservationLayout:
        cfg, length = self.config, self.model.length_m
        far, off_path = cfg.observation_range_m, cfg.off_path_lengths * length
        rudder_deg = float(np.rad2deg(self.model.max_rudder_rad))
        features = [
            Feature("surge_m_s", "m/s", 0.0, self.model.max_speed_m_s * 1.5, "surge speed"),
            Feature("sway_m_s", "m/s", -2.0, 2.0, "sway speed"),
            Feature("yaw_rate_deg_s", "deg/s", -2.0, 2.0, "yaw rate"),
            Feature("speed_error_m_s", "m/s", -5.0, 5.0, "speed over ground minus cruise speed"),
            Feature("cross_track_m", "m", -off_path, off_path, "cross-track error, positive to starboard"),
            Feature("along_track_angle_error_rad", "rad", -np.pi, np.pi, "heading minus path tangent"),
            Feature("los_heading_error_rad", "rad", -np.pi, np.pi, "LOS course minus heading"),
            Feature("distance_to_goal_m", "m", 0.0, 20000.0, "remaining along-path distance"),
            Feature("land_distance_m", "m", 0.0, far, "distance to the nearest land (range cap without land)"),
            Feature("rudder_deg", "deg", -rudder_deg, rudder_deg, "rudder angle, positive turns to starboard"),
            Feature("previous_heading_action", "1", -1.0, 1.0, "a[0] of the previous step"),
            Feature("previous_speed_action", "1", -1.0, 1.0, "a[1] of the previous step"),
        ]
        slot = (
            Feature("present", "1", 0.0, 1.0, "1 if a target fills this slot"),
            Feature("clearance_m", "m", -5.0 * length, far, "distance minus own ship-domain radius"),
            Feature("relative_bearing_rad", "rad", -np.pi, np.pi, "bearing from the bow, positive to starboard"),
            Feature("relative_course_rad", "rad", -np.pi, np.pi, "target heading minus own heading"),
            Feature("speed_m_s", "m/s", 0.0, self.model.max_speed_m_s * 1.5, "target speed over ground"),
            Feature("dcpa_m", "m", 0.0, far, "distance at closest point of approach"),
            Feature("tcpa_s", "s", -600.0, 1800.0, "time to closest point of approach"),
            Feature("collision_risk", "1", 0.0, 1.0, "collision-risk index (Chun et al. 2021)"),
            Feature("give_way", "1", 0.0, 1.0, "1 while a give-way duty toward this target is latched"),
            Feature("stand_on", "1", 0.0, 1.0, "1 while a stand-on duty toward this target is latched"),
        )
        assert tuple(f.name for f in slot) == TARGET_FEATURES and len(features) == _N_OWN_FEATURES
        for k in range(cfg.n_observed_targets):
            features += [dataclasses.replace(f, name=f"target{k}_{f.name}") for f in slot]
        return ObservationLayout(features)

    def _build_partition(self) -> BehaviourPartition:
        """COLREGs bearing sectors, distance bands around the ship domain and cross-track bands (riskiest target)."""
        length = self.model.length_m
        deg = np.pi / 180.0
        return BehaviourPartition(
            self.layout,
            [
                FeatureBins(
                    "target0_relative_bearing_rad",
                    (-112.5 * deg, -5.0 * deg, 5.0 * deg, 112.5 * deg),
                    ("abaft_port_beam", "port_crossing", "ahead", "starboard_crossing", "abaft_starboard_beam"),
                ),
                FeatureBins(
                    "target0_clearance_m", (0.0, 6.0 * length, 20.0 * length), ("inside_domain", "close", "near", "far")
                ),
                FeatureBins(
                    "cross_track_m",
                    (-2.0 * length, -0.5 * length, 0.5 * length, 2.0 * length),
                    ("far_port", "port", "on_path", "starboard", "far_starboard"),
                ),
            ],
        )

    def _build_manoeuvres(self) -> ClassicManoeuvres:
        """Hold course, the :data:`CLASSIC_TURNS_DEG` (a turn beyond ``max_heading_offset_deg`` clipped to it), slow
        down and stop, through the task's own action map."""
        cfg = self.config
        names, actions = ["hold_course"], [(0.0, 0.0)]
        descriptions = ["the LOS course at cruise speed (plain path following)"]
        for name, offset_deg in CLASSIC_TURNS_DEG.items():
            side = "starboard" if offset_deg > 0 else "port"
            turn_deg = min(abs(offset_deg), cfg.max_heading_offset_deg)
            clipped = f" ({abs(offset_deg):g} deg clipped to max_heading_offset_deg)" if turn_deg < abs(offset_deg) else ""
            names.append(name)
            actions.append((float(self.heading_action(np.deg2rad(offset_deg))), 0.0))
            descriptions.append(f"{turn_deg:g} deg to {side} of the LOS course{clipped} at cruise speed")
        for name, speed_action in (("slow_down", CLASSIC_SLOW_DOWN_ACTION), ("stop", CLASSIC_STOP_ACTION)):
            change = -speed_action * cfg.max_speed_change_m_s
            text = f"the LOS course, speed reference cruise - {change:g} m/s, not below {cfg.min_speed_m_s:g} m/s"
            if name == "stop":
                text += f" (the action's lowest: a standstill only at a cruise speed <= {change:g} m/s and min_speed_m_s 0)"
            names.append(name)
            actions.append((0.0, speed_action))
            descriptions.append(text)
        return ClassicManoeuvres(tuple(names), np.array(actions), tuple(descriptions))

    @property
    def manoeuvres(self) -> ClassicManoeuvres:
        """Hold course, starboard turns of 10, 20 and 35 deg and a 20 deg port turn off the LOS course, slow down, stop."""
        return self._manoeuvres

    def heading_offset_rad(self, heading_action: NDArray[np.float64]) -> NDArray[np.float64]:
        """Heading offset from the LOS course for ``a[0]`` values in [-1, 1] (the action map) [rad]."""
        shaped = heading_action**3 if self._cubic_heading_map else heading_action
        return self._max_heading_offset_rad * shaped

    def heading_action(self, offset_rad: NDArray[np.float64]) -> NDArray[np.float64]:
        """``a[0]`` that offsets the LOS course by ``offset_rad`` (the inverse action map), clipped to [-1, 1]."""
        cfg = self.config
        shaped = np.clip(np.asarray(offset_rad, dtype=np.float64) / np.deg2rad(cfg.max_heading_offset_deg), -1.0, 1.0)
        return np.cbrt(shaped) if cfg.heading_action_map == "cubic" else shaped

    @property
    def n_controlled(self) -> int:
        return self._n_controlled

    @property
    def agent_names(self) -> tuple[str, ...]:
        return self._agent_names

    # ------------------------------------------------------------------ episode
    def _with_roles(self, scenario: Scenario) -> Scenario:
        return scenario.with_roles("all" if self.config.controlled == "all" else "first")

    def _draw_scenario(self, rng: np.random.Generator, options: Mapping[str, Any] | None) -> Scenario:
        """The episode's scenario: a ``scenario`` reset option or the fixed scenario (roles as given), else an
        Imazu case or a generated encounter (roles set by ``config.controlled``)."""
        if options and "scenario" in options:
            scenario = options["scenario"]
            if not isinstance(scenario, Scenario):
                raise ValueError(f"reset option 'scenario' must be a Scenario, got {type(scenario).__name__}")
        elif self.fixed_scenario is not None:
            scenario = self.fixed_scenario
        elif self._cases:
            scenario = self._with_roles(imazu_scenario(int(rng.choice(self._cases))))
        else:
            cfg = self.config
            scenario = self._with_roles(self.generator.sample(rng, kinds=cfg.kinds(), n_vessels=cfg.n_vessels or None))
        if len(scenario.controlled_indices) != self._n_controlled:
            raise ValueError(
                f"scenario {scenario.name!r} has {len(scenario.controlled_indices)} controlled vessels, "
                f"this env drives {self._n_controlled}"
            )
        return scenario

    def reset(self, rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> None:
        cfg, model = self.config, self.model
        self.scenario = scenario = self._draw_scenario(rng, options)
        vessels = scenario.vessels
        n = len(vessels)
        self.n_vessels = n
        self.controlled = np.array(scenario.controlled_indices, dtype=np.intp)
        self._agent_rows = np.arange(len(self.controlled))
        self.is_controlled = np.zeros(n, dtype=bool)
        self.is_controlled[self.controlled] = True
        self.length_m = np.array([v.length_m or model.length_m for v in vessels])
        self.beam_m = np.array([v.beam_m or model.beam_m for v in vessels])
        self.cruise_m_s = np.array([v.speed_m_s for v in vessels])
        self.compliant = np.array([v.colregs_compliant for v in vessels])
        self._pairs = np.column_stack(np.triu_indices(n, 1))
        # Centre distance below which two hulls may touch (half the sum of lengths): the broad phase.
        self._touch_distance_m = 0.5 * (self.length_m[self._pairs[:, 0]] + self.length_m[self._pairs[:, 1]])
        self.paths = WaypointPaths(
            [v.waypoints_m for v in vessels], cfg.lookahead_lengths * self.length_m, cfg.switch_radius_m, self.compiled
        )
        self.paths.reset()
        start = np.array([v.waypoints_m[0] for v in vessels])
        heading0 = np.array([np.arctan2(*(v.waypoints_m[1] - v.waypoints_m[0])[::-1]) for v in vessels])
        state = np.zeros((n, 6))
        state[:, 0:2], state[:, 2], state[:, 3] = start, heading0, self.cruise_m_s
        self.budget_s = scenario.duration_s * cfg.time_budget_factor
        if options and "start_perturbation" in options:
            self._perturb_start(state, options["start_perturbation"])
            heading0 = state[:, 2].copy()
        self._prepare_replay(state)
        models = tuple(model.scaled(*size) for size in zip(self.length_m, self.beam_m, strict=True))
        self._top_speed_m_s = np.array([m.top_speed_m_s for m in models])
        # The same models (compared by identity) give the same dynamics: the last episode's are reset and reused.
        if self._dynamics is None or self._dynamics.models != models:
            gains = self._autopilot_gains
            self._dynamics = FleetDynamics(
                models,
                cfg.integration_step_s,
                autopilot=HeadingSpeedAutopilot(models, [default_gains(m, gains) for m in models]),
                drift=self._drift,
                compiled=self.compiled,
            )
        self.dynamics = self._dynamics
        self.dynamics.reset(state)
        self.land = scenario.land
        # Without land the land distance is the range cap at every step (the observation copies it).
        self.land_distance_m = np.full(n, cfg.observation_range_m)
        self._domain = domain_coefficients(self.length_m, self.beam_m)
        if self.compiled:
            self._sense_operands = sense_operands(self._domain, cfg.risk_distance_m, self.colregs_thresholds)
        self.colregs = ColregsMonitor(n, **self._colregs_settings, compiled=self.compiled)
        self.colregs.reset(heading0, self.cruise_m_s)
        self.alive = np.ones(n, dtype=bool)  # vessels in the scene
        if self.replayed.size:
            self.alive[self.replayed] = self._replay_inside[0]
        self.held_course_rad = np.full(n, np.nan)  # course held after a scripted manoeuvre (NaN: follow the path)
        self.evading = np.zeros(n, dtype=bool)  # scripted vessels carrying out a give-way turn
        self.speed_target_m_s = self.cruise_m_s.copy()
        self._scripted = np.flatnonzero([v.role == "scripted" for v in vessels])
        # (time, vessel, manoeuvre) of scripted manoeuvres still to come, in time order
        self._pending_manoeuvres = sorted(
            ((m.time_s, int(i), m) for i in self._scripted for m in vessels[i].manoeuvres), key=lambda item: item[:2]
        )
        self.time_s = 0.0
        self.step_index = 0
        n_agents = len(self.controlled)
        self.last_action = np.zeros((n_agents, 2))
        self.prev_action = np.zeros((n_agents, 2))
        self.finished = np.zeros(n_agents, dtype=bool)
        self._outcomes: list[str | None] = [None] * n_agents
        self.final_reason: list[str | None] = [None] * n_agents
        self._terms = np.zeros((n_agents, len(self.reward_term_names)))
        self.min_distance_m = np.full(n_agents, np.inf)
        self.sum_abs_cross_track_m = np.zeros(n_agents)
        self.path_length_m = np.zeros(n_agents)
        self.nominal_length_m = np.array(
            [np.linalg.norm(np.diff(vessels[i].waypoints_m, axis=0), axis=1).sum() for i in self.controlled]
        )
        self._last_position_m = start[self.controlled].copy()
        self._sense()
        # Latch the encounters that exist at the start, so the first observation shows the roles (no penalty yet).
        self.colregs.update(self.encounters, self.risk, heading0, self.cruise_m_s, 0.0, self.errors.path_angle_rad)
        self._abs_cross_track_m = np.abs(self.errors.cross_track_m[self.controlled])
        # Constant over the episode: per controlled vessel, and the flat (i, j) indices of the hull pairs.
        ctrl = self.controlled
        self._ctrl_length_m = self.length_m[ctrl]
        self._ctrl_cruise_m_s = self.cruise_m_s[ctrl]
        self._ctrl_top_speed_m_s = self._top_speed_m_s[ctrl]
        self._arrival_gate_m = cfg.arrival_gate_lengths * self._ctrl_length_m
        self._off_path_limit_m = cfg.off_path_lengths * self._ctrl_length_m
        self._planned_step_m = self._ctrl_cruise_m_s * cfg.decision_interval_s
        self._pair_flat = self._pairs[:, 0] * n + self._pairs[:, 1]
        self._not_agent = np.ones((n_agents, n), dtype=bool)  # a vessel is never its own target
        self._not_agent[self._agent_rows, ctrl] = False
        self._ctrl_rows = ctrl[:, None]
        self._ctrl_flat = ctrl * n
        self._all_controlled = bool(np.array_equal(ctrl, np.arange(n)))
        self._departing_s = np.zeros(n_agents)  # how long each vessel has been moving away beyond the limit
        self._exists = np.ones(n, dtype=bool)  # every vessel of the scene (the compiled kernel's padding mask)
        self._goal_dist_prev = self.errors.distance_to_goal_m[self.controlled].copy()

    def _perturb_start(self, state: NDArray[np.float64], perturbation: Any) -> None:
        """Shift the start of the controlled vessels (in place): reset option ``start_perturbation``, a mapping with
        ``position_m`` (n_controlled, 2) north/east offsets [m] and ``heading_rad`` (n_controlled,) offsets [rad]."""
        if not isinstance(perturbation, Mapping) or set(perturbation) - {"position_m", "heading_rad"}:
            raise ValueError("reset option 'start_perturbation' must be a mapping with keys 'position_m' and/or 'heading_rad'")
        n = len(self.controlled)
        for key, shape, column in (("position_m", (n, 2), slice(0, 2)), ("heading_rad", (n,), 2)):
            if key in perturbation:
                offset = np.asarray(perturbation[key], dtype=np.float64)
                if offset.shape != shape or not np.isfinite(offset).all():
                    raise ValueError(
                        f"reset option start_perturbation[{key!r}]: expected finite values of shape {shape}, "
                        f"got {offset.tolist()}"
                    )
                state[self.controlled, column] += offset

    def _prepare_replay(self, state: NDArray[np.float64]) -> None:
        """Sample the recorded tracks of replayed vessels at every decision time of the budget, and put them
        at their first sample in ``state`` (in place)."""
        assert self.scenario is not None
        vessels = self.scenario.vessels
        self.replayed = np.array([i for i, v in enumerate(vessels) if v.role == "replayed"], dtype=np.intp)
        if not self.replayed.size:
            return
        interval = self.config.decision_interval_s
        times = np.arange(int(np.ceil(self.budget_s / interval)) + 1) * interval
        samples = [vessels[i].track.sample(times) for i in self.replayed]
        self._replay_position, self._replay_heading, self._replay_speed, self._replay_inside = (
            np.stack([sample[field] for sample in samples], axis=1) for field in range(4)
        )
        state[self.replayed, 0:2] = self._replay_position[0]
        state[self.replayed, 2] = self._replay_heading[0]
        state[self.replayed, 3:6] = 0.0
        state[self.replayed, 3] = self._replay_speed[0]

    def _place_replayed(self) -> None:
        """Move replayed vessels to their recorded state at the current decision time (out of the scene outside
        their track)."""
        k = min(self.step_index, len(self._replay_inside) - 1)
        self.dynamics.place(self.replayed, self._replay_position[k], self._replay_heading[k], self._replay_speed[k])
        self.alive[self.replayed] = self._replay_inside[k]

    def _sense(self) -> None:
        """Path errors, pairwise risk and COLREGs encounters of the current state (dead vessels masked)."""
        dyn = self.dynamics
        state = dyn.state
        position, heading = state[:, 0:2], state[:, 2]
        self.errors: PathErrors = self.paths.update(position)
        if self.compiled:  # one kernel call: the risk, the encounters and the masks
            self.risk, self.encounters = sense_compiled(state, dyn.velocity_ned_m_s, self.alive, self._sense_operands)
        else:
            self._sense_numpy(position, heading)
        if self.land is not None:
            self.land_distance_m = self.land.distance_m(position, max_distance_m=self.config.observation_range_m)

    def _sense_numpy(self, position: NDArray[np.float64], heading: NDArray[np.float64]) -> None:
        """The pairwise risk and the COLREGs encounters by the numpy kernels (dead vessels masked)."""
        # The validated entry points (pairwise_risk, classify_encounters) check what the task builds right.
        positions_and_velocities = vessel_arrays(position, self.dynamics.velocity_ned_m_s)
        risk = pairwise_risk_of(positions_and_velocities, heading, self._domain, self.config.risk_distance_m)
        everyone = self.alive.all()
        if not everyone:
            dead = ~self.alive
            gone = dead[:, None] | dead[None, :]
            risk = risk._replace(
                distance_m=np.where(gone, np.inf, risk.distance_m),
                collision_risk=np.where(gone, 0.0, risk.collision_risk),
                in_domain=risk.in_domain & ~gone,
            )
        self.risk = risk
        self.encounters = classify_encounters_of(positions_and_velocities, heading, risk, self.colregs_thresholds)
        if not everyone:
            self.encounters[gone] = int(Encounter.NONE)

    def step(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        cfg, dyn = self.config, self.dynamics
        self.prev_action, self.last_action = self.last_action, np.where(active[:, None], actions, 0.0)
        # Guidance-level set-points for every vessel.
        ctrl = self.controlled
        heading_ref = self._script_targets()
        heading_ref[ctrl] = self.errors.los_heading_rad[ctrl] + self.heading_offset_rad(self.last_action[:, 0])
        speed_ref = self.speed_target_m_s.copy()
        # np.clip's values, without its Python wrapper
        speed_ref[ctrl] = np.minimum(
            np.maximum(self._ctrl_cruise_m_s + cfg.max_speed_change_m_s * self.last_action[:, 1], cfg.min_speed_m_s),
            self._ctrl_top_speed_m_s,
        )
        moving = self.alive.copy()
        if not active.all():
            moving[ctrl[~active]] = False
        if self.replayed.size:
            moving[self.replayed] = False
        dyn.advance(wrap_angle_rad(heading_ref), speed_ref, cfg.decision_interval_s, active=moving)
        self.time_s += cfg.decision_interval_s
        self.step_index += 1
        if self.replayed.size:
            self._place_replayed()
        self._sense()
        penalties = self.colregs.update_of(
            self.encounters, self.risk, dyn.state[:, 2], dyn.speed_m_s, self.time_s, self.errors.path_angle_rad
        )
        self._resolve_outcomes(active, penalties)

    def _script_targets(self) -> NDArray[np.float64]:
        """Heading references of scripted vessels: LOS, or the course held after a scripted manoeuvre (adverse
        scenarios), plus a starboard give-way turn while a COLREGs-compliant vessel gives way."""
        assert self.scenario is not None
        if not self._scripted.size:
            return self.errors.los_heading_rad.copy()
        heading = self.dynamics.state[:, 2]
        while self._pending_manoeuvres and self.time_s >= self._pending_manoeuvres[0][0]:
            _, i, manoeuvre = self._pending_manoeuvres.pop(0)
            self.held_course_rad[i] = heading[i] + manoeuvre.heading_change_rad
            if manoeuvre.speed_m_s is not None:
                self.speed_target_m_s[i] = manoeuvre.speed_m_s
        # A compliant give-way vessel turns away from its path by a fixed angle once the risk is real, and keeps
        # doing so until its give-way encounters are released (CPA passed, range opening).
        roles = ROLE_TABLE[self.colregs.latched]
        give_way = roles == _GIVE_WAY
        starts = (give_way & (self.risk.collision_risk > self.config.give_way_risk_threshold)).any(axis=1) & self.compliant
        self.evading = (self.evading | starts) & give_way.any(axis=1)
        course = np.where(np.isnan(self.held_course_rad), self.errors.los_heading_rad, self.held_course_rad)
        evasion = self.errors.path_angle_rad + SCRIPTED_GIVE_WAY_TURN_RAD
        return np.where(self.evading & np.isnan(self.held_course_rad), evasion, course)

    def _collided(self) -> NDArray[np.bool_] | None:
        """Vessels whose hull outlines overlap another's (broad phase on centre distance), None if none."""
        near = self.risk.distance_m.ravel().take(self._pair_flat) < self._touch_distance_m
        if not near.any():
            return None
        state = self.dynamics.state
        position, heading = state[:, 0:2], state[:, 2]
        collided = np.zeros(self.n_vessels, dtype=bool)
        for i, j in self._pairs[near].tolist():  # rare: only hulls within half their summed lengths
            hull_i = (position[i, 0], position[i, 1]), heading[i], self.length_m[i], self.beam_m[i]
            hull_j = (position[j, 0], position[j, 1]), heading[j], self.length_m[j], self.beam_m[j]
            if rectangles_overlap(*hull_i, *hull_j):
                collided[[i, j]] = True
        return collided if collided.any() else None

    def _grounded(self) -> NDArray[np.bool_] | None:
        """Vessels in the scene that are on land, None if none."""
        if self.land is None:
            return None
        grounded = self.land.contains(self.dynamics.state[:, 0:2]) & self.alive
        return grounded if grounded.any() else None

    def _end_episodes(
        self,
        active: NDArray[np.bool_],
        collided: NDArray[np.bool_] | None,
        grounded: NDArray[np.bool_] | None,
        arrived: NDArray[np.bool_],
        missed: NDArray[np.bool_],
        off_path: NDArray[np.bool_],
        timeout: bool,
    ) -> list[str | None]:
        """Each active agent's outcome of the step (first reason that applies, in this order), and the vessels that
        leave the scene: finished controlled vessels and collided or grounded ones."""
        ctrl = self.controlled
        outcomes: list[str | None] = []
        for a, vessel in enumerate(ctrl):
            reason: str | None = None
            if active[a]:
                if collided is not None and collided[vessel]:
                    reason = "collision"
                elif grounded is not None and grounded[vessel]:
                    reason = "grounding"
                elif arrived[a]:
                    reason = "arrived"
                elif missed[a]:
                    reason = "missed_destination"
                elif off_path[a]:
                    reason = "off_path"
                elif timeout:
                    reason = "timeout"
            outcomes.append(reason)
        for a, reason in enumerate(outcomes):
            if reason is not None:
                self.final_reason[a] = reason
        ended = np.array([r is not None for r in outcomes], dtype=bool)
        if collided is not None:
            self.alive &= ~collided
        if grounded is not None:
            self.alive &= ~grounded
        self.alive[ctrl[ended]] = False
        self.finished |= ended
        return outcomes

    def _resolve_outcomes(self, active: NDArray[np.bool_], colregs_penalty: NDArray[np.float64]) -> None:
        cfg = self.config
        ctrl = self.controlled
        risk = self.risk
        interval = cfg.decision_interval_s
        collided, grounded = self._collided(), self._grounded()
        errors = self.errors
        timeout = self.time_s >= self.budget_s - 1e-9
        n_agents = len(ctrl)
        terms = np.zeros((n_agents, len(self.reward_term_names)))
        if self.compiled:
            off_path, may_end = self._step_terms_compiled(active, colregs_penalty, terms)
        else:
            # Leaving the path: beyond the limit and still moving away, while the vessel neither has a give-way
            # duty latched nor a target closing inside her domain (a stand-on vessel's action of Rule 17(b)); once
            # clear she must head back, and may take her time doing so.
            abs_cross = np.abs(errors.cross_track_m[ctrl])
            closing = (risk.tcpa_s[ctrl] > 0.0) & (risk.dcpa_m[ctrl] < risk.domain_radius_m[ctrl])
            giving_way = self.colregs.has_give_way_duty[ctrl, 0]
            departing = abs_cross > np.maximum(self._abs_cross_track_m, self._off_path_limit_m)
            departing &= ~giving_way & ~closing.any(axis=1)
            self._departing_s = np.where(departing, self._departing_s + interval, 0.0)
            off_path = self._departing_s >= cfg.off_path_grace_s
            self._abs_cross_track_m = abs_cross
            may_end = bool((errors.past_final_waypoint[ctrl] | off_path).any())
        if timeout or collided is not None or grounded is not None or may_end:
            past_goal = errors.past_final_waypoint[ctrl]
            inside_gate = np.abs(errors.cross_track_m[ctrl]) <= self._arrival_gate_m
            arrived, missed = past_goal & inside_gate, past_goal & ~inside_gate
            outcomes = self._end_episodes(active, collided, grounded, arrived, missed, off_path, timeout)
            terms[:, TERM["arrival"]] = [r == "arrived" for r in outcomes]
            terms[:, TERM["collision"]] = [-float(r in ("collision", "grounding")) for r in outcomes]
            terms[:, TERM["navigation_failure"]] = [-float(r in ("missed_destination", "off_path")) for r in outcomes]
        else:  # nothing ends: the outcome terms are -0.0, as -float(False) gives
            outcomes = [None] * n_agents
            terms[:, TERM["collision"]] = -0.0
            terms[:, TERM["navigation_failure"]] = -0.0
        self._outcomes = outcomes
        all_active = bool(active.all())
        if not self.compiled:
            self._step_terms(active, colregs_penalty, terms, abs_cross, closing, all_active)
        if not all_active:
            terms[~active] = 0.0
        self._terms = terms

    def _step_terms(
        self,
        active: NDArray[np.bool_],
        colregs_penalty: NDArray[np.float64],
        terms: NDArray[np.float64],
        abs_cross: NDArray[np.float64],
        closing: NDArray[np.bool_],
        all_active: bool,
    ) -> None:
        """The continuous reward terms of the step (unweighted; see the module docstring) into ``terms``, and the
        episode metrics."""
        ctrl, dyn, risk = self.controlled, self.dynamics, self.risk
        goal_dist = self.errors.distance_to_goal_m[ctrl]
        progress = (self._goal_dist_prev - goal_dist) / self._planned_step_m
        self._goal_dist_prev = goal_dist
        speed = dyn.speed_m_s[ctrl]
        cruise = self._ctrl_cruise_m_s
        terms[:, TERM["path_keeping"]] = np.expm1(-abs_cross / self._ctrl_length_m)
        terms[:, TERM["progress"]] = progress
        terms[:, TERM["speed_keeping"]] = -(((speed - cruise) / cruise) ** 2)
        terms[:, TERM["collision_risk"]] = -np.where(closing, risk.collision_risk[ctrl], 0.0).max(axis=1, initial=0.0)
        terms[:, TERM["colregs"]] = -colregs_penalty[ctrl]
        change = self.last_action - self.prev_action
        terms[:, TERM["control_smoothness"]] = -(change * change).sum(axis=1) / 8.0
        # Episode metrics.
        nearest = risk.distance_m[ctrl].min(axis=1, initial=np.inf)
        ctrl_position = dyn.state[ctrl, 0:2]
        travelled = np.hypot(*(ctrl_position - self._last_position_m).T)
        self._last_position_m = ctrl_position
        if all_active:
            self.min_distance_m = np.minimum(self.min_distance_m, nearest)
            self.sum_abs_cross_track_m += abs_cross
            self.path_length_m += travelled
        else:
            self.min_distance_m = np.where(active, np.minimum(self.min_distance_m, nearest), self.min_distance_m)
            self.sum_abs_cross_track_m += np.where(active, abs_cross, 0.0)
            self.path_length_m += np.where(active, travelled, 0.0)

    def _step_terms_compiled(
        self, active: NDArray[np.bool_], colregs_penalty: NDArray[np.float64], terms: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], bool]:
        """The departure test, the continuous terms and the episode metrics by the compiled kernel (the agents' state
        in place).

        :return: the (n_agents,) agents off their path, and whether an agent is past its final way-point or off its
            path (an episode may end)
        """
        dyn, errors, risk = self.dynamics, self.errors, self.risk
        off_path = np.empty((1, len(self.controlled)), dtype=bool)
        vessel_fields = (dyn.state, dyn.speed_m_s, errors.cross_track_m, errors.distance_to_goal_m, colregs_penalty)
        risk_fields = (risk.distance_m, risk.dcpa_m, risk.tcpa_s, risk.domain_radius_m, risk.collision_risk)
        flags = (self._exists, errors.past_final_waypoint, self.colregs.has_give_way_duty[:, 0])
        agent_state = (
            self._abs_cross_track_m, self._departing_s, self._goal_dist_prev, self.min_distance_m,
            self.sum_abs_cross_track_m, self.path_length_m, self._last_position_m,
        )  # fmt: skip
        agent_constants = (self._off_path_limit_m, self._planned_step_m, self._ctrl_length_m, self._ctrl_cruise_m_s)
        may_end = step_terms(
            self.controlled,
            tuple(field[None] for field in vessel_fields),
            tuple(field[None] for field in risk_fields),
            (*(flag[None] for flag in flags), active[None]),
            tuple(array[None] for array in agent_state),
            tuple(array[None] for array in agent_constants),
            (self.last_action[None], self.prev_action[None]),
            (self.config.decision_interval_s, self.config.off_path_grace_s),
            STEP_TERM_COLUMNS,
            terms[None],
            off_path,
        )
        return off_path[0], may_end

    # ------------------------------------------------------------------ outputs
    def outcomes(self) -> list[str | None]:
        return list(self._outcomes)

    def reward_terms(self) -> NDArray[np.float64]:
        return self._terms

    def observe(self) -> NDArray[np.float64]:
        dyn = self.dynamics
        ctrl = self.controlled
        n_agents, n = len(ctrl), self.n_vessels
        if self.compiled:
            errors, risk = self.errors, self.risk
            out = np.empty((1, n_agents, len(self.layout)))
            own_fields = (
                dyn.state, dyn.speed_m_s, dyn.rudder_rad, errors.cross_track_m, errors.path_angle_rad,
                errors.los_heading_rad, errors.distance_to_goal_m, self.land_distance_m,
            )  # fmt: skip
            risk_fields = (
                risk.distance_m, risk.relative_bearing_rad, risk.dcpa_m, risk.tcpa_s, risk.domain_radius_m,
                risk.collision_risk,
            )  # fmt: skip
            observe_compiled(
                (*(field[None] for field in own_fields), self._ctrl_cruise_m_s[None], self.last_action[None]),
                tuple(field[None] for field in risk_fields),
                self.colregs.latched[None],
                ctrl,
                ROLE_FLAGS,
                self._absent_target,
                _N_OWN_FEATURES,
                out,
            )
            return out[0]
        state = dyn.state[ctrl]
        heading = state[:, 2]
        errors = self.errors
        own = np.empty((n_agents, _N_OWN_FEATURES))
        own[:, 0:2] = state[:, 3:5]
        np.rad2deg(state[:, 5], out=own[:, 2])
        np.subtract(dyn.speed_m_s[ctrl], self._ctrl_cruise_m_s, out=own[:, 3])
        own[:, 4] = errors.cross_track_m[ctrl]
        own[:, 5] = wrap_angle_rad(heading - errors.path_angle_rad[ctrl])
        own[:, 6] = wrap_angle_rad(errors.los_heading_rad[ctrl] - heading)
        own[:, 7] = errors.distance_to_goal_m[ctrl]
        own[:, 8] = self.land_distance_m[ctrl]
        np.rad2deg(dyn.rudder_rad[ctrl], out=own[:, 9])
        own[:, 10:12] = self.last_action
        k = self.config.n_observed_targets
        risk = self.risk
        if self._all_controlled:  # the agents' rows are the whole matrices
            cr, distance = risk.collision_risk.copy(), risk.distance_m
        else:
            cr, distance = risk.collision_risk[ctrl], risk.distance_m[ctrl]  # fancy indexing copies
        cr[self._agent_rows, ctrl] = -1.0  # a vessel is never its own target
        cr[distance == np.inf] = -1.0  # vessels that left the scene
        # Targets by decreasing collision risk, ties by distance; absent slots keep the "far, no risk" values.
        order = np.lexsort((distance, -cr), axis=1)[:, :k]
        slots = order.shape[1]
        flat = self._ctrl_flat[:, None] + order  # of (own ship, target) in the (N, N) matrices
        targets = np.empty((n_agents, k, len(TARGET_FEATURES)))
        targets[:] = self._absent_target
        roles = ROLE_TABLE[self.colregs.latched.ravel().take(flat)]  # the duties the COLREGs penalty charges
        filled = targets[:, :slots]
        filled[..., SLOT["present"]] = 1.0
        filled[..., SLOT["clearance_m"]] = risk.distance_m.ravel().take(flat) - risk.domain_radius_m.ravel().take(flat)
        filled[..., SLOT["relative_bearing_rad"]] = risk.relative_bearing_rad.ravel().take(flat)
        filled[..., SLOT["relative_course_rad"]] = wrap_angle_rad(dyn.state[:, 2].take(order) - heading[:, None])
        filled[..., SLOT["speed_m_s"]] = dyn.speed_m_s.take(order)
        filled[..., SLOT["dcpa_m"]] = risk.dcpa_m.ravel().take(flat)
        filled[..., SLOT["tcpa_s"]] = risk.tcpa_s.ravel().take(flat)
        filled[..., SLOT["collision_risk"]] = risk.collision_risk.ravel().take(flat)
        filled[..., SLOT["give_way"]] = roles == _GIVE_WAY
        filled[..., SLOT["stand_on"]] = roles == _STAND_ON
        absent = cr.ravel().take((self._agent_rows * n)[:, None] + order) < 0.0
        if absent.any():
            filled[absent] = self._absent_target
        return np.concatenate((own, targets.reshape(n_agents, -1)), axis=1)

    _TRACE_FIELDS: ClassVar[tuple[str, ...]] = (
        "x_m", "y_m", "heading_rad", "surge_m_s", "sway_m_s", "yaw_rate_rad_s", "speed_m_s", "rudder_rad", "thrust_n",
        "cross_track_m", "along_track_angle_error_rad", "distance_to_goal_m", "min_distance_m", "min_domain_clearance_m",
        "max_collision_risk", "action_heading", "action_speed",
    )  # fmt: skip
    _TRACE_KEYS: ClassVar[tuple[str, ...]] = ("step", "time_s", "agent", *_TRACE_FIELDS)

    def trace_rows(self) -> list[dict[str, float | int | str]]:
        dyn, errors, ctrl, risk = self.dynamics, self.errors, self.controlled, self.risk
        values = np.empty((len(ctrl), len(self._TRACE_FIELDS)))
        if self.compiled:
            own_fields = (
                dyn.state, dyn.speed_m_s, dyn.rudder_rad, dyn.thrust_n, errors.cross_track_m, errors.path_angle_rad,
                errors.distance_to_goal_m,
            )  # fmt: skip
            trace_values(
                own_fields, (risk.distance_m, risk.domain_radius_m, risk.collision_risk), self.last_action, ctrl, values
            )
            return self._rows(values)
        values[:, 0:6] = dyn.state[ctrl]
        values[:, 6] = dyn.speed_m_s[ctrl]
        values[:, 7] = dyn.rudder_rad[ctrl]
        values[:, 8] = dyn.thrust_n[ctrl]
        values[:, 9] = errors.cross_track_m[ctrl]
        values[:, 10] = wrap_angle_rad(values[:, 2] - errors.path_angle_rad[ctrl])
        values[:, 11] = errors.distance_to_goal_m[ctrl]
        distance = risk.distance_m if self._all_controlled else risk.distance_m[ctrl]
        distance.min(axis=1, initial=np.inf, out=values[:, 12])
        (distance - (risk.domain_radius_m if self._all_controlled else risk.domain_radius_m[ctrl])).min(
            axis=1, initial=np.inf, out=values[:, 13]
        )
        (risk.collision_risk if self._all_controlled else risk.collision_risk[ctrl]).max(
            axis=1, initial=0.0, out=values[:, 14]
        )
        values[:, 15:17] = self.last_action
        return self._rows(values)

    def _rows(self, values: NDArray[np.float64]) -> list[dict[str, float | int | str]]:
        """The trace rows of the step from the agents' (A, 17) ``_TRACE_FIELDS`` values (a row's keys and values have
        the same length by construction: no strict zip, whose check costs a third of the row here)."""
        keys, step, time_s = self._TRACE_KEYS, self.step_index, self.time_s
        return [
            dict(zip(keys, (step, time_s, name, *row), strict=False))
            for name, row in zip(self._agent_names, values.tolist(), strict=True)
        ]

    def episode_metrics(self, agent: int) -> dict[str, float | int | str]:
        return self._episode_metrics(agent, self.colregs.summary([self.controlled[agent]]))

    def all_episode_metrics(self) -> list[dict[str, float | int | str]]:
        summaries = self.colregs.summaries()
        return [self._episode_metrics(agent, summaries[vessel]) for agent, vessel in enumerate(self.controlled.tolist())]

    def _episode_metrics(self, agent: int, colregs_summary: dict[str, float]) -> dict[str, float | int | str]:
        """:meth:`episode_metrics` of ``agent`` with its vessel's COLREGs summary."""
        reason = self.final_reason[agent]
        steps = max(self.step_index, 1)
        return {
            "duration_s": self.time_s,
            "success": int(reason == "arrived"),
            "collision": int(reason in ("collision", "grounding")),
            "min_distance_m": float(self.min_distance_m[agent]),
            "mean_abs_cross_track_m": float(self.sum_abs_cross_track_m[agent] / steps),
            "path_length_m": float(self.path_length_m[agent]),
            "trajectory_length_error_m": float(self.path_length_m[agent] - self.nominal_length_m[agent]),
            "scenario": self.scenario.name if self.scenario else "",
            **{f"colregs_{k}": v for k, v in colregs_summary.items()},
        }

    def render_rgb(self) -> NDArray[np.uint8]:
        from eadrl.envs.maritime.render import render_top_view

        return render_top_view(self)
