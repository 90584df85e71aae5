"""The road navigation task: an ego car driven by the policy through SUMO traffic.

SUMO (libsumo, headless) simulates the traffic; the ego is a kinematic bicycle model
(:mod:`eadrl.envs.road.bicycle`) integrated here and pushed into SUMO every step with ``moveToXY`` (exact pose,
off-road included), so SUMO's drivers react to it and SUMO detects its collisions. SUMO's own safety checks and
lane changing are off for the ego (speed mode 32, lane-change mode 0). SUMO's drivers see a car in one lane only
(no sublane model): an ego straddling a lane line is invisible to the traffic of the other lane, which may drive
into it (the task still detects that contact from the footprints).

With ``ego_driver="sumo"`` SUMO's own driver models (Krauss car following, LC2013 lane changing, default speed and
lane-change modes) drive the ego on its route instead and the actions are ignored: after every SUMO step the
bicycle's state is read back from SUMO (pose, speed, acceleration and yaw rate from the changes, the road-wheel
angle of a kinematic bicycle turning at that yaw rate), so observations, traces, metrics and crash detection are
the same as for a policy. An ego that leaves the simulation at its route's end has arrived.

Action (``action_mode="continuous"``): ``a[0]`` in [-1, 1] is the acceleration command as a fraction of full
throttle (``a > 0``, up to ``max_accel_m_s2``) or full braking (``a < 0``, up to ``max_decel_m_s2``); ``a[1]`` the
steering command as a fraction of the steering limit at the current speed (positive to the left; the limit is the
smaller of the mechanical stop and the tyres' lateral-acceleration limit). ``action_mode="meta"``: one of keep,
left, right, faster, slower (highway-env's ``DiscreteMetaAction``), carried out by a lane-centring and
speed-holding controller through the same bicycle model; it follows the route by itself (it changes towards the
lanes the route goes on from, :attr:`~eadrl.envs.road.sensing.Perception.route_lane_change`) and slows for the
bends and turns ahead (:attr:`~eadrl.envs.road.sensing.Perception.advisory_speed_m_s`). ``action_mode="lane"``
(SMARTS's lane-with-continuous-speed action, as a continuous box): ``a[0]`` the acceleration as above; ``a[1]``
beyond +-:data:`LANE_ACTION_THRESHOLD` changes a lane to the left (+) or right, else the ego keeps the centre of its
lane, steered by the same lane-centring law; the route's lane changes are made by themselves as in the meta mode.
``action_mode="follow"``: the lane mode with ``a[0]`` added to car following instead of to nothing: the acceleration
is IDM's (:mod:`eadrl.envs.road.car_following`: behind the lane leader, the car in the ego's path near junctions, and
standing obstacles at a red signal and at the end of a lane the route leaves, at the lower of the target speed, the
limit and the advisory speed) plus ``a[0]`` times full throttle or full braking, so the zero action follows the
traffic in its lane as LOS path following is the sea task's zero action.
The classic manoeuvres (:attr:`RoadTask.manoeuvres`, EADRL's classic actions) keep lane, change left, change right,
speed up and brake are the meta actions in the meta mode and ``a = (0, 0)``, ``(0, +1)``, ``(0, -1)``, ``(+0.5, 0)``,
``(-0.5, 0)`` in the lane mode; the follow mode declares the first three (:data:`FOLLOW_MANOEUVRES`: its car
following already speeds up and brakes, and IDM plus a fixed throttle tailgates and IDM minus a fixed brake stops in
the lane); the continuous mode has none (no fixed steering command changes or keeps a lane).

Observation (:meth:`RoadTask._build_layout`): the ego's motion and route frame (the lateral offset from its lane's
centre is continuous through junctions), the route guidance and advisory speed, the junction and signal ahead, the
six neighbours along the lanes, the nearest cars by distance in the ego's frame (crossing and oncoming traffic
included) and the TTC of the nearest crossing, oncoming and following conflicts (:mod:`eadrl.envs.road.sensing`).

Reward (per decision, weighted by ``reward_weights``): ``progress`` the share of the route driven (the whole route
sums to 1), ``speed`` minus the squared relative deviation of the speed along the route from the target (the
lower of ``target_speed_m_s``, the speed limit and the advisory speed), ``lane_keeping``, ``comfort``, ``jerk``,
``safety_margin`` (TTC of every conflict kind and the headway), ``arrival`` 1 on arrival, ``crash`` -1 on a crash
or leaving the road. With the default weights an arrival is worth about 120, a crash costs 200 whatever was
driven before it, and the per-step penalties of careful driving stay a few points per episode, so returns rank
drivers as a driver would: safe arrivals first, slow or stopped driving lower, any crash far below.

Episodes start from warm traffic: on first use the task runs the traffic for ``warmup_s`` from ``begin_s`` and
saves ``n_warm_states`` SUMO states (cached on disk, keyed by the files and settings); every reset reloads one of
them in place with ``simulation.load`` and a seed drawn from the env's generator (bit-reproducible per seed), runs
a seeded few seconds of traffic, and inserts the ego on the route's first edge with room around it.

Termination: ``crash`` (SUMO reports a collision of the ego, or the footprints overlap), ``off_road``,
``arrived`` (within ``arrival_margin_m`` of the route's end), ``timeout`` (``duration_s``, a truncation).
"""

from __future__ import annotations

import math
import os
import struct
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.features import BehaviourPartition, ClassicManoeuvres, Feature, FeatureBins, ObservationLayout
from eadrl.envs.common.scalars import clamp
from eadrl.envs.common.task import NavigationTask
from eadrl.envs.road.bicycle import BicycleParams, KinematicBicycle
from eadrl.envs.road.car_following import JUNCTION_GUARD_M, IdmParams, follow_acceleration, path_leader, signal_stop_m
from eadrl.envs.road.config import DEFAULT_REWARD_WEIGHTS, META_ACTIONS, RoadConfig
from eadrl.envs.road.conflicts import CROSSING, FOLLOW, KINDS, LEAD, NO_KIND, ONCOMING, KindState
from eadrl.envs.road.crash import OFF_ROAD
from eadrl.envs.road.networks import (
    EGO_VTYPE,
    VTYPE_FILE,
    check_sumo_accepts,
    check_sumo_file,
    ego_route_edges,
    traffic_window_problem,
)
from eadrl.envs.road.route import STEP_M, LaneInfo, RouteGeometry, lane_table
from eadrl.envs.road.scenarios import Scenario, scenario_choices
from eadrl.envs.road.sensing import (
    ADVISORY_DECEL_M_S2,
    ADVISORY_LATERAL_ACCEL_M_S2,
    ADVISORY_REACH_M,
    EGO_ID,
    NEIGHBOUR_SLOTS,
    SENSING_RANGE_M,
    Neighbour,
    Perception,
    Sensor,
)
from eadrl.envs.road.simulation import (
    SUMO_OPTIONS,
    SumoSession,
    cache_root,
    save_warm_states,
    sumo_errors,
    warm_state_paths,
)

EGO_ROUTE_ID = "eadrl_ego_route"
#: nearest cars of the observation
N_NEARBY = 6
#: gains of the meta-action controller: lateral PD on the target-lane offset (natural frequency 0.8 rad/s, damping
#: 0.9: a 3.5 m lane change in about 4 s) and a proportional speed loop (time constant 1.5 s); our choice
META_LATERAL_OMEGA_RAD_S, META_LATERAL_DAMPING, META_SPEED_GAIN_1_S, META_LATERAL_ACCEL_M_S2 = 0.8, 0.9, 1.0 / 1.5, 3.0
#: gain of the speed loop above the wanted speed (time constant 0.5 s: the advisory speed for a turn already leaves
#: the braking distance at 2 m/s^2, so it must be tracked closely) [1/s]
META_BRAKE_GAIN_1_S = 2.0
#: the speed loop aims at the advisory speed this far ahead in time, its lag when braking [s]
META_SPEED_LEAD_S = 1.0 / META_BRAKE_GAIN_1_S
#: the meta controller changes towards the route's lanes once the lane it is in leaves the route within this
#: distance, or within this time at its speed (our choice: a lane change takes about 4 s) [m], [s]
ROUTE_CHANGE_DISTANCE_M, ROUTE_CHANGE_TIME_S = 150.0, 10.0
#: the meta controller starts a lane change only when within this distance of its target lane's centre [m]
SETTLED_OFFSET_M = 0.6
#: the ``lane`` action mode changes lanes while its lateral command is beyond +-this, and otherwise centres the ego
#: in its lane (SMARTS's lane-with-continuous-speed action has a lane change of -1 / 0 / +1; the dead zone keeps the
#: ego off the lane lines, where SUMO's drivers of the other lane do not see it)
LANE_ACTION_THRESHOLD = 0.5
#: throttle / brake fraction of the classic ``speed_up`` and ``brake`` of the lane mode: 1.5 / 4 m/s^2 at the
#: defaults, ordinary driving (SUMO's default passenger car accelerates at 2.6 and brakes at 4.5 m/s^2)
CLASSIC_THROTTLE_FRACTION = 0.5
#: the classic manoeuvres of the road: their names, and the meta action each is in the meta mode
CLASSIC_META_ACTIONS: dict[str, str] = {
    "keep_lane": "keep", "change_left": "left", "change_right": "right", "speed_up": "faster", "brake": "slower",
}  # fmt: skip
#: the classic manoeuvres of the follow mode: the lane changes and keeping the lane, each on IDM car following (a
#: fixed throttle or brake added to IDM tailgates or stops in the lane: they were the stage-1 falls of EADRL's
#: five-manoeuvre follow-mode study, RESULTS.md "The road in the follow mode")
FOLLOW_MANOEUVRES = ("keep_lane", "change_left", "change_right")
#: distance cap of the route-guidance feature [m]
GUIDANCE_RANGE_M = 500.0
#: positions of the reward terms set once per decision in ``RoadTask.reward_term_names``
_PROGRESS, _ARRIVAL, _CRASH = (tuple(DEFAULT_REWARD_WEIGHTS).index(name) for name in ("progress", "arrival", "crash"))
#: no conflict of any kind (before the first SUMO step)
_NO_CONFLICTS: dict[str, KindState] = dict.fromkeys(KINDS, NO_KIND)


class RoadTask(NavigationTask):
    """One ego car on a route of a SUMO network among SUMO traffic (see the module docstring)."""

    config_class: ClassVar[type[EnvConfig]] = RoadConfig
    config: RoadConfig
    termination_reasons: ClassVar[tuple[str, ...]] = ("crash", "off_road", "arrived", "timeout")
    reward_term_names: ClassVar[tuple[str, ...]] = tuple(DEFAULT_REWARD_WEIGHTS)
    ego_id: ClassVar[str] = EGO_ID

    def __init__(self, config: RoadConfig | Mapping[str, Any] | None = None) -> None:
        super().__init__(config)
        cfg = self.config
        net_file, route_file, route_id = cfg.files()
        self.net_file = check_sumo_file(net_file, "net", "net_file")
        self.route_file = check_sumo_file(route_file, "routes", "route_file")
        check_sumo_file(VTYPE_FILE, "additional", "vehicle types")
        self.additional_files = (VTYPE_FILE, *(Path(f) for f in cfg.additional_files()))
        check_sumo_accepts(
            self.net_file,
            self.route_file,
            self.additional_files,
            cfg.extra_sumo_args(),
            cfg.begin_s,
            cache_root(cfg.cache_dir),
        )
        problem = traffic_window_problem(self.route_file, cfg.begin_s, cfg.warmup_s)
        if problem and cfg.traffic_scale > 0:
            warnings.warn(problem, stacklevel=2)
        self.route_id = route_id
        self.route = RouteGeometry(self.net_file, ego_route_edges(self.net_file, self.route_file, route_id))
        self.lanes: dict[str, LaneInfo] = lane_table(self.net_file)
        self.scenario_choices = scenario_choices(cfg.scenario, self.route)
        self.params = BicycleParams(
            max_steer_rad=cfg.max_steer_rad,
            max_steer_rate_rad_s=cfg.max_steer_rate_rad_s,
            max_accel_m_s2=cfg.max_accel_m_s2,
            max_decel_m_s2=cfg.max_decel_m_s2,
            max_lateral_accel_m_s2=cfg.max_lateral_accel_m_s2,
        )
        self.bicycle = KinematicBicycle(self.params)
        self.sensor = Sensor(self.route, self.lanes, self.params, cfg)
        self.perception = Perception()
        self.substeps = round(cfg.decision_interval_s / cfg.step_length_s)
        #: SUMO's driver models drive the ego (``ego_driver="sumo"``)
        self.sumo_drives = cfg.ego_driver == "sumo"
        accel = Feature("acceleration", "1", -1.0, 1.0, f"-1 full braking ({cfg.max_decel_m_s2} m/s^2), +1 full throttle")
        if cfg.action_mode == "meta":
            self.action_features = (Feature("meta_action", "1", 0.0, 4.0, "0 keep, 1 left, 2 right, 3 faster, 4 slower"),)
        elif cfg.action_mode in ("lane", "follow"):
            if cfg.action_mode == "follow":
                accel = Feature(
                    "acceleration", "1", -1.0, 1.0, "added to car following (IDM): -1 full braking, +1 full throttle"
                )
            self.action_features = (
                accel,
                Feature(
                    "lane_change", "1", -1.0, 1.0, f"beyond +-{LANE_ACTION_THRESHOLD:g}: change a lane to the left (+) / right"
                ),
            )
        else:
            self.action_features = (
                accel,
                Feature("steering", "1", -1.0, 1.0, "fraction of the steering limit at the current speed, positive left"),
            )
        self._action_columns = tuple(f"action_{f.name}" for f in self.action_features)
        #: car following of the follow mode
        self.idm = IdmParams()
        self.layout = self._build_layout()
        #: packs an observation row into the bytes of a float64 array in one call (numpy converts a list one by one)
        self._row_packer = struct.Struct(f"{len(self.layout)}d")
        self.partition = self._build_partition()
        self._manoeuvres = self._build_manoeuvres()
        self.session = SumoSession(cfg.backend, cfg.gui)  # starts SUMO (and claims libsumo) at the first reset
        self.api: Any = None
        self.scenario: Scenario = Scenario()
        self.time_s = 0.0
        self._warm_paths: dict[float, list[Path]] = {}  # traffic scale -> warm state files
        #: SUMO arguments the episode's simulation was loaded with (warm state and seed): its traffic, without the ego
        self.episode_sumo_args: list[str] = []

    # ------------------------------------------------------------------ the perception, by name
    @property
    def s_m(self) -> float:
        """Arc length of the ego's front bumper along the route [m]."""
        return self.perception.s_m

    @property
    def speed_m_s(self) -> float:
        return self.perception.speed_m_s

    @property
    def lane_id(self) -> str:
        """SUMO's lane of the ego ("" off the network)."""
        return self.perception.lane_id

    @property
    def lane_index(self) -> int:
        """Route-frame lane of the ego on the route edge at its arc length (0 = rightmost)."""
        return self.perception.lane_index

    @property
    def lane_width_m(self) -> float:
        return self.perception.lane_width_m

    @property
    def lateral_offset_m(self) -> float:
        """Front bumper left of its route-frame lane's centre [m]."""
        return self.perception.lateral_offset_m

    @property
    def route_lateral_m(self) -> float:
        """Front bumper left of the route's reference line [m]."""
        return self.perception.route_lateral_m

    @property
    def speed_limit_m_s(self) -> float:
        return self.perception.speed_limit_m_s

    @property
    def neighbours(self) -> list[Neighbour]:
        """The neighbours along the lanes, in the order of :data:`~eadrl.envs.road.sensing.NEIGHBOUR_SLOTS`."""
        return self.perception.neighbours

    @property
    def signal_state(self) -> float:
        return self.perception.signal_state

    @property
    def junction_distance_m(self) -> float:
        return self.perception.junction_distance_m

    # ------------------------------------------------------------------ declaration
    def _build_layout(self) -> ObservationLayout:
        cfg, p = self.config, self.params
        far, cap = cfg.observation_range_m, cfg.ttc_cap_s
        features = [
            Feature("speed_m_s", "m/s", 0.0, p.max_speed_m_s, "ego speed"),
            Feature("acceleration_m_s2", "m/s^2", -p.max_decel_m_s2, p.max_accel_m_s2, "ego acceleration of the last step"),
            Feature("steering_rad", "rad", -p.max_steer_rad, p.max_steer_rad, "road-wheel angle, positive left"),
            Feature("yaw_rate_rad_s", "rad/s", -1.0, 1.0, "yaw rate, positive counter-clockwise"),
            Feature(
                "lateral_offset_m",
                "m",
                -2.5,
                2.5,
                "front-bumper centre left of the centre of its lane, in the route's frame (continuous through junctions)",
            ),
            Feature("heading_error_rad", "rad", -0.5, 0.5, "heading minus the route's direction, positive left"),
            Feature("curvature_1_m", "1/m", -0.02, 0.02, "route curvature at the ego, positive for a left bend"),
            Feature("curvature_ahead_1_m", "1/m", -0.02, 0.02, f"route curvature {cfg.curvature_preview_m:g} m ahead"),
            Feature("speed_limit_m_s", "m/s", 0.0, p.max_speed_m_s, "speed limit of the ego's lane"),
            Feature("advisory_speed_m_s", "m/s", 0.0, p.max_speed_m_s, "highest speed for the bends and turns ahead"),
            Feature("lanes_left", "1", 0.0, 3.0, "lanes of the same direction to the left"),
            Feature("lanes_right", "1", 0.0, 3.0, "lanes of the same direction to the right"),
            Feature("route_lane_change", "1", -3.0, 3.0, "lane changes needed to stay on the route, positive left"),
            Feature(
                "route_lane_distance_m", "m", 0.0, GUIDANCE_RANGE_M, "distance left before the ego's lane leaves the route"
            ),
            Feature(
                "junction_distance_m", "m", 0.0, cfg.junction_range_m, "distance to the next junction's stop line (0 inside)"
            ),
            Feature(
                "signal_state",
                "1",
                0.0,
                3.0,
                "signal of the next junction for the ego's lane: 0 none, 1 green, 2 yellow, 3 red",
            ),
        ]
        for slot, _, _ in NEIGHBOUR_SLOTS:
            features += [
                Feature(f"{slot}_gap_m", "m", -5.0, far, "bumper-to-bumper distance along the lanes (range if none)"),
                Feature(f"{slot}_relative_speed_m_s", "m/s", -20.0, 20.0, "its speed minus the ego's"),
                Feature(f"{slot}_ttc_s", "s", 0.0, cap, "time to collision if the gap closes (cap if it does not)"),
            ]
        for k in range(N_NEARBY):
            features += [
                Feature(f"near{k}_present", "1", 0.0, 1.0, f"1 if there is a {k + 1}. nearest car within the sensing range"),
                Feature(f"near{k}_x_m", "m", -SENSING_RANGE_M, SENSING_RANGE_M, "its centre ahead of the ego's centre"),
                Feature(f"near{k}_y_m", "m", -SENSING_RANGE_M, SENSING_RANGE_M, "its centre left of the ego's centre"),
                Feature(f"near{k}_heading_rad", "rad", -math.pi, math.pi, "its heading minus the ego's"),
                Feature(f"near{k}_speed_m_s", "m/s", 0.0, p.max_speed_m_s, "its speed"),
                Feature(f"near{k}_length_m", "m", 0.0, 20.0, "its length"),
            ]
        for kind in ("crossing", "oncoming", "follow"):
            features.append(
                Feature(f"{kind}_conflict_ttc_s", "s", 0.0, cap, f"least time to collision with {kind} traffic (cap: none)")
            )
        return ObservationLayout(features)

    def _build_partition(self) -> BehaviourPartition:
        """Lane position bands, car-following TTC bands (FHWA SSAM 1.5 s, SUMO SSM 3 s) and the signal state."""
        return BehaviourPartition(
            self.layout,
            [
                FeatureBins("lateral_offset_m", (-1.0, -0.3, 0.3, 1.0), ("far_right", "right", "centred", "left", "far_left")),
                FeatureBins("lead_ttc_s", (1.5, 3.0, 6.0), ("critical", "conflict", "closing", "free")),
                FeatureBins("signal_state", (0.5, 1.5, 2.5), ("no_signal", "green", "yellow", "red")),
            ],
        )

    def _build_manoeuvres(self) -> ClassicManoeuvres | None:
        """Keep lane, change left, change right, speed up and brake as this action mode's actions (the first three
        in the follow mode, none in the continuous mode)."""
        cfg = self.config
        names: tuple[str, ...] = tuple(CLASSIC_META_ACTIONS)
        actions: list[tuple[float, ...]]
        descriptions: tuple[str, ...]
        if cfg.action_mode == "meta":  # the task's code of meta action k is -1 + 0.5 k (RoadEnv's index k)
            actions = [(-1.0 + 0.5 * META_ACTIONS.index(meta),) for meta in CLASSIC_META_ACTIONS.values()]
            step = f"{cfg.meta_speed_step_m_s:g} m/s"
            descriptions = (
                "meta 'keep': centred in the target lane, holding the target speed",
                "meta 'left': the target lane one to the left",
                "meta 'right': the target lane one to the right",
                f"meta 'faster': the target speed {step} up",
                f"meta 'slower': the target speed {step} down",
            )
        elif cfg.action_mode in ("lane", "follow"):
            throttle, edge = CLASSIC_THROTTLE_FRACTION, f"{LANE_ACTION_THRESHOLD:g}"
            # a[1] = +-1: halfway between a change and keep_lane's 0 lies the mode's own threshold
            actions = [(0.0, 0.0), (0.0, 1.0), (0.0, -1.0), (throttle, 0.0), (-throttle, 0.0)]
            speed = "the speed held" if cfg.action_mode == "lane" else "following the traffic (IDM)"
            descriptions = (
                f"centred in its lane, {speed}",
                f"over to the lane on the left (a[1] beyond +{edge}), {speed}",
                f"over to the lane on the right (a[1] beyond -{edge}), {speed}",
                f"accelerate at {throttle * cfg.max_accel_m_s2:g} m/s^2 in the lane",
                f"brake at {throttle * cfg.max_decel_m_s2:g} m/s^2 in the lane",
            )
            if cfg.action_mode == "follow":  # FOLLOW_MANOEUVRES, the first three
                n = len(FOLLOW_MANOEUVRES)
                names, actions, descriptions = names[:n], actions[:n], descriptions[:n]
        else:
            # No fixed (acceleration, steering) action changes or even keeps a lane: a held steering fraction turns
            # the car in circles, a lane change needs a steer-and-counter-steer sequence and keeping a lane through
            # a bend needs the bend's steering. So the continuous mode declares none (EADRL uses its action grid).
            return None
        return ClassicManoeuvres(names, np.array(actions), descriptions)

    @property
    def manoeuvres(self) -> ClassicManoeuvres | None:
        """Keep lane, change left / right, speed up, brake in the lane and meta modes; the first three in the follow
        mode; None in the continuous mode."""
        return self._manoeuvres

    @property
    def n_controlled(self) -> int:
        return 1

    @property
    def agent_names(self) -> tuple[str, ...]:
        return (EGO_ID,)

    # ------------------------------------------------------------------ SUMO runs
    def sumo_args(self, scale: float, seed: int) -> list[str]:
        """SUMO command-line arguments of a run of this task (without the binary and a state to load)."""
        cfg = self.config
        args = [
            "-n",
            str(self.net_file),
            "-r",
            str(self.route_file),
            "-a",
            ",".join(str(f) for f in self.additional_files),
            "--step-length",
            f"{cfg.step_length_s:g}",
            *SUMO_OPTIONS,
            "--scale",
            f"{scale:g}",
            "--seed",
            str(seed),
        ]
        if not cfg.sumo_warnings:
            args += ["--no-warnings", "true"]
        if cfg.ssm_device:
            # --precision 6: the device's live values are strings with the output precision (default 2 decimals)
            args += [
                "--device.ssm.explicit",
                EGO_ID,
                "--device.ssm.measures",
                "TTC DRAC PET",
                "--device.ssm.file",
                os.devnull,
                "--device.ssm.range",
                f"{cfg.observation_range_m:g}",
                "--device.ssm.trajectories",
                "false",
                "--precision",
                "6",
            ]
        return [*args, *cfg.extra_sumo_args()]

    def warm_states(self, scale: float) -> list[Path]:
        """The cached warm traffic states for traffic ``scale``, built on first use (a few tenths of a second)."""
        cfg = self.config
        paths = self._warm_paths.get(scale)
        if paths is None:
            settings = (scale, cfg.step_length_s, cfg.warmup_s, cfg.n_warm_states, SUMO_OPTIONS, cfg.begin_s, cfg.sumo_args)
            files = (self.net_file, self.route_file, *self.additional_files)
            paths = warm_state_paths(files, settings, cfg.cache_dir, cfg.n_warm_states)
            self._warm_paths[scale] = paths
        if not all(p.is_file() for p in paths):
            args = [*self.sumo_args(scale, seed=0), "--begin", f"{cfg.begin_s:g}"]
            save_warm_states(self.session, args, paths, cfg.begin_s + cfg.warmup_s)
        return paths

    # ------------------------------------------------------------------ episode
    def reset(self, rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> None:
        cfg = self.config
        choices = self.scenario_choices
        if options and "scenario" in options:
            choices = scenario_choices(str(options["scenario"]), self.route)
        self.scenario = choices[int(rng.integers(len(choices)))]()
        scale = cfg.traffic_scale * self.scenario.traffic_scale
        states = self.warm_states(scale)
        seed = int(rng.integers(0, 2**31 - 1))
        state = states[int(rng.integers(len(states)))]
        self.episode_sumo_args = [*self.sumo_args(scale, seed), "--load-state", str(state)]
        self.session.load(self.episode_sumo_args)
        self.api = api = self.session.api
        for _ in range(int(rng.integers(0, round(cfg.start_jitter_s / cfg.step_length_s) + 1))):
            api.simulationStep()
        self._insert_ego(rng)
        # Episode time 0 is after one more step, in which the scenario's cars enter the road with the moving ego.
        self.start_time_s = api.simulation.getTime() + cfg.step_length_s
        front_x, front_y = api.vehicle.getPosition(EGO_ID)
        self.bicycle.reset_from_sumo(front_x, front_y, api.vehicle.getAngle(EGO_ID), api.vehicle.getSpeed(EGO_ID))
        self.sensor.subscribe(api)
        # Per-episode state.
        self.step_index = 0
        self.sensor.reset(float(api.vehicle.getMinGap(EGO_ID)))
        self.final_reason: str | None = None
        self.last_action: list[float] = [0.0] * len(self.action_features)
        self._terms = np.zeros((1, len(self.reward_term_names)))
        self.lateral_accel_m_s2 = self.jerk_m_s3 = 0.0
        self._fresh_meta = False
        self._outcome: str | None = None
        self._sense()
        self._complete_perception()  # before the scenario changes the traffic
        self.scenario.setup(self, rng)
        self._advance(0.0, 0.0)
        self._complete_perception()
        self._outcome = None  # a contact at the start is found again by the first step
        self.crash_type = self.crash_partner = self.sumo_collision_type = self.crash_sector = ""
        self.s_start_m = self.s_m
        self.target_lane = self.lane_index
        self._target_edge = self.perception.edge_index
        self._previous_target_lane = self.target_lane
        self.meta_speed_m_s = round(self.speed_m_s / cfg.meta_speed_step_m_s) * cfg.meta_speed_step_m_s
        self.metrics = {
            "min_ttc_s": math.inf,
            "min_gap_m": math.inf,
            "min_distance_m": math.inf,
            "sum_speed": 0.0,
            "sum_abs_lateral": 0.0,
            "max_abs_yaw_rate": 0.0,
            "max_abs_lateral_accel": 0.0,
            "distance_m": 0.0,
            "sumo_steps": 0,
        }

    def _insert_ego(self, rng: np.random.Generator) -> None:
        """Add the ego on the route's first edge, in a lane and at a position with room (drawn from ``rng``)."""
        cfg, api, route = self.config, self.api, self.route
        edge = route.edges[0]
        edge_length = route.edge_end_s_m[0] - route.edge_start_s_m[0]
        lo = min(cfg.start_position_m, max(edge_length - 20.0, 0.0))
        hi = min(lo + cfg.start_range_m, max(edge_length - 10.0, lo))
        vehicle = api.vehicle
        for attempt in range(10):
            position = float(rng.uniform(lo, hi))
            lane = int(rng.integers(route.n_lanes[edge]))
            lane_id = f"{edge}_{lane}"
            others = [(v, vehicle.getLanePosition(v), vehicle.getLength(v)) for v in api.lane.getLastStepVehicleIDs(lane_id)]
            # room: 12 m ahead of the ego's front and behind its back
            blocking = [
                v
                for v, front, length in others
                if front - length < position + 12.0 and front > position - self.params.length_m - 12.0
            ]
            if not blocking or attempt == 9:
                break
        for v in blocking:
            vehicle.remove(v)
        ahead = [
            (front - length - position, v) for v, front, length in others if v not in blocking and front - length > position
        ]
        limit = api.lane.getMaxSpeed(lane_id)
        speed = min(cfg.target_speed_m_s, limit) * float(rng.uniform(0.7, 1.0))
        if ahead:
            gap, leader = min(ahead)
            if gap < 60.0:
                speed = min(speed, vehicle.getSpeed(leader))
        api.route.add(EGO_ROUTE_ID, list(route.edges))
        vehicle.add(
            EGO_ID,
            EGO_ROUTE_ID,
            EGO_VTYPE,
            depart="now",
            departLane=str(lane),
            departPos=f"{position:.2f}",
            departSpeed=f"{speed:.2f}",
        )
        vehicle.moveTo(EGO_ID, lane_id, position)
        vehicle.setLength(EGO_ID, self.params.length_m)
        vehicle.setWidth(EGO_ID, self.params.width_m)
        if not self.sumo_drives:
            vehicle.setSpeedMode(EGO_ID, 32)  # all checks off
            vehicle.setLaneChangeMode(EGO_ID, 0)  # no own lane changes
        api.simulationStep()
        if EGO_ID not in vehicle.getIDList():
            raise RuntimeError(f"SUMO did not insert the ego on lane {lane_id} at {position:.1f} m")

    def _follow_sumo_ego(self, dt: float) -> bool:
        """Set the bicycle's state from SUMO's ego after a step; False if the ego is no longer in the simulation.

        Acceleration and yaw rate are the changes of speed and heading over the step; the road-wheel angle is the
        kinematic bicycle's for that yaw rate (``sin(beta) = yaw_rate l_r / v``, ``tan(delta) = L / l_r tan(beta)``).
        """
        b, p, vehicle = self.bicycle, self.params, self.api.vehicle
        try:
            front_x, front_y = vehicle.getPosition(EGO_ID)
        except sumo_errors():
            return False
        speed, heading = b.speed_m_s, b.heading_rad
        b.reset_from_sumo(front_x, front_y, vehicle.getAngle(EGO_ID), vehicle.getSpeed(EGO_ID))
        b.accel_m_s2 = (b.speed_m_s - speed) / dt
        b.yaw_rate_rad_s = math.remainder(b.heading_rad - heading, math.tau) / dt
        if b.speed_m_s > 0.1:
            slip = math.asin(max(-1.0, min(1.0, b.yaw_rate_rad_s * p.rear_axle_to_cg_m / b.speed_m_s)))
            steer = math.atan(p.wheelbase_m / p.rear_axle_to_cg_m * math.tan(slip))
            b.steer_rad = max(-p.max_steer_rad, min(p.max_steer_rad, steer))
        return True

    # ------------------------------------------------------------------ stepping
    def step(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        if not active[0]:
            return
        cfg = self.config
        self.last_action = action = actions[0].tolist()
        self._fresh_meta = True
        dt = cfg.step_length_s
        terms, done = [0.0] * len(self.reward_term_names), 0
        s_start = self.s_m
        for _ in range(self.substeps):
            accel, steer = (0.0, 0.0) if self.sumo_drives else self._commands(action)
            s_before = self.s_m
            if not self._advance(accel, steer):
                break
            terms = [t + u for t, u in zip(terms, self._step_terms(s_before, dt), strict=True)]
            done += 1
            self._book_metrics(dt)
            if self._outcome is not None:
                break
        self._complete_perception()
        self.step_index += 1
        done = max(done, 1)
        terms = [t / done for t in terms]  # the mean over the SUMO steps of the decision
        route, outcome = self.route, self._outcome
        terms[_PROGRESS] = (self.s_m - s_start) / max(route.length_m - self.s_start_m, 1.0)
        if outcome is None:
            if self.s_m >= route.length_m - cfg.arrival_margin_m:
                outcome = "arrived"
            elif self.time_s >= cfg.duration_s - 1e-9:
                outcome = "timeout"
        if outcome is not None:
            if outcome == "arrived":
                terms[_ARRIVAL] = 1.0
            elif outcome in ("crash", "off_road"):
                terms[_CRASH] = -1.0
                if outcome == "off_road":
                    self.crash_type = OFF_ROAD
            self._outcome = self.final_reason = outcome
        self._terms = np.array([terms])

    def _advance(self, accel_m_s2: float, steer_rad: float) -> bool:
        """One SUMO step: integrate the bicycle, push the ego into SUMO, run the scenario and SUMO, sense.

        With SUMO driving the ego, the commands are unused and the bicycle follows SUMO's ego instead.

        :return: False if SUMO could not place the ego (far off the road: the outcome is then off_road), or SUMO's
            driver took the ego out at its route's end (arrived)
        """
        b, dt = self.bicycle, self.config.step_length_s
        previous_accel, previous_lateral = b.accel_m_s2, self.lateral_accel_m_s2
        if self.sumo_drives:
            self.scenario.update(self)
            self.api.simulationStep()
            if not self._follow_sumo_ego(dt):
                self._outcome = "arrived"
                return False
        else:
            b.step(accel_m_s2, steer_rad, dt)
            try:
                self.api.vehicle.moveToXY(EGO_ID, "", -1, b.front_x_m, b.front_y_m, b.sumo_angle_deg, 2)
            except sumo_errors():
                self._outcome = "off_road"
                return False
            self.scenario.update(self)
            self.api.simulationStep()
        self.lateral_accel_m_s2 = b.speed_m_s * b.yaw_rate_rad_s
        self.jerk_m_s3 = math.hypot((b.accel_m_s2 - previous_accel) / dt, (self.lateral_accel_m_s2 - previous_lateral) / dt)
        self._sense()
        return True

    def _complete_perception(self) -> None:
        """Add what the observation and the trace read to the last SUMO step's perception (SUMO is still at that step:
        nothing has moved since, or the ego could not be moved)."""
        self.sensor.complete(self.api, self.perception)

    def _commands(self, action: list[float]) -> tuple[float, float]:
        """Acceleration [m/s^2] and steering angle [rad] commands of a normalised action."""
        cfg, b = self.config, self.bicycle
        if cfg.action_mode == "meta":
            return self._meta_commands(round((action[0] + 1.0) * 2.0), b.speed_m_s)
        throttle, lateral = action
        accel = throttle * (cfg.max_accel_m_s2 if throttle >= 0.0 else cfg.max_decel_m_s2)
        if cfg.action_mode == "continuous":
            return accel, lateral * b.steer_limit_rad(b.speed_m_s)
        if cfg.action_mode == "follow":
            accel += self.follow_accel_m_s2()
        return accel, self._lane_action_steer_rad(lateral)

    def follow_accel_m_s2(self) -> float:
        """Car following of the ``follow`` mode at the last SUMO step [m/s^2] (unbounded below; the bicycle clips):
        IDM (:attr:`idm`) at the lower of the target speed, the lane's limit and the advisory speed, behind the lane
        leader, behind the car in the ego's path within :data:`~eadrl.envs.road.car_following.JUNCTION_GUARD_M` of a
        junction and inside it, and behind standing obstacles at the stop line of a red signal (or a yellow one the
        ego can still stop for at IDM's comfortable deceleration) and at the end of a lane the route leaves."""
        cfg, p, idm = self.config, self.perception, self.idm
        if not p.complete:  # a SUMO step inside a decision: the junction ahead is read for this step
            self.sensor.read_junction(self.api, p)
        speed = p.speed_m_s
        desired = max(min(cfg.target_speed_m_s, p.speed_limit_m_s or cfg.target_speed_m_s, p.advisory_speed_m_s), 0.1)
        distance = p.junction_distance_m
        stop_m = signal_stop_m(distance, p.signal_state, speed, idm)
        if p.route_lane_change:
            stop_m = min(stop_m, p.route_lane_distance_m)
        accel = follow_acceleration(speed, desired, p.lead, stop_m, idm)
        if distance < JUNCTION_GUARD_M or p.lane_id.startswith(":"):
            accel = min(accel, follow_acceleration(speed, desired, path_leader(self), stop_m, idm))
        return accel

    def _lane_action_steer_rad(self, lateral: float) -> float:
        """Steering of ``action_mode="lane"`` and ``"follow"``: the lane-centring law towards the centre of the lane
        the ego is in (held through a junction), or of the next lane to the left / right while ``lateral`` is beyond
        +-:data:`LANE_ACTION_THRESHOLD` and there is one (held, the ego moves across lane after lane); the lane is
        changed by itself
        one lane towards the route's lanes where the ego's lane leaves the route soon (as the meta controller
        does)."""
        self._follow_target_lane()
        p, route = self.perception, self.route
        if self.s_m >= route.edge_start_list[p.edge_index]:  # on an edge: the lane it is in, towards the route
            self.target_lane = p.lane_index
            change, left_m = p.route_lane_change, p.route_lane_distance_m
            if change and left_m < max(ROUTE_CHANGE_DISTANCE_M, ROUTE_CHANGE_TIME_S * p.speed_m_s):
                n_lanes = route.n_lanes[route.edges[p.edge_index]]
                self.target_lane = clamp(self.target_lane + (1 if change > 0 else -1), 0, n_lanes - 1)
        towards = p.lanes_left if lateral > 0.0 else p.lanes_right  # lanes on that side: never off the road
        shift = math.copysign(p.lane_width_m, lateral) if abs(lateral) > LANE_ACTION_THRESHOLD and towards else 0.0
        return self._steer_to_path(lambda s: self._target_offset_m(s) + shift)

    def _meta_commands(self, meta: int, speed: float) -> tuple[float, float]:
        """Controller of the meta actions: lane centring on the target lane (:meth:`_steer_to_path`), changing by
        itself towards the route's lanes, and P control of the target speed capped by the advisory speed."""
        cfg, p, route = self.config, self.params, self.route
        self._follow_target_lane()
        k = self.perception.edge_index
        n_lanes = route.n_lanes[route.edges[k]]
        settled = abs(self.route_lateral_m - self._target_offset_m(self.s_m)) < SETTLED_OFFSET_M
        if self._fresh_meta:
            name = META_ACTIONS[meta]
            if name in ("left", "right"):
                self.target_lane = clamp(self.target_lane + (1 if name == "left" else -1), 0, n_lanes - 1)
            elif name in ("faster", "slower"):
                step = cfg.meta_speed_step_m_s if name == "faster" else -cfg.meta_speed_step_m_s
                self.meta_speed_m_s = clamp(self.meta_speed_m_s + step, 0.0, p.max_speed_m_s)
            self._fresh_meta = False
        if settled and self.s_m >= route.edge_start_list[k]:  # on the edge, not inside a junction
            change, left_m = route.lane_guidance(k, self.target_lane, self.s_m)
            if change and left_m < max(ROUTE_CHANGE_DISTANCE_M, ROUTE_CHANGE_TIME_S * speed):
                self.target_lane += 1 if change > 0 else -1
        # the advisory speed half a second ahead: the speed loop's lag
        advisory = route.curve_speeds.speed_m_s(
            self.s_m + speed * META_SPEED_LEAD_S, ADVISORY_LATERAL_ACCEL_M_S2, ADVISORY_DECEL_M_S2, ADVISORY_REACH_M
        )
        wanted = min(self.meta_speed_m_s, self.speed_limit_m_s * 1.1, advisory)
        gain = META_SPEED_GAIN_1_S if speed <= wanted else META_BRAKE_GAIN_1_S
        return gain * (wanted - speed), self._steer_to_path(self._target_offset_m)

    def _follow_target_lane(self) -> None:
        """Carry the meta controller's target lane over to the next route edge along the connections."""
        k = self.perception.edge_index
        while self._target_edge < k:
            self._previous_target_lane = self.target_lane
            self.target_lane = self.route.next_lane(self._target_edge, self.target_lane)
            self._target_edge += 1
        self.target_lane = min(self.target_lane, self.route.n_lanes[self.route.edges[k]] - 1)

    def _target_offset_m(self, s_m: float) -> float:
        """Distance of the target lane's centre left of the reference line at arc length ``s_m`` [m] (near the ego);
        inside a junction it goes linearly from the target lane before it to the target lane after it."""
        route = self.route
        k = route.edge_index_at(s_m)
        if k == self._target_edge:
            lane, before_lane = self.target_lane, self._previous_target_lane
        elif k > self._target_edge:
            lane, before_lane = route.next_lane(self._target_edge, self.target_lane), self.target_lane
        else:
            lane = before_lane = self._previous_target_lane
        lane = min(lane, route.n_lanes[route.edges[k]] - 1)
        start = route.edge_start_list[k]
        entry = route.edge_end_list[k - 1] if k > 0 else start
        if s_m >= start or s_m <= entry:
            return self.lane_offset_m(k, lane, s_m)
        before = self.lane_offset_m(k - 1, min(before_lane, route.n_lanes[route.edges[k - 1]] - 1), entry)
        after = self.lane_offset_m(k, lane, start)
        return before + (s_m - entry) / (start - entry) * (after - before)

    def lane_offset_m(self, edge_index: int, lane: int, s_m: float) -> float:
        """Distance of the centre of ``lane`` of route edge ``edge_index`` left of the reference line at ``s_m`` [m]."""
        route = self.route
        return (lane - route.at(route.lane_position_list, s_m)) * route.lane_width_m[route.edges[edge_index]]

    def lane_centring_steer_rad(self, edge: str, lane: int) -> float:
        """Steering angle [rad] of the lane-centring law towards ``lane`` of route edge ``edge`` (:meth:`_steer_to_path`)."""
        k = self.route.edges.index(edge)
        return self._steer_to_path(lambda s: self.lane_offset_m(k, lane, s))

    def _steer_to_path(self, offset_at: Callable[[float], float]) -> float:
        """Steering angle [rad] that brings the front bumper onto the path ``offset_at(s)`` metres left of the
        reference line.

        A PD law on the lateral error (the error's rate relative to the path's own slope) sets a lateral acceleration
        (capped at ``META_LATERAL_ACCEL_M_S2``), added to the path's curvature (the reference line's plus the second
        derivative of the offset); the steering angle is the bicycle's for that path curvature. Errors are taken in
        the route's frame, which is continuous through junctions.
        """
        p, route, s = self.params, self.route, self.s_m
        here, ahead, behind = offset_at(s), offset_at(s + STEP_M), offset_at(s - STEP_M)
        slope, bend = (ahead - behind) / (2.0 * STEP_M), (ahead - 2.0 * here + behind) / STEP_M**2
        error = self.route_lateral_m - here
        front_speed, front_direction = self.bicycle.front_velocity()  # the lateral offset is measured at the front bumper
        relative = front_direction - route.at(route.heading_list, s)
        lateral_speed = front_speed * (math.sin(relative) - math.cos(relative) * slope)
        omega = META_LATERAL_OMEGA_RAD_S
        lateral_accel = -(omega**2) * error - 2.0 * META_LATERAL_DAMPING * omega * lateral_speed
        lateral_accel = max(-META_LATERAL_ACCEL_M_S2, min(META_LATERAL_ACCEL_M_S2, lateral_accel))
        curvature = lateral_accel / max(self.bicycle.speed_m_s, 1.0) ** 2 + self.perception.curvature_1_m + bend
        return math.atan(p.wheelbase_m * curvature)

    def _step_terms(self, s_before: float, dt: float) -> tuple[float, ...]:
        """Unweighted reward terms of one SUMO step, in the order of ``reward_term_names`` (progress, arrival and crash
        are set per decision)."""
        cfg, perception, b = self.config, self.perception, self.bicycle
        target = max(
            min(cfg.target_speed_m_s, perception.speed_limit_m_s or cfg.target_speed_m_s, perception.advisory_speed_m_s), 1.0
        )
        along = (perception.s_m - s_before) / dt
        speed_term = -min(((along - target) / target) ** 2, 1.0)
        half_width = 0.5 * perception.lane_width_m
        lane_keeping = -min((perception.lateral_offset_m / half_width) ** 2, 1.0) if perception.lane_id else -1.0
        speed = b.speed_m_s
        excess_lateral = self.lateral_accel_m_s2 - speed * speed * perception.curvature_1_m
        comfort = -min((b.accel_m_s2**2 + excess_lateral**2) / cfg.comfort_accel_m_s2**2, 1.0)
        jerk = -min((self.jerk_m_s3 / cfg.comfort_jerk_m_s3) ** 2, 1.0)
        lead, kinds = perception.lead, self._conflict_kinds()
        headway = lead.gap_m / speed if speed > 0.1 else math.inf
        ttc = min(lead.ttc_s, kinds[CROSSING].ttc_s, kinds[ONCOMING].ttc_s)
        danger = max(0.0, 1.0 - ttc / cfg.safe_ttc_s, 1.0 - headway / cfg.safe_headway_s)
        return 0.0, speed_term, lane_keeping, comfort, jerk, -min(danger, 1.0), 0.0, 0.0

    def _conflict_kinds(self) -> Mapping[str, KindState]:
        """The worst conflict of each kind at this step (none of any kind before the first step)."""
        conflicts = self.perception.conflicts
        return _NO_CONFLICTS if conflicts is None else conflicts.kinds

    def _book_metrics(self, dt: float) -> None:
        m, b, perception = self.metrics, self.bicycle, self.perception
        lead, kinds = perception.lead, self._conflict_kinds()
        m["min_ttc_s"] = min(m["min_ttc_s"], lead.ttc_s, kinds[LEAD].ttc_s, kinds[CROSSING].ttc_s, kinds[ONCOMING].ttc_s)
        m["min_gap_m"] = min(m["min_gap_m"], lead.gap_m)
        m["min_distance_m"] = min(m["min_distance_m"], perception.nearest_distance_m)
        m["sum_speed"] += b.speed_m_s
        m["sum_abs_lateral"] += abs(perception.lateral_offset_m)
        m["max_abs_yaw_rate"] = max(m["max_abs_yaw_rate"], abs(b.yaw_rate_rad_s))
        m["max_abs_lateral_accel"] = max(m["max_abs_lateral_accel"], abs(self.lateral_accel_m_s2))
        m["distance_m"] += b.speed_m_s * dt
        m["sumo_steps"] += 1

    def _sense(self) -> None:
        """Read the ego's perception after a step; a contact or leaving the road sets the outcome.

        What only the observation and the trace read is added at the end of the decision (:meth:`_complete_perception`);
        with SUMO driving, at once (the ego may leave the simulation in the next SUMO step).
        """
        self.time_s = self.api.simulation.getTime() - self.start_time_s
        self.perception = perception = self.sensor.sense(self.api, self.bicycle, self.time_s)
        if self.sumo_drives:
            self.sensor.complete(self.api, perception)
        if perception.crash_partner:
            self.crash_type, self.crash_sector = perception.crash_type, perception.crash_sector
            self.crash_partner, self.sumo_collision_type = perception.crash_partner, perception.sumo_collision_type
            self._outcome = "crash"
        elif perception.off_road:
            self._outcome = "off_road"

    # ------------------------------------------------------------------ outputs
    def observe(self) -> NDArray[np.float64]:
        cfg, b, perception = self.config, self.bicycle, self.perception
        far, cap = cfg.observation_range_m, cfg.ttc_cap_s
        row = [
            perception.speed_m_s,
            b.accel_m_s2,
            b.steer_rad,
            b.yaw_rate_rad_s,
            perception.lateral_offset_m,
            perception.heading_error_rad,
            perception.curvature_1_m,
            perception.curvature_ahead_1_m,
            perception.speed_limit_m_s,
            min(perception.advisory_speed_m_s, self.params.max_speed_m_s),
            perception.lanes_left,
            perception.lanes_right,
            float(perception.route_lane_change),
            min(perception.route_lane_distance_m, GUIDANCE_RANGE_M),
            perception.junction_distance_m,
            perception.signal_state,
        ]
        for n in perception.neighbours:
            row += [min(n.gap_m, far), n.relative_speed_m_s, min(n.ttc_s, cap)]
        nearby = perception.nearby[:N_NEARBY]
        for car in nearby:
            row += [1.0, car.x_m, car.y_m, car.relative_heading_rad, car.speed_m_s, car.length_m]
        row += [0.0] * (6 * (N_NEARBY - len(nearby)))
        kinds = self._conflict_kinds()
        row += (min(kinds[CROSSING].ttc_s, cap), min(kinds[ONCOMING].ttc_s, cap), min(kinds[FOLLOW].ttc_s, cap))
        observation = np.empty((1, len(row)))
        self._row_packer.pack_into(observation, 0, *row)  # type: ignore[arg-type]  # numpy arrays are buffers
        return observation

    def reward_terms(self) -> NDArray[np.float64]:
        return self._terms

    def outcomes(self) -> list[str | None]:
        return [self._outcome]

    def trace_rows(self) -> list[dict[str, float | int | str]]:
        b, perception, kinds = self.bicycle, self.perception, self._conflict_kinds()
        lead = perception.lead
        nearest = perception.nearby[0] if perception.nearby else None
        return [
            {
                "step": self.step_index,
                "time_s": self.time_s,
                "agent": EGO_ID,
                "x_m": b.front_x_m,
                "y_m": b.front_y_m,
                "heading_rad": math.remainder(math.radians(b.sumo_angle_deg), math.tau),
                "speed_m_s": perception.speed_m_s,
                "acceleration_m_s2": b.accel_m_s2,
                "steering_rad": b.steer_rad,
                "yaw_rate_rad_s": b.yaw_rate_rad_s,
                "jerk_m_s3": self.jerk_m_s3,
                "lateral_offset_m": perception.lateral_offset_m,
                "heading_error_rad": perception.heading_error_rad,
                "lane": perception.lane_id,
                "route_lane": perception.lane_index,
                "route_s_m": perception.s_m,
                "route_lane_change": perception.route_lane_change,
                "lead_gap_m": lead.gap_m,
                "lead_ttc_s": lead.ttc_s,
                "crossing_ttc_s": kinds[CROSSING].ttc_s,
                "oncoming_ttc_s": kinds[ONCOMING].ttc_s,
                "follow_ttc_s": kinds[FOLLOW].ttc_s,
                "nearest_distance_m": nearest.distance_m if nearest else math.inf,
                "nearest_relative_heading_rad": nearest.relative_heading_rad if nearest else 0.0,
                "junction_distance_m": perception.junction_distance_m,
                "signal_state": perception.signal_state,
                "crash_type": self.crash_type,
                **dict(zip(self._action_columns, self.last_action, strict=True)),
            }
        ]

    def episode_metrics(self, agent: int) -> dict[str, float | int | str]:
        m = self.metrics
        steps = max(m["sumo_steps"], 1)
        reason = self.final_reason
        return {
            "duration_s": self.time_s,
            "success": int(reason == "arrived"),
            "collision": int(reason in ("crash", "off_road")),
            "crash_type": self.crash_type,
            "crash_sector": self.crash_sector,
            "crash_partner": self.crash_partner,
            "sumo_collision_type": self.sumo_collision_type,
            "scenario": self.scenario.name,
            "min_ttc_s": m["min_ttc_s"],
            **self.sensor.conflicts.episode_summary(),
            "min_gap_m": m["min_gap_m"],
            "min_distance_m": m["min_distance_m"],
            "mean_speed_m_s": m["sum_speed"] / steps,
            "mean_abs_lateral_offset_m": m["sum_abs_lateral"] / steps,
            "max_abs_yaw_rate_rad_s": m["max_abs_yaw_rate"],
            "max_abs_lateral_accel_m_s2": m["max_abs_lateral_accel"],
            "distance_m": m["distance_m"],
            "route_progress": (self.s_m - self.s_start_m) / max(self.route.length_m - self.s_start_m, 1e-9),
        }

    def render_rgb(self) -> NDArray[np.uint8]:
        from eadrl.envs.road.render import render_top_view

        return render_top_view(self)

    def close(self) -> None:
        self.session.close()
        self.api = None
