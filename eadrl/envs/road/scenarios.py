"""Named, seeded adverse scenarios: scripted vehicles that put the ego in a known kind of danger.

Each scenario is set up right after the ego enters the road and updated before every SUMO step. Its scripted
vehicle (id ``adversary``) has SUMO's safety checks and lane changing turned off while it does its manoeuvre, so it
really cuts in, brakes or runs the light; every number that shapes the danger is drawn from the episode's seeded
generator, so a seed gives the same scenario again.

* ``cut_in``: a faster car in an adjacent lane overtakes and changes into the ego's lane 3-10 m ahead, then slows.
* ``hard_braking``: a leader 15-35 m ahead brakes at 6-8 m/s^2 to a standstill after 1-4 s.
* ``red_light_runner``: at the first signalised junction ahead, the ego's approach gets green and a cross-traffic
  car ignores its red light, timed to reach the junction with the ego.
* ``slow_truck_bend``: a truck at 6-11 m/s in the ego's lane at the start of the next bend.
* ``dense``: 2.5 times the network's traffic.

``adverse`` draws one of the five per episode (among those the route supports).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np

from eadrl.envs.road.networks import CAR_VTYPE, TRUCK_VTYPE
from eadrl.envs.road.route import RouteGeometry, load_net

if TYPE_CHECKING:
    from eadrl.envs.road.task import RoadTask

ADVERSARY = "adversary"
#: speed mode with every check off, lane-change mode with no own changes (TraCI docs, Change_Vehicle_State)
_ALL_CHECKS_OFF, _DEFAULT_SPEED_MODE, _NO_LANE_CHANGES, _DEFAULT_LANE_CHANGE_MODE = 32, 31, 0, 1621
#: curvature above which the route counts as bending (radius under 1.5 km) [1/m]
BEND_CURVATURE_1_M = 1.0 / 1500.0


class Scenario:
    """A scenario without scripted vehicles (plain traffic); base class of the adverse ones."""

    name: ClassVar[str] = "none"
    #: multiplier of the traffic demand
    traffic_scale: ClassVar[float] = 1.0

    def supports(self, route: RouteGeometry) -> str:
        """Why ``route`` cannot host this scenario, or "" if it can."""
        return ""

    def setup(self, task: RoadTask, rng: np.random.Generator) -> None:
        """Place the scripted vehicles (called once the ego is on the road)."""

    def update(self, task: RoadTask) -> None:
        """Trigger manoeuvres (called before every SUMO step, with the task's state of the last step)."""


class Dense(Scenario):
    name = "dense"
    traffic_scale = 2.5


def _clear(task: RoadTask, lane_id: str, lo_m: float, hi_m: float) -> None:
    """Remove the vehicles (other than the ego) overlapping positions [lo, hi] of a lane."""
    vehicle = task.api.vehicle
    for vid in task.api.lane.getLastStepVehicleIDs(lane_id):
        if vid == task.ego_id:
            continue
        front = vehicle.getLanePosition(vid)
        if front >= lo_m and front - vehicle.getLength(vid) <= hi_m:
            vehicle.remove(vid)


def _spawn(
    task: RoadTask,
    edges: tuple[str, ...],
    type_id: str,
    lane_index: int,
    position_m: float,
    speed_m_s: float,
    free: bool = True,
) -> None:
    """Insert the adversary now on ``edges[0]`` at a lane position, driving ``speed_m_s``.

    :param free: turn its safety checks and lane changes off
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
        api.vehicle.setSpeedMode(ADVERSARY, _ALL_CHECKS_OFF)
    api.vehicle.setSpeed(ADVERSARY, speed_m_s)


def _release(task: RoadTask) -> None:
    """Hand the adversary back to SUMO's driver model."""
    api = task.api
    if ADVERSARY in api.vehicle.getIDList():
        api.vehicle.setSpeedMode(ADVERSARY, _DEFAULT_SPEED_MODE)
        api.vehicle.setLaneChangeMode(ADVERSARY, _DEFAULT_LANE_CHANGE_MODE)
        api.vehicle.setSpeed(ADVERSARY, -1.0)


def _ego_place(task: RoadTask) -> tuple[int, str, float]:
    """Route edge index, edge id and position along it [m] of the ego's front bumper."""
    edge_index, position = task.route.locate(task.s_m)
    return edge_index, task.route.edges[edge_index], position


class CutIn(Scenario):
    name = "cut_in"

    def supports(self, route: RouteGeometry) -> str:
        return "" if route.n_lanes[route.edges[0]] >= 2 else "a cut-in needs at least two lanes on the route's first edge"

    def setup(self, task: RoadTask, rng: np.random.Generator) -> None:
        edge_index, edge, position = _ego_place(task)
        lane = task.lane_index
        sides = [lane + d for d in (1, -1) if 0 <= lane + d < task.route.n_lanes[edge]]
        self.from_lane = int(sides[int(rng.integers(len(sides)))])
        self.to_lane = lane
        self.gap_m = float(rng.uniform(3.0, 10.0))
        self.after_speed_factor = float(rng.uniform(0.7, 0.95))
        speed = task.speed_m_s + float(rng.uniform(3.0, 6.0))
        start = position - float(rng.uniform(5.0, 15.0))
        _clear(task, f"{edge}_{self.from_lane}", start - 10.0, start + 80.0)
        _spawn(task, task.route.edges[edge_index:], CAR_VTYPE, self.from_lane, start, speed)
        self.deadline_s = task.time_s + 15.0
        self.done = False
        self._hint = -1

    def update(self, task: RoadTask) -> None:
        if self.done or ADVERSARY not in task.api.vehicle.getIDList():
            return
        vehicle = task.api.vehicle
        x, y = vehicle.getPosition(ADVERSARY)
        s_adv, _, self._hint = task.route.project(x, y, self._hint)
        gap = s_adv - vehicle.getLength(ADVERSARY) - task.s_m
        if gap >= self.gap_m and vehicle.getLaneIndex(ADVERSARY) == self.from_lane:
            vehicle.changeLane(ADVERSARY, self.to_lane, 2.0)
            vehicle.setSpeed(ADVERSARY, max(task.speed_m_s * self.after_speed_factor, 1.0))
            self.done = True
        elif task.time_s > self.deadline_s:
            _release(task)
            self.done = True


class HardBraking(Scenario):
    name = "hard_braking"

    def setup(self, task: RoadTask, rng: np.random.Generator) -> None:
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

    def update(self, task: RoadTask) -> None:
        if ADVERSARY not in task.api.vehicle.getIDList():
            return
        if not self.braking and task.time_s >= self.brake_time_s:
            speed = task.api.vehicle.getSpeed(ADVERSARY)
            task.api.vehicle.slowDown(ADVERSARY, 0.0, max(speed / self.decel_m_s2, 0.1))
            self.braking = True
            self.release_time_s = task.time_s + speed / self.decel_m_s2 + 5.0  # stands 5 s, then drives on
        elif self.braking and task.time_s >= self.release_time_s:
            _release(task)
            self.release_time_s = np.inf


class RedLightRunner(Scenario):
    name = "red_light_runner"

    def supports(self, route: RouteGeometry) -> str:
        return "" if any(j.tls for j in route.junctions) else "a red-light runner needs a signalised junction on the route"

    def setup(self, task: RoadTask, rng: np.random.Generator) -> None:
        route = task.route
        ahead = [j for j in route.junctions if j.tls and j.entry_s_m > task.s_m + 30.0]
        self.junction = ahead[0] if ahead else None
        self.trigger_eta_s = float(rng.uniform(5.0, 7.0))
        self.timing_factor = float(rng.uniform(0.9, 1.1))
        self.speed_factor = float(rng.uniform(0.9, 1.15))
        self.choice = float(rng.random())
        self.state = "waiting"

    def _cross_approaches(self, task: RoadTask) -> list[tuple[str, str]]:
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

    def update(self, task: RoadTask) -> None:
        if self.junction is None or self.state == "done":
            return
        distance = self.junction.entry_s_m - task.s_m
        api = task.api
        if self.state == "waiting" and distance <= self.trigger_eta_s * max(task.speed_m_s, 5.0):
            pairs = self._cross_approaches(task)
            if not pairs:
                self.state = "done"
                return
            incoming, outgoing = pairs[int(self.choice * len(pairs))]
            # Green for the ego's approach, red for everyone else, until the ego has crossed.
            links = api.trafficlight.getControlledLinks(self.junction.tls)
            ego_in = self.junction.incoming_edge
            state = "".join("G" if link and link[0][0].rsplit("_", 1)[0] == ego_in else "r" for link in links)
            api.trafficlight.setRedYellowGreenState(self.junction.tls, state)
            lane_id = f"{incoming}_0"
            speed = api.lane.getMaxSpeed(lane_id) * self.speed_factor
            eta = distance / max(task.speed_m_s, 5.0)
            length = api.lane.getLength(lane_id)
            start = length - speed * eta * self.timing_factor
            _clear(task, lane_id, start - 10.0, length)
            _spawn(task, (incoming, outgoing), CAR_VTYPE, 0, start, speed)
            self.state = "running"
        elif self.state == "running" and task.s_m > self.junction.exit_s_m + 20.0:
            api.trafficlight.setProgram(self.junction.tls, "0")
            _release(task)
            self.state = "done"


class SlowTruckBend(Scenario):
    name = "slow_truck_bend"

    def supports(self, route: RouteGeometry) -> str:
        bending = np.abs(route.curvature_1_m) > BEND_CURVATURE_1_M
        return "" if bending.any() else "a slow truck on a bend needs a bend (radius under 1.5 km) on the route"

    def setup(self, task: RoadTask, rng: np.random.Generator) -> None:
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
