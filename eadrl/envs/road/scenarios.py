"""Named, seeded adverse scenarios: scripted vehicles that put the ego in a known kind of danger.

Each scenario is set up right after the ego enters the road and updated before every SUMO step. Its scripted
vehicle (id ``adversary``) has SUMO's safety checks and lane changing turned off while it does its manoeuvre, so it
really cuts in, brakes or runs the light; every number that shapes the danger is drawn from the episode's seeded
generator, so a seed gives the same scenario again.

The adversary stays physical: its speed mode keeps SUMO's limits on acceleration and deceleration (speed mode
38: all checks off but bits 1 and 2, TraCI ``Change_Vehicle_State``), so a speed command is reached at the vehicle
type's ``accel`` / ``decel`` (``sumo_nets/vtypes.add.xml``: car 2.6 / 4.5 m/s^2); the hard-braking leader raises its
own ``decel`` to the drawn 6-8 m/s^2, within its type's ``emergencyDecel`` (9 m/s^2). Its lane change, like every
SUMO vehicle's, takes 3-4 s: the task runs SUMO with ``--lanechange.duration 3``
(:data:`~eadrl.envs.road.simulation.SUMO_OPTIONS`; the type's ``maxSpeedLat``, 1 m/s by default, also caps the
lateral speed); without that option a lane change is a jump of a lane width in one step.

* ``cut_in``: a faster car in an adjacent lane overtakes and changes into the ego's lane 3-10 m ahead, braking at
  3-4.5 m/s^2 to 70-95 % of the ego's speed as it changes.
* ``hard_braking``: a leader 15-35 m ahead brakes at 6-8 m/s^2 to a standstill after 1-4 s, stands 5 s, drives on.
* ``red_light_runner``: at the first signalised junction ahead, the ego's approach gets green and a cross-traffic
  car ignores its red light. Its speed is adjusted every step (within its limits and 0.3-1.6 times its lane's
  limit) so that its front bumper reaches the conflict point -- where its path crosses the line the ego drives
  on, the ego's reference line shifted to the ego's lateral position -- 0-0.3 s before the ego's front bumper if
  the ego holds its speed, until it is committed (2 s before the conflict point); then it holds its speed, so an
  ego that brakes in time lets it pass, and one that does not hits its side or is hit at its front corner.
* ``slow_truck_bend``: a truck at 6-11 m/s in the ego's lane at the start of the next bend.
* ``dense``: 2.5 times the network's traffic.

``adverse`` draws one of the five per episode (among those the route supports).

Limit (straddling ego): without SUMO's sublane model every SUMO vehicle occupies exactly one lane, and the freely
moved ego is mapped onto one lane too (the one ``moveToXY`` matches its front bumper to). An ego over a lane line
therefore does not exist for SUMO's drivers in the other lane: they neither brake for it nor avoid it, and may drive
into its side. The task still sees such contacts (footprint overlap) and types them. What would lift it: the
sublane model (``--lateral-resolution``, e.g. 0.8 m), in which vehicles occupy the sublanes they cover, at about 5
times the cost per step (road.md sec. 2.3; about 10 times in a check on the highway network). The task's continuous
lane changing (``--lanechange.duration``) lifts it only in part: SUMO then also gives the ego a "shadow" in the lane its body
reaches into, and a faster follower in that lane braked for an ego driving on the lane line in 7 of 11 seeded
highway episodes (0 of 11 without the option) and drove into it in the others.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
from shapely.geometry import LineString, Point

from eadrl.envs.road.networks import CAR_VTYPE, TRUCK_VTYPE
from eadrl.envs.road.route import RouteGeometry, load_net

ADVERSARY = "adversary"
#: speed mode of a scripted adversary: every check off (32) but "regard maximum acceleration" (bit 1, 2) and "regard
#: maximum deceleration" (bit 2, 4); SUMO's default speed mode; lane-change modes: no own changes, SUMO's default
#: (TraCI docs, Change_Vehicle_State)
_SCRIPTED_SPEED_MODE, _DEFAULT_SPEED_MODE, _NO_LANE_CHANGES, _DEFAULT_LANE_CHANGE_MODE = 32 | 2 | 4, 31, 0, 1621
#: curvature above which the route counts as bending (radius under 1.5 km) [1/m]
BEND_CURVATURE_1_M = 1.0 / 1500.0


class SimulationView(Protocol):
    """What the scenarios and the top view read of the task they work for (:class:`~eadrl.envs.road.task.RoadTask`
    is one): the simulation, the ego's route and id, the episode time."""

    @property
    def api(self) -> Any:
        """The running simulation's SUMO API (the libsumo module or a TraCI connection), None before the first reset."""

    @property
    def route(self) -> RouteGeometry:
        """The ego's route."""

    @property
    def net_file(self) -> str | Path:
        """The network's ``.net.xml``."""

    @property
    def ego_id(self) -> str:
        """SUMO id of the ego."""

    @property
    def time_s(self) -> float:
        """Episode time [s]."""


class ScenarioHost(SimulationView, Protocol):
    """What a scenario reads of the task it runs in, besides the :class:`SimulationView`: where the ego is."""

    @property
    def s_m(self) -> float:
        """Arc length of the ego's front bumper along the route [m]."""

    @property
    def lane_index(self) -> int:
        """Lane index of the ego on its edge (0 = rightmost)."""

    @property
    def speed_m_s(self) -> float:
        """Ego speed [m/s]."""


class Scenario:
    """A scenario without scripted vehicles (plain traffic); base class of the adverse ones."""

    name: ClassVar[str] = "none"
    #: multiplier of the traffic demand
    traffic_scale: ClassVar[float] = 1.0

    def supports(self, route: RouteGeometry) -> str:
        """Why ``route`` cannot host this scenario, or "" if it can."""
        return ""

    def setup(self, task: ScenarioHost, rng: np.random.Generator) -> None:
        """Place the scripted vehicles (called once the ego is on the road)."""

    def update(self, task: ScenarioHost) -> None:
        """Trigger manoeuvres (called before every SUMO step, with the task's state of the last step)."""


class Dense(Scenario):
    name = "dense"
    traffic_scale = 2.5


def _clear(task: ScenarioHost, lane_id: str, lo_m: float, hi_m: float) -> None:
    """Remove the vehicles (other than the ego) overlapping positions [lo, hi] of a lane."""
    vehicle = task.api.vehicle
    for vid in task.api.lane.getLastStepVehicleIDs(lane_id):
        if vid == task.ego_id:
            continue
        front = vehicle.getLanePosition(vid)
        if front >= lo_m and front - vehicle.getLength(vid) <= hi_m:
            vehicle.remove(vid)


def _spawn(
    task: ScenarioHost,
    edges: tuple[str, ...],
    type_id: str,
    lane_index: int,
    position_m: float,
    speed_m_s: float,
    free: bool = True,
) -> None:
    """Insert the adversary now on ``edges[0]`` at a lane position, driving ``speed_m_s``.

    :param free: turn its safety checks (but not its acceleration and deceleration limits) and lane changes off
    """
    api = task.api
    lane_id = f"{edges[0]}_{lane_index}"
    position = float(np.clip(position_m, 0.0, api.lane.getLength(lane_id) - 0.1))
    api.route.add(f"{ADVERSARY}_route", list(edges))
    api.vehicle.add(
        ADVERSARY,
        f"{ADVERSARY}_route",
        type_id,
        depart="now",
        departLane=str(lane_index),
        departPos=f"{position:.2f}",
        departSpeed=f"{speed_m_s:.2f}",
    )
    api.vehicle.moveTo(ADVERSARY, lane_id, position)
    api.vehicle.setLaneChangeMode(ADVERSARY, _NO_LANE_CHANGES)
    if free:
        api.vehicle.setSpeedMode(ADVERSARY, _SCRIPTED_SPEED_MODE)
    api.vehicle.setSpeed(ADVERSARY, speed_m_s)


def _brake_at(task: ScenarioHost, type_id: str, decel_m_s2: float, speed_m_s: float) -> float:
    """Slow the adversary to ``speed_m_s`` at ``decel_m_s2`` (capped by its type's emergency deceleration).

    With the scripted speed mode SUMO brakes at the vehicle's own ``decel``: it is set to the wanted value.

    :return: the deceleration used [m/s^2]
    """
    vehicle = task.api.vehicle
    decel = min(decel_m_s2, float(task.api.vehicletype.getEmergencyDecel(type_id)))
    vehicle.setDecel(ADVERSARY, decel)
    vehicle.setSpeed(ADVERSARY, speed_m_s)
    return decel


def _release(task: ScenarioHost, type_id: str) -> None:
    """Hand the adversary back to SUMO's driver model (with its type's deceleration)."""
    api = task.api
    if ADVERSARY in api.vehicle.getIDList():
        api.vehicle.setDecel(ADVERSARY, float(api.vehicletype.getDecel(type_id)))
        api.vehicle.setSpeedMode(ADVERSARY, _DEFAULT_SPEED_MODE)
        api.vehicle.setLaneChangeMode(ADVERSARY, _DEFAULT_LANE_CHANGE_MODE)
        api.vehicle.setSpeed(ADVERSARY, -1.0)


def _ego_place(task: ScenarioHost) -> tuple[int, str, float]:
    """Route edge index, edge id and position along it [m] of the ego's front bumper."""
    edge_index, position = task.route.locate(task.s_m)
    return edge_index, task.route.edges[edge_index], position


class CutIn(Scenario):
    name = "cut_in"
    #: how long SUMO keeps trying the lane change [s] (longer than a continuous lane change takes)
    change_request_s: ClassVar[float] = 10.0

    def supports(self, route: RouteGeometry) -> str:
        return "" if route.n_lanes[route.edges[0]] >= 2 else "a cut-in needs at least two lanes on the route's first edge"

    def setup(self, task: ScenarioHost, rng: np.random.Generator) -> None:
        edge_index, edge, position = _ego_place(task)
        lane = task.lane_index
        sides = [lane + d for d in (1, -1) if 0 <= lane + d < task.route.n_lanes[edge]]
        self.from_lane = int(sides[int(rng.integers(len(sides)))])
        self.to_lane = lane
        self.gap_m = float(rng.uniform(3.0, 10.0))
        self.after_speed_factor = float(rng.uniform(0.7, 0.95))
        speed = task.speed_m_s + float(rng.uniform(3.0, 6.0))
        start = position - float(rng.uniform(5.0, 15.0))
        #: deceleration of the braking that starts with the lane change (up to the car's ``decel``) [m/s^2]
        self.decel_m_s2 = min(float(rng.uniform(3.0, 4.5)), float(task.api.vehicletype.getDecel(CAR_VTYPE)))
        _clear(task, f"{edge}_{self.from_lane}", start - 10.0, start + 80.0)
        _spawn(task, task.route.edges[edge_index:], CAR_VTYPE, self.from_lane, start, speed)
        self.deadline_s = task.time_s + 15.0
        self.done = False
        self._hint = -1

    def update(self, task: ScenarioHost) -> None:
        if self.done or ADVERSARY not in task.api.vehicle.getIDList():
            return
        vehicle = task.api.vehicle
        x, y = vehicle.getPosition(ADVERSARY)
        s_adv, _, self._hint = task.route.project(x, y, self._hint)
        gap = s_adv - vehicle.getLength(ADVERSARY) - task.s_m
        if gap >= self.gap_m and vehicle.getLaneIndex(ADVERSARY) == self.from_lane:
            vehicle.changeLane(ADVERSARY, self.to_lane, self.change_request_s)
            _brake_at(task, CAR_VTYPE, self.decel_m_s2, max(task.speed_m_s * self.after_speed_factor, 1.0))
            self.done = True
        elif task.time_s > self.deadline_s:
            _release(task, CAR_VTYPE)
            self.done = True


class HardBraking(Scenario):
    name = "hard_braking"

    def setup(self, task: ScenarioHost, rng: np.random.Generator) -> None:
        edge_index, edge, position = _ego_place(task)
        gap = float(rng.uniform(15.0, 35.0))
        front = position + gap + 4.5  # a 4.5 m car
        lane_id = f"{edge}_{task.lane_index}"
        _clear(task, lane_id, position + 0.1, front + 30.0)
        _spawn(task, task.route.edges[edge_index:], CAR_VTYPE, task.lane_index, front, max(task.speed_m_s, 5.0))
        self.brake_time_s = task.time_s + float(rng.uniform(1.0, 4.0))
        self.decel_m_s2 = float(rng.uniform(6.0, 8.0))
        self.release_time_s = np.inf
        self.braking = False

    def update(self, task: ScenarioHost) -> None:
        if ADVERSARY not in task.api.vehicle.getIDList():
            return
        if not self.braking and task.time_s >= self.brake_time_s:
            speed = task.api.vehicle.getSpeed(ADVERSARY)
            self.decel_m_s2 = _brake_at(task, CAR_VTYPE, self.decel_m_s2, 0.0)
            self.braking = True
            self.release_time_s = task.time_s + speed / self.decel_m_s2 + 5.0  # stands 5 s, then drives on
        elif self.braking and task.time_s >= self.release_time_s:
            _release(task, CAR_VTYPE)
            self.release_time_s = np.inf


class RedLightRunner(Scenario):
    name = "red_light_runner"
    #: the runner stops adapting its speed this long before its front bumper reaches the conflict point [s]
    commit_s: ClassVar[float] = 2.0
    #: range of the runner's speed while it times its arrival, as multiples of its lane's speed limit
    speed_range: ClassVar[tuple[float, float]] = (0.3, 1.6)

    def supports(self, route: RouteGeometry) -> str:
        return "" if any(j.tls for j in route.junctions) else "a red-light runner needs a signalised junction on the route"

    def setup(self, task: ScenarioHost, rng: np.random.Generator) -> None:
        route = task.route
        ahead = [j for j in route.junctions if j.tls and j.entry_s_m > task.s_m + 30.0]
        self.junction = ahead[0] if ahead else None
        self.trigger_eta_s = float(rng.uniform(5.0, 7.0))
        #: the runner's front bumper is timed to reach the conflict point this long before the ego's [s]
        self.lead_s = float(rng.uniform(0.0, 0.3))
        self.speed_factor = float(rng.uniform(0.9, 1.15))
        self.choice = float(rng.random())
        self.state = "waiting"
        #: where the runner's path crosses the ego's reference line [m], its arc length along the ego's route [m]
        self.conflict_xy: tuple[float, float] | None = None
        self.conflict_s_m = math.nan
        self.committed = False
        #: the edge the runner comes from
        self.runner_from = ""
        self._path: LineString | None = None
        self._route_line: LineString | None = None
        self._conflict_path_m = math.nan
        self._hint = -1
        self._speed_bounds = (0.0, 0.0)

    def _cross_approaches(self, task: ScenarioHost) -> list[tuple[str, str]]:
        """(incoming, outgoing) edges crossing the ego's path straight at the junction."""
        assert self.junction is not None
        net = load_net(task.net_file)
        ego_in = net.getEdge(self.junction.incoming_edge)
        ego_heading = _end_heading(ego_in)
        pairs = []
        for incoming in net.getNode(self.junction.node).getIncoming():
            if incoming.getID().startswith(":") or incoming is ego_in:
                continue
            difference = abs((_end_heading(incoming) - ego_heading + np.pi) % (2 * np.pi) - np.pi)
            if abs(difference - np.pi / 2) > np.pi / 6:
                continue
            for outgoing, connections in incoming.getOutgoing().items():
                if any(c.getDirection() == "s" for c in connections):
                    pairs.append((incoming.getID(), outgoing.getID()))
        return sorted(pairs)

    def runner_path(self, task: ScenarioHost, incoming: str, outgoing: str) -> LineString | None:
        """The runner's path: lane 0 of ``incoming``, the junction's internal lanes and the lane of ``outgoing`` it
        leads to (None if lane 0 has no connection to ``outgoing``)."""
        net = load_net(task.net_file)
        lane = net.getLane(f"{incoming}_0")
        straight = [c for c in lane.getOutgoing() if c.getTo().getID() == outgoing]
        if not straight:
            return None
        points = list(lane.getShape())
        via = straight[0].getViaLaneID()
        while via:
            internal = net.getLane(via)
            points += internal.getShape()
            following = internal.getOutgoing()
            via = following[0].getViaLaneID() if following else ""
        points += straight[0].getToLane().getShape()
        return LineString(_drop_repeats(points))

    def conflict(self, task: ScenarioHost, lateral_m: float = 0.0) -> tuple[float, float, Point] | None:
        """Where the runner's path crosses the line ``lateral_m`` to the left of the ego's reference line.

        :return: (arc length of the conflict point along the runner's path [m], along the ego's route [m], the
            point), or None if they do not cross near the junction
        """
        if self._path is None or self._route_line is None:
            return None
        line = self._route_line if abs(lateral_m) < 1e-3 else self._route_line.offset_curve(lateral_m)
        crossing = self._path.intersection(line)
        geoms = [crossing] if isinstance(crossing, Point) else list(getattr(crossing, "geoms", ()))
        points = [g for g in geoms if isinstance(g, Point)]
        if not points:
            return None
        point = min(points, key=self._path.project)  # the first crossing along the runner's path
        return float(self._path.project(point)), task.route.project(point.x, point.y)[0], point

    def _locate_conflict(self, task: ScenarioHost) -> bool:
        """Update the conflict point for the ego's lateral position now; False if there is none."""
        x, y = task.api.vehicle.getPosition(task.ego_id)  # the ego's front bumper
        _, lateral, self._hint = task.route.project(x, y, self._hint)
        found = self.conflict(task, lateral)
        if found is None:
            return False
        self._conflict_path_m, self.conflict_s_m, point = found
        self.conflict_xy = (point.x, point.y)
        return True

    def runner_to_go_m(self, task: ScenarioHost) -> float:
        """Distance of the runner's front bumper before the conflict point along its path (negative past it) [m]."""
        if self._path is None or ADVERSARY not in task.api.vehicle.getIDList():
            return math.nan
        x, y = task.api.vehicle.getPosition(ADVERSARY)
        return self._conflict_path_m - float(self._path.project(Point(x, y)))

    def ego_eta_s(self, task: ScenarioHost) -> float:
        """When the ego's front bumper reaches the conflict point if it holds its speed [s from now]."""
        return (self.conflict_s_m - task.s_m) / max(task.speed_m_s, 0.5)

    def update(self, task: ScenarioHost) -> None:
        if self.junction is None or self.state == "done":
            return
        distance = self.junction.entry_s_m - task.s_m
        if self.state == "waiting" and distance <= self.trigger_eta_s * max(task.speed_m_s, 5.0):
            self._start(task)
        elif self.state == "running":
            if task.s_m > self.junction.exit_s_m + 20.0:
                task.api.trafficlight.setProgram(self.junction.tls, "0")
                _release(task, CAR_VTYPE)
                self.state = "done"
            elif not self.committed and ADVERSARY in task.api.vehicle.getIDList():
                self._time_arrival(task)

    def _start(self, task: ScenarioHost) -> None:
        """Switch the signals and insert the runner where it reaches the conflict point on time at its speed."""
        junction, api, route = self.junction, task.api, task.route
        assert junction is not None
        pairs = self._cross_approaches(task)
        if pairs:
            incoming, outgoing = pairs[int(self.choice * len(pairs))]
            self.runner_from = incoming
            self._path = self.runner_path(task, incoming, outgoing)
            near = (route.s_m >= junction.entry_s_m - 15.0) & (route.s_m <= junction.exit_s_m + 15.0)
            self._route_line = LineString(np.column_stack((route.x_m[near], route.y_m[near])))
        if not pairs or not self._locate_conflict(task):
            self.state = "done"
            return
        # Green for the ego's approach, red for everyone else, until the ego has crossed.
        links = api.trafficlight.getControlledLinks(junction.tls)
        state = "".join("G" if link and link[0][0].rsplit("_", 1)[0] == junction.incoming_edge else "r" for link in links)
        api.trafficlight.setRedYellowGreenState(junction.tls, state)
        lane_id = f"{incoming}_0"
        limit = float(api.lane.getMaxSpeed(lane_id))
        self._speed_bounds = (self.speed_range[0] * limit, self.speed_range[1] * limit)
        speed = limit * self.speed_factor
        start = self._conflict_path_m - speed * (self.ego_eta_s(task) - self.lead_s)
        _clear(task, lane_id, start - 10.0, api.lane.getLength(lane_id))
        _spawn(task, (incoming, outgoing), CAR_VTYPE, 0, start, speed)
        self.state = "running"

    def _time_arrival(self, task: ScenarioHost) -> None:
        """Set the speed that brings the runner to the conflict point ``lead_s`` before the ego (or commit to it)."""
        vehicle = task.api.vehicle
        self._locate_conflict(task)  # the ego may have moved sideways
        to_go = self.runner_to_go_m(task)
        speed = float(vehicle.getSpeed(ADVERSARY))
        if to_go <= self.commit_s * max(speed, 0.1):
            vehicle.setSpeed(ADVERSARY, speed)  # committed: holds its speed through the junction
            self.committed = True
            return
        remaining = self.ego_eta_s(task) - self.lead_s
        lo, hi = self._speed_bounds
        vehicle.setSpeed(ADVERSARY, float(np.clip(to_go / max(remaining, 0.1), lo, hi)))


class SlowTruckBend(Scenario):
    name = "slow_truck_bend"

    def supports(self, route: RouteGeometry) -> str:
        bending = np.abs(route.curvature_1_m) > BEND_CURVATURE_1_M
        return "" if bending.any() else "a slow truck on a bend needs a bend (radius under 1.5 km) on the route"

    def setup(self, task: ScenarioHost, rng: np.random.Generator) -> None:
        route = task.route
        ahead = np.flatnonzero((np.abs(route.curvature_1_m) > BEND_CURVATURE_1_M) & (route.s_m > task.s_m + 80.0))
        if ahead.size == 0:  # the ego starts after the last bend: no truck
            return
        s_truck = float(route.s_m[ahead[0]]) + float(rng.uniform(-20.0, 60.0))
        edge_index, position = route.locate(s_truck)
        edge = route.edges[edge_index]
        lane = min(task.lane_index, route.n_lanes[edge] - 1)
        _clear(task, f"{edge}_{lane}", position - 15.0, position + 40.0)
        _spawn(task, route.edges[edge_index:], TRUCK_VTYPE, lane, position, float(rng.uniform(6.0, 11.0)), free=False)


def _end_heading(edge: object) -> float:
    """Direction of an edge's last lane segment (counter-clockwise from east) [rad]."""
    shape = edge.getLane(0).getShape()  # type: ignore[attr-defined]
    (x0, y0), (x1, y1) = shape[-2], shape[-1]
    return float(np.arctan2(y1 - y0, x1 - x0))


def _drop_repeats(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """A polyline without consecutive repeated points (lane shapes meet at a shared point)."""
    out = [points[0]]
    for x, y in points[1:]:
        if math.hypot(x - out[-1][0], y - out[-1][1]) > 1e-6:
            out.append((x, y))
    return out


ADVERSE_SCENARIOS: tuple[type[Scenario], ...] = (CutIn, HardBraking, RedLightRunner, SlowTruckBend, Dense)
_ALL_SCENARIOS: tuple[type[Scenario], ...] = (Scenario, *ADVERSE_SCENARIOS)
SCENARIOS: dict[str, type[Scenario]] = {cls.name: cls for cls in _ALL_SCENARIOS}
#: every name a config may give: the scenarios and ``adverse`` (one adverse scenario drawn per episode)
SCENARIO_NAMES: tuple[str, ...] = (*SCENARIOS, "adverse")


def scenario_choices(name: str, route: RouteGeometry) -> tuple[type[Scenario], ...]:
    """The scenario classes an episode of setting ``name`` draws from on ``route``.

    :raises ValueError: unknown name, or a scenario the route cannot host
    """
    if name not in SCENARIO_NAMES:
        raise ValueError(f"unknown road scenario {name!r}; scenarios: {', '.join(SCENARIO_NAMES)}")
    if name == "adverse":
        return tuple(cls for cls in ADVERSE_SCENARIOS if not cls().supports(route))
    reason = SCENARIOS[name]().supports(route)
    if reason:
        raise ValueError(f"scenario {name!r} does not fit route {' '.join(route.edges)}: {reason}")
    return (SCENARIOS[name],)
