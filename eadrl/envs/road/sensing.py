"""What the ego perceives after a SUMO step, as one record (:class:`Perception`), and the sensor that reads it.

Everything the observation, the reward, the metrics and the baselines use comes from here. What the reward, the
metrics, the controllers and the crash check need is read after every SUMO step (:meth:`Sensor.sense`); what only
the observation and the trace read -- the neighbours beside and behind, the nearest cars in the ego's frame, the
junction ahead -- once per decision, at its last SUMO step (:meth:`Sensor.complete`):

* **Route frame**: the ego's front bumper projected on the route's reference line
  (:class:`~eadrl.envs.road.route.RouteGeometry`): progress, heading error, curvature, and the lateral offset from
  the centre of the route-frame lane it is in. The reference line is continuous through junctions, so this offset
  is too (it changes by one lane width only where the front bumper crosses a lane line); SUMO's own lane mapping of
  the freely moved ego jumps between internal lanes inside junctions and is used only to tell off-road.
* **Route guidance**: the lane changes needed to stay on the route and the distance left to make them (the route's
  lane continuation, SUMO's "best lanes" from the network's connections), and the highest speed from which the
  bends and turns ahead can be taken at :data:`ADVISORY_LATERAL_ACCEL_M_S2`.
* **Neighbours along the lanes** (SUMO's leader / follower / neighbour searches: bumper-to-bumper gaps, relative
  speeds -- from the context subscription when within its range -- and TTC), and **the nearest cars by distance**
  in the ego's frame (relative position, heading, speed and length), crossing and oncoming traffic included, from
  the context subscription around the ego.
* **Conflicts** of every kind (lead, follow, crossing, oncoming) with their TTC, and post-encroachment times
  (:mod:`eadrl.envs.road.conflicts`).
* **Junction and signal** ahead, **contact** (SUMO's collision report or overlapping footprints, typed from
  geometry by :mod:`eadrl.envs.road.crash`) and **off-road**.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import traci.constants as tc

from eadrl.envs.common.geometry import rectangles_overlap
from eadrl.envs.common.scalars import clamp
from eadrl.envs.road.bicycle import BicycleParams, KinematicBicycle
from eadrl.envs.road.config import RoadConfig
from eadrl.envs.road.conflicts import CarFields, ConflictSnapshot, ConflictTracker
from eadrl.envs.road.crash import centre_from_front, classify_crash
from eadrl.envs.road.route import LaneInfo, RouteGeometry

EGO_ID = "ego"
#: context-subscription radius around the ego: footprint overlap, the nearest cars and conflicts [m]
SENSING_RANGE_M = 60.0
#: variables of the context subscription (not the cars' lengths and widths: they do not change, and every subscribed
#: variable of every car is converted at every step; :meth:`Sensor.car_size` reads them once an episode)
SUBSCRIBED = (tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_SPEED)
#: variables of the ego's own subscription (and its leader, subscribed with the look-ahead as parameter)
EGO_SUBSCRIBED = (tc.VAR_LANE_ID, tc.VAR_LANEPOSITION_LAT)
#: neighbour slots along the lanes: (name, getNeighbors mode or None for the ego lane, leader?)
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
#: lateral acceleration of the advisory speed for bends and turns [m/s^2] and the braking assumed to reach it
#: [m/s^2] (our choice: a comfortable 3 m/s^2, well under the tyres' 7.85; netconvert's turn speeds assume 5.5)
ADVISORY_LATERAL_ACCEL_M_S2, ADVISORY_DECEL_M_S2 = 3.0, 2.0
#: look-ahead of the advisory speed [m]
ADVISORY_REACH_M = 150.0
_by_distance = operator.itemgetter(1)


class Neighbour(NamedTuple):
    """One neighbour slot along the lanes (``vehicle`` empty when the slot is free)."""

    vehicle: str
    gap_m: float  # bumper to bumper
    relative_speed_m_s: float  # neighbour minus ego
    ttc_s: float  # inf when the gap does not close


NO_NEIGHBOUR = Neighbour("", math.inf, 0.0, math.inf)


class NearbyCar(NamedTuple):
    """A car near the ego, in the ego's frame (body centres; x forward, y to the left)."""

    vehicle: str
    distance_m: float  # centre to centre
    x_m: float
    y_m: float
    relative_heading_rad: float  # its heading minus the ego's, in (-pi, pi]
    speed_m_s: float
    length_m: float


@dataclass(slots=True)
class Perception:
    """The ego's surroundings after one SUMO step (see the module docstring). Distances [m], speeds [m/s].

    :meth:`Sensor.sense` fills what every SUMO step needs (the reward, the metrics, the controllers, contact);
    :meth:`Sensor.complete` adds what only the observation and the trace read (:attr:`complete` then True).
    """

    s_m: float = 0.0  #: arc length of the front bumper along the route
    route_lateral_m: float = 0.0  #: distance of the front bumper left of the reference line
    heading_error_rad: float = 0.0  #: heading minus the route's direction, positive left
    curvature_1_m: float = 0.0  #: route curvature at the ego, positive left
    curvature_ahead_1_m: float = 0.0  #: route curvature ``curvature_preview_m`` ahead
    speed_m_s: float = 0.0
    lane_id: str = ""  #: SUMO's lane of the ego ("" off the network)
    edge_index: int = 0  #: route edge at the ego's arc length (the next one inside a junction)
    lane_index: int = 0  #: route-frame lane of the front bumper on that edge (0 = rightmost)
    lane_width_m: float = 3.5
    lateral_offset_m: float = 0.0  #: front bumper left of the centre of its route-frame lane (continuous)
    speed_limit_m_s: float = 0.0
    lanes_left: float = 0.0
    lanes_right: float = 0.0
    route_lane_change: int = 0  #: lane changes needed to stay on the route, positive left
    route_lane_distance_m: float = 0.0  #: distance left before the ego's lane leaves the route
    advisory_speed_m_s: float = math.inf  #: highest speed for the bends and turns ahead
    lead: Neighbour = NO_NEIGHBOUR  #: the leader in the ego's lane (slot ``lead``)
    nearest_distance_m: float = math.inf  #: centre distance of the nearest car within :data:`SENSING_RANGE_M`
    conflicts: ConflictSnapshot | None = None
    off_road: bool = False
    crash_partner: str = ""  #: the car the ego touches ("" if none)
    crash_type: str = ""
    crash_sector: str = ""
    sumo_collision_type: str = ""
    complete: bool = False  #: the fields below are filled
    neighbours: list[Neighbour] = field(default_factory=list)  #: :data:`NEIGHBOUR_SLOTS`
    nearby: list[NearbyCar] = field(default_factory=list)  #: nearest first
    junction_distance_m: float = 0.0
    signal_state: float = SIGNAL_NONE


class Sensor:
    """Reads a :class:`Perception` of the ego from SUMO after every step; one per task, reset per episode.

    :param route: the ego's route
    :param lanes: lane table of the network
    :param params: the ego's dimensions
    :param config: the task's settings (ranges, previews)
    """

    def __init__(self, route: RouteGeometry, lanes: dict[str, LaneInfo], params: BicycleParams, config: RoadConfig) -> None:
        self.route, self.lanes, self.params, self.config = route, lanes, params, config
        self.conflicts = ConflictTracker()
        #: half the ego's diagonal: cars whose centres are farther than this plus their own half diagonal do not touch
        self._reach_m = 0.5 * math.hypot(params.length_m, params.width_m)
        self.reset(2.5)

    def reset(self, ego_min_gap_m: float) -> None:
        """Forget the last episode (projection hint, cached vehicle facts, conflict history)."""
        self.ego_min_gap_m = ego_min_gap_m
        self._hint = -1
        self._route_edge = ""
        self._route_lane = ""
        self._min_gaps: dict[str, float] = {}
        self._sizes: dict[str, tuple[float, float]] = {}
        self._ego: CarFields = (0.0, 0.0, 0.0, 0.0, self.params.length_m, self.params.width_m)
        self._cars: dict[str, dict[int, Any]] = {}
        self._others: dict[str, CarFields] = {}
        self.conflicts.reset()

    def subscribe(self, api: Any) -> None:
        """Subscribe to what :meth:`sense` reads of the ego after every SUMO step: the cars around it (a context
        subscription) and its own lane, lateral position and leader (one result dict instead of a call each)."""
        vehicle = api.vehicle
        vehicle.subscribeContext(EGO_ID, tc.CMD_GET_VEHICLE_VARIABLE, SENSING_RANGE_M, list(SUBSCRIBED))
        vehicle.subscribe(EGO_ID, list(EGO_SUBSCRIBED))
        vehicle.subscribeLeader(EGO_ID, self.config.observation_range_m)  # added to the variables above

    def sense(self, api: Any, bicycle: KinematicBicycle, time_s: float) -> Perception:
        """What every SUMO step needs of the ego's perception after the step just taken (``time_s`` episode time [s]);
        :meth:`complete` adds the rest while the simulation is still at that step."""
        cfg, route, b = self.config, self.route, bicycle
        p = Perception()
        s, lateral, self._hint = route.project(b.front_x_m, b.front_y_m, self._hint)
        p.s_m, p.route_lateral_m = s, lateral
        sample = route.sample_index(s)
        p.heading_error_rad = math.remainder(b.heading_rad - route.heading_list[sample], math.tau)
        p.curvature_1_m = route.curvature_list[sample]
        p.curvature_ahead_1_m = route.at(route.curvature_list, s + cfg.curvature_preview_m)
        p.speed_m_s = b.speed_m_s
        position = self._route_frame(p, route.lane_position_list[sample])
        vehicle = api.vehicle
        ego = vehicle.getSubscriptionResults(EGO_ID)
        p.lane_id = ego[tc.VAR_LANE_ID]
        info = self.lanes.get(p.lane_id)
        # SUMO maps no lane to a car it cannot place on one, but also, for a step, to one exactly at the joint of an
        # internal lane and the next edge: off the network counts as off-road only outside the route edge's lanes
        p.off_road = info is None and not -0.5 <= position <= route.n_lanes[route.edges[p.edge_index]] - 0.5
        rerouted = False
        if info is not None:
            p.speed_limit_m_s = info.speed_limit_m_s
            if not p.lane_id.startswith(":"):
                sumo_lateral = ego[tc.VAR_LANEPOSITION_LAT]
                half = 0.5 * info.width_m
                p.off_road = (info.index == 0 and sumo_lateral < -half) or (
                    info.index == info.n_lanes - 1 and sumo_lateral > half and not info.opposite_on_left
                )
                rerouted = self._keep_route(vehicle, p.lane_id)
        limit = p.speed_limit_m_s or b.params.max_speed_m_s
        p.advisory_speed_m_s = min(
            route.curve_speeds.speed_m_s(s, ADVISORY_LATERAL_ACCEL_M_S2, ADVISORY_DECEL_M_S2, ADVISORY_REACH_M), limit
        )
        cars = api.vehicle.getContextSubscriptionResults(EGO_ID) or {}
        # the subscribed leader was found on the route before a new one was given
        found = vehicle.getLeader(EGO_ID, cfg.observation_range_m) if rerouted else ego[tc.VAR_LEADER]
        if found and found[0]:  # TraCI: None, libsumo: ("", -1)
            p.lead = self._neighbour(vehicle, cars, found[0], found[1], True, p.speed_m_s)
        self._surroundings(api, b, time_s, p, cars)
        return p

    def car_size(self, vehicle: Any, vid: str) -> tuple[float, float]:
        """Length and width of car ``vid`` [m], read from SUMO once an episode (SUMO's vehicle types do not change)."""
        size = self._sizes.get(vid)
        if size is None:
            size = self._sizes[vid] = (vehicle.getLength(vid), vehicle.getWidth(vid))
        return size

    def complete(self, api: Any, p: Perception) -> None:
        """Add the neighbours, the nearest cars and the junction ahead to ``p``, the perception of the SUMO step the
        simulation is at (the observation and the trace read them; the reward and the metrics do not)."""
        if p.complete:
            return
        p.neighbours = self._lane_neighbours(api.vehicle, p)
        p.nearby = self._nearby()
        self.read_junction(api, p)
        p.complete = True

    def _route_frame(self, p: Perception, line_lane: float) -> float:
        """Route-frame lane, lateral offset from its centre, lanes either side and the route guidance; the fractional
        lane index of the front bumper (``line_lane``: the reference line's, at the ego)."""
        route, s = self.route, p.s_m
        p.edge_index = k = route.edge_index_at(s)
        edge = route.edges[k]
        n = route.n_lanes[edge]
        inside = k > 0 and s < route.edge_start_list[k]  # inside a junction: lanes of either edge
        if inside:
            n = max(n, route.n_lanes[route.edges[k - 1]])
        p.lane_width_m = width = route.lane_width_m[edge]
        # fractional lane index of the front bumper on the edge (inside a junction: on the edge it leads to)
        position = line_lane + p.route_lateral_m / width
        if inside:
            # inside a junction the lanes run parallel to the reference line (its lane index goes from the lane it
            # leaves to the lane it enters): count whole lane widths from the line, continuous at both ends
            shift = round(p.route_lateral_m / width)
            p.lane_index = clamp(round(line_lane) + shift, 0, n - 1)
            p.lateral_offset_m = p.route_lateral_m - shift * width
        else:
            p.lane_index = clamp(round(position), 0, n - 1)
            p.lateral_offset_m = (position - p.lane_index) * width
        p.lanes_left, p.lanes_right = float(n - 1 - p.lane_index), float(p.lane_index)
        p.route_lane_change, p.route_lane_distance_m = route.lane_guidance(k, p.lane_index, s)
        return position

    def _neighbour(
        self, vehicle: Any, cars: dict[str, dict[int, Any]], other: str, distance_m: float, leads: bool, speed_m_s: float
    ) -> Neighbour:
        """The neighbour slot of car ``other`` found ``distance_m`` ahead (``leads``) or behind along the lanes (SUMO's
        distance from the ego's front plus its minGap, or from the other's front plus its minGap)."""
        values = cars.get(other)
        other_speed = vehicle.getSpeed(other) if values is None else values[tc.VAR_SPEED]
        if leads:
            gap = distance_m + self.ego_min_gap_m
        else:
            min_gap = self._min_gaps.get(other)
            if min_gap is None:
                min_gap = self._min_gaps[other] = vehicle.getMinGap(other)
            gap = distance_m + min_gap
        closing = speed_m_s - other_speed if leads else other_speed - speed_m_s
        ttc = 0.0 if gap <= 0.0 else gap / closing if closing > 0.0 else math.inf
        return Neighbour(other, gap, other_speed - speed_m_s, ttc)

    def _lane_neighbours(self, vehicle: Any, p: Perception) -> list[Neighbour]:
        """Leader and follower in the ego's lane and either side (SUMO's searches along the lanes)."""
        far = self.config.observation_range_m
        cars = self._cars
        neighbours = []
        for _, mode, leads in NEIGHBOUR_SLOTS:
            if mode is None:
                if leads:
                    neighbours.append(p.lead)
                    continue
                found = vehicle.getFollower(EGO_ID, far)
                if not found or not found[0]:  # TraCI: None, libsumo: ("", -1)
                    neighbours.append(NO_NEIGHBOUR)
                    continue
                other, distance = found
            else:
                # mode bit 0: right side; no query towards a side without a lane
                pairs = vehicle.getNeighbors(EGO_ID, mode) if (p.lanes_right if mode & 1 else p.lanes_left) else ()
                if not pairs:
                    neighbours.append(NO_NEIGHBOUR)
                    continue
                other, distance = pairs[0] if len(pairs) == 1 else min(pairs, key=_by_distance)
            neighbours.append(self._neighbour(vehicle, cars, other, distance, leads, p.speed_m_s))
        return neighbours

    def read_junction(self, api: Any, p: Perception) -> None:
        """Set ``p``'s distance to the next junction's stop line and its signal for the ego's lane."""
        cfg = self.config
        junction = self.route.next_junction(p.s_m)
        p.junction_distance_m = cfg.junction_range_m
        p.signal_state = SIGNAL_NONE
        if junction is None:
            return
        distance = max(junction.entry_s_m - p.s_m, 0.0)
        p.junction_distance_m = min(distance, cfg.junction_range_m)
        if junction.tls and distance <= cfg.junction_range_m:
            lane = p.lane_index if junction.entry_s_m > p.s_m else self._lane_before(junction.incoming_edge, p.lane_index)
            link = junction.link_by_lane.get(lane, next(iter(junction.link_by_lane.values()), -1))
            if link >= 0:
                p.signal_state = _SIGNAL_CODE.get(api.trafficlight.getRedYellowGreenState(junction.tls)[link], SIGNAL_NONE)

    def _lane_before(self, incoming_edge: str, lane: int) -> int:
        """Inside a junction the route-frame lane counts on the next edge; clamp it to the incoming edge's lanes."""
        return min(lane, self.route.n_lanes[incoming_edge] - 1)

    def _keep_route(self, vehicle: Any, lane_id: str) -> bool:
        """Give the ego its route back when ``moveToXY`` replaced it (after leaving the route's lanes); True if it
        was given."""
        if lane_id == self._route_lane:
            return False
        self._route_lane = lane_id
        edge = lane_id.rsplit("_", 1)[0]
        if edge == self._route_edge:
            return False
        self._route_edge = edge
        edges = self.route.edges
        if edge in edges:
            remaining = edges[edges.index(edge) :]
            if tuple(vehicle.getRoute(EGO_ID))[vehicle.getRouteIndex(EGO_ID) :] != remaining:
                vehicle.setRoute(EGO_ID, list(remaining))
                return True
        return False

    def _surroundings(
        self, api: Any, b: KinematicBicycle, time_s: float, p: Perception, cars: dict[str, dict[int, Any]]
    ) -> None:
        """The nearest car's distance, conflicts, and contact: SUMO reports a collision of the ego, or the footprints
        overlap. ``cars``: the context subscription's variables of the cars around the ego."""
        prm = self.params
        ex, ey, eh = b.x_m, b.y_m, b.heading_rad
        others: dict[str, CarFields] = {}  # plain tuples in CarState's order: built per car and SUMO step
        nearest = math.inf
        touching: list[tuple[float, str]] = []
        reach, sizes = self._reach_m, self._sizes
        for vid, values in cars.items():
            if vid == EGO_ID:
                continue
            heading = math.radians(90.0 - values[tc.VAR_ANGLE])
            length, width = sizes.get(vid) or self.car_size(api.vehicle, vid)
            front_x, front_y = values[tc.VAR_POSITION]
            x, y = centre_from_front(front_x, front_y, heading, length)
            others[vid] = (x, y, heading, values[tc.VAR_SPEED], length, width)
            distance = math.hypot(x - ex, y - ey)
            if distance < nearest:
                nearest = distance
            if distance <= reach + 0.5 * math.hypot(length, width) and rectangles_overlap(
                (ex, ey), eh, prm.length_m, prm.width_m, (x, y), heading, length, width
            ):
                touching.append((distance, vid))
        p.nearest_distance_m = nearest
        self._cars, self._others = cars, others
        self._ego = ego = (ex, ey, eh, b.speed_m_s, prm.length_m, prm.width_m)
        p.conflicts = self.conflicts.update(time_s, ego, others)
        reported = []
        if api.simulation.getCollidingVehiclesNumber():
            reported = [col for col in api.simulation.getCollisions() if EGO_ID in (col.collider, col.victim)]
        if not touching and not reported:
            return
        if touching:
            partner = min(touching)[1]
        else:
            partner = reported[0].victim if reported[0].collider == EGO_ID else reported[0].collider
        if partner in others:
            x, y, heading = others[partner][:3]
            centre = (x, y)
        else:  # reported by SUMO but outside the context radius: read its pose
            heading = math.radians(90.0 - api.vehicle.getAngle(partner))
            front_x, front_y = api.vehicle.getPosition(partner)
            centre = centre_from_front(front_x, front_y, heading, api.vehicle.getLength(partner))
        p.crash_type, p.crash_sector = classify_crash((ex, ey), eh, prm.length_m, prm.width_m, centre, heading)
        p.crash_partner = partner
        p.sumo_collision_type = next((col.type for col in reported if partner in (col.collider, col.victim)), "")

    def _nearby(self) -> list[NearbyCar]:
        """The cars of the last :meth:`sense` in the ego's frame then, nearest first."""
        ex, ey, eh = self._ego[:3]
        c, s = math.cos(eh), math.sin(eh)
        nearby = []
        for vid, (x, y, heading, speed, length, _) in self._others.items():
            dx, dy = x - ex, y - ey
            relative = math.remainder(heading - eh, math.tau)
            nearby.append(NearbyCar(vid, math.hypot(dx, dy), c * dx + s * dy, c * dy - s * dx, relative, speed, length))
        nearby.sort(key=_by_distance)
        return nearby
