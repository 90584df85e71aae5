"""The road navigation task: an ego car driven by the policy through SUMO traffic.

SUMO (libsumo, headless) simulates the traffic; the ego is a kinematic bicycle model
(:mod:`eadrl.envs.road.bicycle`) integrated here and pushed into SUMO every step with ``moveToXY`` (exact pose,
off-road included), so SUMO's drivers react to it and SUMO detects its collisions. SUMO's own safety checks and
lane changing are off for the ego (speed mode 32, lane-change mode 0).

With ``ego_driver="sumo"`` SUMO's own driver models (Krauss car following, LC2013 lane changing, default speed and
lane-change modes) drive the ego on its route instead and the actions are ignored: after every SUMO step the
bicycle's state is read back from SUMO (pose, speed, acceleration and yaw rate from the changes, the road-wheel
angle of a kinematic bicycle turning at that yaw rate), so observations, traces, metrics and crash detection are
the same as for a policy. SUMO's lane changes are instantaneous (no sublane model): the lateral offset jumps by a
lane width in one step. An ego that leaves the simulation at its route's end has arrived.

Action (``action_mode="continuous"``): ``a[0]`` in [-1, 1] is the acceleration command as a fraction of full
throttle (``a > 0``, up to ``max_accel_m_s2``) or full braking (``a < 0``, up to ``max_decel_m_s2``); ``a[1]`` the
steering command as a fraction of the steering limit at the current speed (positive to the left; the limit is the
smaller of the mechanical stop and the tyres' lateral-acceleration limit). ``action_mode="meta"``: one of keep,
left, right, faster, slower (highway-env's ``DiscreteMetaAction``), carried out by a lane-centring and
speed-holding controller through the same bicycle model.

Episodes start from warm traffic: on first use the task runs the traffic for ``warmup_s`` and saves
``n_warm_states`` SUMO states (cached on disk, keyed by the files and settings); every reset reloads one of them
in place with ``simulation.load`` and a seed drawn from the env's generator (bit-reproducible per seed), runs a
seeded few seconds of traffic, and inserts the ego on the route's first edge with room around it.

Termination: ``crash`` (SUMO reports a collision of the ego, or the footprints overlap), ``off_road``,
``arrived`` (within ``arrival_margin_m`` of the route's end), ``timeout`` (``duration_s``, a truncation).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
import operator
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import numpy as np
import traci.constants as tc
from numpy.typing import NDArray

from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.features import BehaviourPartition, Feature, FeatureBins, ObservationLayout
from eadrl.envs.common.geometry import rectangles_overlap
from eadrl.envs.common.task import NavigationTask
from eadrl.envs.road.bicycle import BicycleParams, KinematicBicycle
from eadrl.envs.road.config import DEFAULT_REWARD_WEIGHTS, META_ACTIONS, RoadConfig
from eadrl.envs.road.crash import OFF_ROAD, centre_from_front, classify_crash
from eadrl.envs.road.networks import EGO_VTYPE, VTYPE_FILE, check_sumo_file, read_routes
from eadrl.envs.road.route import LaneInfo, RouteGeometry, lane_table
from eadrl.envs.road.scenarios import Scenario, scenario_choices
from eadrl.envs.road.simulation import SumoSession, sumo_errors

#: neighbour slots of the observation: (name, getNeighbors mode or None for the ego lane, leader?)
NEIGHBOUR_SLOTS: tuple[tuple[str, int | None, bool], ...] = (
    ("left_lead", 2, True),
    ("lead", None, True),
    ("right_lead", 3, True),
    ("left_follow", 0, False),
    ("follow", None, False),
    ("right_follow", 1, False),
)
#: signal state codes of the observation
SIGNAL_NONE, SIGNAL_GREEN, SIGNAL_YELLOW, SIGNAL_RED = 0.0, 1.0, 2.0, 3.0
_SIGNAL_CODE = {
    "G": SIGNAL_GREEN,
    "g": SIGNAL_GREEN,
    "y": SIGNAL_YELLOW,
    "Y": SIGNAL_YELLOW,
    "r": SIGNAL_RED,
    "R": SIGNAL_RED,
    "u": SIGNAL_RED,
}
EGO_ID = "ego"
EGO_ROUTE_ID = "eadrl_ego_route"
#: SUMO options of every run (road.md sec. 7): collisions only on contact, kept in the simulation (``warn``) so the
#: task sees them, also on junctions; no teleporting of stuck vehicles; vehicles that cannot enter within 10 s dropped
SUMO_OPTIONS: tuple[str, ...] = tuple(
    "--collision.action warn --collision.mingap-factor 0 --collision.check-junctions true --time-to-teleport -1 "
    "--max-depart-delay 10 --no-step-log true --duration-log.disable true".split()
)
#: context-subscription radius around the ego: footprint overlap and the nearest car [m]
SENSING_RANGE_M = 50.0
#: gains of the meta-action controller: lateral PD on the target-lane offset (natural frequency 0.8 rad/s, damping
#: 0.9: a 3.5 m lane change in about 4 s) and a proportional speed loop (time constant 1.5 s); our choice
META_LATERAL_OMEGA_RAD_S, META_LATERAL_DAMPING, META_SPEED_GAIN_1_S, META_LATERAL_ACCEL_M_S2 = 0.8, 0.9, 1.0 / 1.5, 3.0


class Neighbour(NamedTuple):
    """One neighbour slot after sensing (``vehicle`` empty when the slot is free)."""

    vehicle: str
    gap_m: float  # bumper to bumper
    relative_speed_m_s: float  # neighbour minus ego
    ttc_s: float  # inf when the gap does not close


NO_NEIGHBOUR = Neighbour("", math.inf, 0.0, math.inf)
_by_distance = operator.itemgetter(1)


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
        routes = read_routes(self.route_file)
        if not route_id:
            names = ", ".join(sorted(routes))
            raise ValueError(f"RoadConfig.route: name the ego's route in {self.route_file}; routes there: {names}")
        if route_id not in routes:
            raise ValueError(
                f"route {route_id!r} is not in {self.route_file}; routes there: {', '.join(sorted(routes)) or 'none'}"
            )
        self.route_id = route_id
        self.route = RouteGeometry(self.net_file, routes[route_id])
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
        self.substeps = round(cfg.decision_interval_s / cfg.step_length_s)
        #: SUMO's driver models drive the ego (``ego_driver="sumo"``)
        self.sumo_drives = cfg.ego_driver == "sumo"
        if cfg.action_mode == "meta":
            self.action_features = (Feature("meta_action", "1", 0.0, 4.0, "0 keep, 1 left, 2 right, 3 faster, 4 slower"),)
        else:
            self.action_features = (
                Feature("acceleration", "1", -1.0, 1.0, f"-1 full braking ({cfg.max_decel_m_s2} m/s^2), +1 full throttle"),
                Feature("steering", "1", -1.0, 1.0, "fraction of the steering limit at the current speed, positive left"),
            )
        self._action_columns = tuple(f"action_{f.name}" for f in self.action_features)
        self.layout = self._build_layout()
        self.partition = self._build_partition()
        self.session = SumoSession(cfg.backend, cfg.gui)  # starts SUMO (and claims libsumo) at the first reset
        self.api: Any = None
        self.scenario: Scenario = Scenario()
        self.time_s = 0.0
        self._warm_paths: dict[float, list[Path]] = {}  # traffic scale -> warm state files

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
                "lateral_offset_m", "m", -2.5, 2.5, "offset of the front-bumper centre from the lane centre, positive left"
            ),
            Feature("heading_error_rad", "rad", -0.5, 0.5, "heading minus the route's direction, positive left"),
            Feature("curvature_1_m", "1/m", -0.02, 0.02, "route curvature at the ego, positive for a left bend"),
            Feature("curvature_ahead_1_m", "1/m", -0.02, 0.02, f"route curvature {cfg.curvature_preview_m:g} m ahead"),
            Feature("speed_limit_m_s", "m/s", 0.0, p.max_speed_m_s, "speed limit of the ego's lane"),
            Feature("lanes_left", "1", 0.0, 3.0, "lanes of the same direction to the left"),
            Feature("lanes_right", "1", 0.0, 3.0, "lanes of the same direction to the right"),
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
            str(VTYPE_FILE),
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
                "TTC DRAC",
                "--device.ssm.file",
                os.devnull,
                "--device.ssm.range",
                f"{cfg.observation_range_m:g}",
                "--device.ssm.trajectories",
                "false",
                "--precision",
                "6",
            ]
        return args

    def warm_states(self, scale: float) -> list[Path]:
        """The cached warm traffic states for traffic ``scale``, built on first use (a few tenths of a second)."""
        cfg = self.config
        paths = self._warm_paths.get(scale)
        if paths is None:
            key = hashlib.sha256()
            for file in (self.net_file, self.route_file, VTYPE_FILE):
                key.update(file.read_bytes())
            settings = (_sumo_version(), scale, cfg.step_length_s, cfg.warmup_s, cfg.n_warm_states, SUMO_OPTIONS)
            key.update(repr(settings).encode())
            directory = _cache_root(cfg.cache_dir) / key.hexdigest()[:20]
            paths = self._warm_paths[scale] = [directory / f"warm_{k}.xml.gz" for k in range(cfg.n_warm_states)]
        if all(p.is_file() for p in paths):
            return paths
        paths[0].parent.mkdir(parents=True, exist_ok=True)
        self.session.load(self.sumo_args(scale, seed=0))
        api = self.session.api
        for k, path in enumerate(paths):
            until = cfg.warmup_s + 20.0 * k
            while api.simulation.getTime() < until - 1e-9:
                api.simulationStep()
            partial = path.with_name(f"{path.name}.{os.getpid()}.tmp.xml.gz")
            api.simulation.saveState(str(partial))
            os.replace(partial, path)  # atomic: parallel workers may build the same states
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
        self.session.load([*self.sumo_args(scale, seed), "--load-state", str(state)])
        self.api = api = self.session.api
        for _ in range(int(rng.integers(0, round(cfg.start_jitter_s / cfg.step_length_s) + 1))):
            api.simulationStep()
        self._insert_ego(rng)
        # Episode time 0 is after one more step, in which the scenario's cars enter the road with the moving ego.
        self.start_time_s = api.simulation.getTime() + cfg.step_length_s
        front_x, front_y = api.vehicle.getPosition(EGO_ID)
        self.bicycle.reset_from_sumo(front_x, front_y, api.vehicle.getAngle(EGO_ID), api.vehicle.getSpeed(EGO_ID))
        self.ego_min_gap_m = float(api.vehicle.getMinGap(EGO_ID))
        api.vehicle.subscribeContext(
            EGO_ID, tc.CMD_GET_VEHICLE_VARIABLE, SENSING_RANGE_M, [tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_LENGTH, tc.VAR_WIDTH]
        )
        # Per-episode state.
        self.step_index = 0
        self._hint = -1
        self._route_edge = ""
        self._min_gaps: dict[str, float] = {}  # vehicle id -> minGap (constant per vehicle)
        self.final_reason: str | None = None
        self.last_action: list[float] = [0.0] * len(self.action_features)
        self._terms = np.zeros((1, len(self.reward_term_names)))
        self.lateral_accel_m_s2 = self.jerk_m_s3 = 0.0
        self.lane_index, self.lane_width_m, self.lateral_offset_m, self.speed_limit_m_s = 0, 3.5, 0.0, 0.0
        self.lanes_left = self.lanes_right = 0.0
        self._fresh_meta = False
        self._outcome: str | None = None
        self._sense()
        self.scenario.setup(self, rng)
        self._advance(0.0, 0.0)
        self._outcome = None  # a contact at the start is found again by the first step
        self.crash_type = self.crash_partner = self.sumo_collision_type = self.crash_sector = ""
        self.s_start_m = self.s_m
        self.target_lane = self.lane_index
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

    # ------------------------------------------------------------------ stepping
    def step(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        if not active[0]:
            return
        cfg = self.config
        self.last_action = actions[0].tolist()
        self._fresh_meta = True
        dt = cfg.step_length_s
        terms, done = [0.0] * len(self.reward_term_names), 0
        for _ in range(self.substeps):
            accel, steer = (0.0, 0.0) if self.sumo_drives else self._commands(self.last_action)
            s_before = self.s_m
            if not self._advance(accel, steer):
                break
            terms = [t + u for t, u in zip(terms, self._step_terms(s_before, dt), strict=True)]
            done += 1
            self._book_metrics(dt)
            if self._outcome is not None:
                break
        self.step_index += 1
        self._terms = np.array([terms]) / max(done, 1)  # the mean over the SUMO steps of the decision
        if self._outcome is None:
            if self.s_m >= self.route.length_m - cfg.arrival_margin_m:
                self._outcome = "arrived"
            elif self.time_s >= cfg.duration_s - 1e-9:
                self._outcome = "timeout"
        if self._outcome in ("crash", "off_road"):
            self._terms[0, self.reward_term_names.index("crash")] = -1.0
            if self._outcome == "off_road":
                self.crash_type = OFF_ROAD
        if self._outcome is not None:
            self.final_reason = self._outcome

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

    def _commands(self, action: list[float]) -> tuple[float, float]:
        """Acceleration [m/s^2] and steering angle [rad] commands of a normalised action."""
        cfg, b = self.config, self.bicycle
        if cfg.action_mode == "continuous":
            throttle, steering = action
            accel = throttle * (cfg.max_accel_m_s2 if throttle >= 0.0 else cfg.max_decel_m_s2)
            return accel, steering * b.steer_limit_rad(b.speed_m_s)
        return self._meta_commands(round((action[0] + 1.0) * 2.0), b.speed_m_s)

    def _meta_commands(self, meta: int, speed: float) -> tuple[float, float]:
        """Controller of the meta actions: lane centring on the target lane (:meth:`lane_centring_steer_rad`), P control
        of the target speed."""
        cfg, p, route = self.config, self.params, self.route
        edge = route.edges[route.locate(self.s_m)[0]]
        self.target_lane = min(self.target_lane, route.n_lanes[edge] - 1)
        if self._fresh_meta:
            name = META_ACTIONS[meta]
            if name in ("left", "right"):
                self.target_lane = min(max(self.target_lane + (1 if name == "left" else -1), 0), route.n_lanes[edge] - 1)
            elif name in ("faster", "slower"):
                step = cfg.meta_speed_step_m_s if name == "faster" else -cfg.meta_speed_step_m_s
                self.meta_speed_m_s = min(max(self.meta_speed_m_s + step, 0.0), p.max_speed_m_s)
            self._fresh_meta = False
        accel = META_SPEED_GAIN_1_S * (min(self.meta_speed_m_s, self.speed_limit_m_s * 1.1) - speed)
        return accel, self.lane_centring_steer_rad(edge, self.target_lane)

    def lane_centring_steer_rad(self, edge: str, lane: int) -> float:
        """Steering angle [rad] of the lane-centring law towards ``lane`` of route edge ``edge``.

        A PD law on the lateral error sets a lateral acceleration (capped at ``META_LATERAL_ACCEL_M_S2``), added to
        the route's curvature; the steering angle is the bicycle's for that path curvature. The error is taken in the
        route's frame (SUMO's lane mapping is ambiguous inside junctions): the offset from the route's reference
        lane minus ``lane``'s offset from it, lanes counted from the right on ``edge`` (the route edge at the ego's
        arc length, the next edge inside a junction).

        :param edge: the route edge at the ego's arc length
        :param lane: the lane index on ``edge`` to centre on
        """
        p, route = self.params, self.route
        error = self.route_lateral_m - (lane - route.reference_lane[edge]) * self.lane_width_m
        front_speed, front_direction = self.bicycle.front_velocity()  # the lateral offset is measured at the front bumper
        lateral_speed = front_speed * math.sin(front_direction - route.at(route.heading_list, self.s_m))
        omega = META_LATERAL_OMEGA_RAD_S
        lateral_accel = -(omega**2) * error - 2.0 * META_LATERAL_DAMPING * omega * lateral_speed
        lateral_accel = max(-META_LATERAL_ACCEL_M_S2, min(META_LATERAL_ACCEL_M_S2, lateral_accel))
        curvature = lateral_accel / max(self.bicycle.speed_m_s, 1.0) ** 2 + self.curvature_1_m
        return math.atan(p.wheelbase_m * curvature)

    def _step_terms(self, s_before: float, dt: float) -> tuple[float, ...]:
        """Unweighted reward terms of one SUMO step (the crash term is set per decision)."""
        cfg = self.config
        target = max(min(cfg.target_speed_m_s, self.speed_limit_m_s), 0.1)
        along = (self.s_m - s_before) / dt
        progress = max(-1.0, 1.0 - abs(along - target) / target)
        half_width = 0.5 * self.lane_width_m
        lane_keeping = -min((self.lateral_offset_m / half_width) ** 2, 1.0) if self.lane_id else -1.0
        speed = self.bicycle.speed_m_s
        excess_lateral = self.lateral_accel_m_s2 - speed * speed * self.curvature_1_m
        comfort = -min((self.bicycle.accel_m_s2**2 + excess_lateral**2) / cfg.comfort_accel_m_s2**2, 1.0)
        jerk = -min((self.jerk_m_s3 / cfg.comfort_jerk_m_s3) ** 2, 1.0)
        lead = self.neighbours[1]
        headway = lead.gap_m / speed if speed > 0.1 else math.inf
        danger = max(0.0, 1.0 - lead.ttc_s / cfg.safe_ttc_s, 1.0 - headway / cfg.safe_headway_s)
        return progress, lane_keeping, comfort, jerk, -min(danger, 1.0), 0.0

    def _book_metrics(self, dt: float) -> None:
        m, b = self.metrics, self.bicycle
        lead = self.neighbours[1]
        m["min_ttc_s"] = min(m["min_ttc_s"], lead.ttc_s)
        m["min_gap_m"] = min(m["min_gap_m"], lead.gap_m)
        m["min_distance_m"] = min(m["min_distance_m"], self.nearest_distance_m)
        m["sum_speed"] += b.speed_m_s
        m["sum_abs_lateral"] += abs(self.lateral_offset_m)
        m["max_abs_yaw_rate"] = max(m["max_abs_yaw_rate"], abs(b.yaw_rate_rad_s))
        m["max_abs_lateral_accel"] = max(m["max_abs_lateral_accel"], abs(self.lateral_accel_m_s2))
        m["distance_m"] += b.speed_m_s * dt
        m["sumo_steps"] += 1

    # ------------------------------------------------------------------ sensing
    def _sense(self) -> None:
        """Read the ego's surroundings from SUMO after a step and detect crash / off-road."""
        cfg, api, b, route = self.config, self.api, self.bicycle, self.route
        vehicle = api.vehicle
        self.time_s = api.simulation.getTime() - self.start_time_s
        self.s_m, self.route_lateral_m, self._hint = route.project(b.front_x_m, b.front_y_m, self._hint)
        self.heading_error_rad = math.remainder(b.heading_rad - route.at(route.heading_list, self.s_m), math.tau)
        self.curvature_1_m = route.at(route.curvature_list, self.s_m)
        self.curvature_ahead_1_m = route.at(route.curvature_list, self.s_m + cfg.curvature_preview_m)
        self.speed_m_s = speed = b.speed_m_s
        self.lane_id = vehicle.getLaneID(EGO_ID)
        info = self.lanes.get(self.lane_id)
        off_road = info is None
        if info is not None:
            self.lane_index = info.index
            self.lane_width_m = info.width_m
            self.lateral_offset_m = vehicle.getLateralLanePosition(EGO_ID)
            self.speed_limit_m_s = info.speed_limit_m_s
            half = 0.5 * info.width_m
            if not self.lane_id.startswith(":"):
                off_road = (info.index == 0 and self.lateral_offset_m < -half) or (
                    info.index == info.n_lanes - 1 and self.lateral_offset_m > half and not info.opposite_on_left
                )
                self._keep_route(vehicle)
            self.lanes_left = float(info.n_lanes - 1 - info.index)
            self.lanes_right = float(info.index)
        # Neighbours along the lanes.
        far = cfg.observation_range_m
        neighbours = []
        for _, mode, leads in NEIGHBOUR_SLOTS:
            if mode is None:
                found = vehicle.getLeader(EGO_ID, far) if leads else vehicle.getFollower(EGO_ID, far)
                if not found or not found[0]:  # TraCI: None, libsumo: ("", -1)
                    neighbours.append(NO_NEIGHBOUR)
                    continue
                other, distance = found
            else:
                # mode bit 0: right side; no query towards a side without a lane
                pairs = vehicle.getNeighbors(EGO_ID, mode) if (self.lanes_right if mode & 1 else self.lanes_left) else ()
                if not pairs:
                    neighbours.append(NO_NEIGHBOUR)
                    continue
                other, distance = pairs[0] if len(pairs) == 1 else min(pairs, key=_by_distance)
            other_speed = vehicle.getSpeed(other)
            if leads:
                gap = distance + self.ego_min_gap_m
            else:
                min_gap = self._min_gaps.get(other)
                if min_gap is None:
                    min_gap = self._min_gaps[other] = vehicle.getMinGap(other)
                gap = distance + min_gap
            closing = speed - other_speed if leads else other_speed - speed
            ttc = 0.0 if gap <= 0.0 else gap / closing if closing > 0.0 else math.inf
            neighbours.append(Neighbour(other, gap, other_speed - speed, ttc))
        self.neighbours = neighbours
        # Junction ahead and its signal.
        junction = route.next_junction(self.s_m)
        self.junction_distance_m = cfg.junction_range_m
        self.signal_state = SIGNAL_NONE
        if junction is not None:
            distance = max(junction.entry_s_m - self.s_m, 0.0)
            self.junction_distance_m = min(distance, cfg.junction_range_m)
            if junction.tls and distance <= cfg.junction_range_m:
                link = junction.link_by_lane.get(self.lane_index, next(iter(junction.link_by_lane.values()), -1))
                if link >= 0:
                    self.signal_state = _SIGNAL_CODE.get(
                        api.trafficlight.getRedYellowGreenState(junction.tls)[link], SIGNAL_NONE
                    )
        self._detect_contact(off_road)

    def _keep_route(self, vehicle: Any) -> None:
        """Give the ego its route back when ``moveToXY`` replaced it (after leaving the route's lanes)."""
        edge = self.lane_id.rsplit("_", 1)[0]
        if edge == self._route_edge:
            return
        self._route_edge = edge
        if edge in self.route.edges:
            remaining = self.route.edges[self.route.edges.index(edge) :]
            if tuple(vehicle.getRoute(EGO_ID))[vehicle.getRouteIndex(EGO_ID) :] != remaining:
                vehicle.setRoute(EGO_ID, list(remaining))

    def _detect_contact(self, off_road: bool) -> None:
        """Crash: SUMO reports a collision of the ego, or its footprint overlaps another car's; typed from geometry."""
        api, b, p = self.api, self.bicycle, self.params
        ego_xy = (b.x_m, b.y_m)
        poses: dict[str, tuple[tuple[float, float], float, float, float]] = {}
        self.nearest_distance_m = math.inf
        self.nearest_relative_heading_rad = 0.0
        touching: list[tuple[float, str]] = []
        reach = 0.5 * math.hypot(p.length_m, p.width_m)
        for vid, values in (api.vehicle.getContextSubscriptionResults(EGO_ID) or {}).items():
            if vid == EGO_ID:
                continue
            heading = math.radians(90.0 - values[tc.VAR_ANGLE])
            length, width = values[tc.VAR_LENGTH], values[tc.VAR_WIDTH]
            front_x, front_y = values[tc.VAR_POSITION]
            centre = centre_from_front(front_x, front_y, heading, length)
            poses[vid] = (centre, heading, length, width)
            distance = math.hypot(centre[0] - ego_xy[0], centre[1] - ego_xy[1])
            if distance < self.nearest_distance_m:
                self.nearest_distance_m = distance
                self.nearest_relative_heading_rad = math.remainder(heading - b.heading_rad, math.tau)
            if distance <= reach + 0.5 * math.hypot(length, width) and rectangles_overlap(
                ego_xy, b.heading_rad, p.length_m, p.width_m, centre, heading, length, width
            ):
                touching.append((distance, vid))
        reported = []
        if api.simulation.getCollidingVehiclesNumber():
            reported = [c for c in api.simulation.getCollisions() if EGO_ID in (c.collider, c.victim)]
        if not touching and not reported:
            if off_road:
                self._outcome = "off_road"
            return
        if touching:
            partner = min(touching)[1]
        else:
            partner = reported[0].victim if reported[0].collider == EGO_ID else reported[0].collider
        if partner not in poses:  # reported by SUMO but outside the context radius: read its pose
            heading = math.radians(90.0 - api.vehicle.getAngle(partner))
            length = api.vehicle.getLength(partner)
            front_x, front_y = api.vehicle.getPosition(partner)
            centre = centre_from_front(front_x, front_y, heading, length)
            poses[partner] = (centre, heading, length, api.vehicle.getWidth(partner))
        centre, heading, _, _ = poses[partner]
        self.crash_type, self.crash_sector = classify_crash(ego_xy, b.heading_rad, p.length_m, p.width_m, centre, heading)
        self.crash_partner = partner
        self.sumo_collision_type = next((c.type for c in reported if partner in (c.collider, c.victim)), "")
        self._outcome = "crash"

    # ------------------------------------------------------------------ outputs
    def observe(self) -> NDArray[np.float64]:
        cfg, b = self.config, self.bicycle
        far, cap = cfg.observation_range_m, cfg.ttc_cap_s
        row = [
            self.speed_m_s,
            b.accel_m_s2,
            b.steer_rad,
            b.yaw_rate_rad_s,
            self.lateral_offset_m,
            self.heading_error_rad,
            self.curvature_1_m,
            self.curvature_ahead_1_m,
            self.speed_limit_m_s,
            self.lanes_left,
            self.lanes_right,
            self.junction_distance_m,
            self.signal_state,
        ]
        for n in self.neighbours:
            row += [min(n.gap_m, far), n.relative_speed_m_s, min(n.ttc_s, cap)]
        return np.array([row])

    def reward_terms(self) -> NDArray[np.float64]:
        return self._terms

    def outcomes(self) -> list[str | None]:
        return [self._outcome]

    def trace_rows(self) -> list[dict[str, float | int | str]]:
        b = self.bicycle
        lead = self.neighbours[1]
        return [
            {
                "step": self.step_index,
                "time_s": self.time_s,
                "agent": EGO_ID,
                "x_m": b.front_x_m,
                "y_m": b.front_y_m,
                "heading_rad": math.remainder(math.radians(b.sumo_angle_deg), math.tau),
                "speed_m_s": self.speed_m_s,
                "acceleration_m_s2": b.accel_m_s2,
                "steering_rad": b.steer_rad,
                "yaw_rate_rad_s": b.yaw_rate_rad_s,
                "jerk_m_s3": self.jerk_m_s3,
                "lateral_offset_m": self.lateral_offset_m,
                "heading_error_rad": self.heading_error_rad,
                "lane": self.lane_id,
                "route_s_m": self.s_m,
                "lead_gap_m": lead.gap_m,
                "lead_ttc_s": lead.ttc_s,
                "nearest_distance_m": self.nearest_distance_m,
                "nearest_relative_heading_rad": self.nearest_relative_heading_rad,
                "junction_distance_m": self.junction_distance_m,
                "signal_state": self.signal_state,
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


def _sumo_version() -> str:
    try:
        return importlib.metadata.version("eclipse-sumo")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _cache_root(configured: str) -> Path:
    if configured:
        return Path(configured)
    if os.environ.get("EADRL_CACHE_DIR"):
        return Path(os.environ["EADRL_CACHE_DIR"]) / "road"
    return Path.home() / ".cache" / "eadrl" / "road"
