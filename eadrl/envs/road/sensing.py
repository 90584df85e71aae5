"""What the ego perceives after a SUMO step, as one record (:class:`Perception`), and the sensor that reads it.

Everything the observation, the reward, the metrics and the baselines use comes from here, read once per SUMO step:

* **Route frame**: the ego's front bumper projected on the route's reference line
  (:class:`~eadrl.envs.road.route.RouteGeometry`): progress, heading error, curvature, and the lateral offset from
  the centre of the route-frame lane it is in. The reference line is continuous through junctions, so this offset
  is too (it changes by one lane width only where the front bumper crosses a lane line); SUMO's own lane mapping of
  the freely moved ego jumps between internal lanes inside junctions and is used only to tell off-road.
* **Route guidance**: the lane changes needed to stay on the route and the distance left to make them (the route's
  lane continuation, SUMO's "best lanes" from the network's connections), and the highest speed from which the
  bends and turns ahead can be taken at :data:`ADVISORY_LATERAL_ACCEL_M_S2`.
* **Neighbours along the lanes** (SUMO's leader / follower / neighbour searches: bumper-to-bumper gaps, relative
  speeds and TTC), and **the nearest cars by distance** in the ego's frame (relative position, heading, speed and
  length), crossing and oncoming traffic included, from the context subscription around the ego.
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
from eadrl.envs.road.bicycle import BicycleParams, KinematicBicycle
from eadrl.envs.road.config import RoadConfig
from eadrl.envs.road.conflicts import CarState, ConflictSnapshot, ConflictTracker
from eadrl.envs.road.crash import centre_from_front, classify_crash
from eadrl.envs.road.route import LaneInfo, RouteGeometry, curve_speed_m_s

EGO_ID = "ego"
#: context-subscription radius around the ego: footprint overlap, the nearest cars and conflicts [m]
SENSING_RANGE_M = 60.0
#: variables of the context subscription
SUBSCRIBED = (tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_LENGTH, tc.VAR_WIDTH, tc.VAR_SPEED)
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
    """The ego's surroundings after one SUMO step (see the module docstring). Distances [m], speeds [m/s]."""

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
    neighbours: list[Neighbour] = field(default_factory=list)  #: :data:`NEIGHBOUR_SLOTS`
    nearby: list[NearbyCar] = field(default_factory=list)  #: nearest first
    conflicts: ConflictSnapshot | None = None
    junction_distance_m: float = 0.0
    signal_state: float = SIGNAL_NONE
    off_road: bool = False
    crash_partner: str = ""  #: the car the ego touches ("" if none)
    crash_type: str = ""
    crash_sector: str = ""
    sumo_collision_type: str = ""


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
        self.reset(2.5)

    def reset(self, ego_min_gap_m: float) -> None:
        """Forget the last episode (projection hint, cached vehicle facts, conflict history)."""
        self.ego_min_gap_m = ego_min_gap_m
        self._hint = -1
        self._route_edge = ""
        self._min_gaps: dict[str, float] = {}
        self.conflicts.reset()

    def sense(self, api: Any, bicycle: KinematicBicycle, time_s: float) -> Perception:
        """The ego's perception after the SUMO step just taken (``time_s`` episode time [s])."""
        cfg, route, b = self.config, self.route, bicycle
        p = Perception()
        p.s_m, p.route_lateral_m, self._hint = route.project(b.front_x_m, b.front_y_m, self._hint)
        p.heading_error_rad = math.remainder(b.heading_rad - route.at(route.heading_list, p.s_m), math.tau)
        p.curvature_1_m = route.at(route.curvature_list, p.s_m)
        p.curvature_ahead_1_m = route.at(route.curvature_list, p.s_m + cfg.curvature_preview_m)
        p.speed_m_s = b.speed_m_s
        self._route_frame(p)
        vehicle = api.vehicle
        p.lane_id = vehicle.getLaneID(EGO_ID)
        info = self.lanes.get(p.lane_id)
        # SUMO maps no lane to a car it cannot place on one, but also, for a step, to one exactly at the joint of an
        # internal lane and the next edge: off the network counts as off-road only outside the route edge's lanes
        p.off_road = info is None and not -0.5 <= self._lane_position <= route.n_lanes[route.edges[p.edge_index]] - 0.5
        if info is not None:
            p.speed_limit_m_s = info.speed_limit_m_s
            if not p.lane_id.startswith(":"):
                sumo_lateral = vehicle.getLateralLanePosition(EGO_ID)
                half = 0.5 * info.width_m
                p.off_road = (info.index == 0 and sumo_lateral < -half) or (
                    info.index == info.n_lanes - 1 and sumo_lateral > half and not info.opposite_on_left
                )
                self._keep_route(vehicle, p.lane_id)
        limit = p.speed_limit_m_s or b.params.max_speed_m_s
        p.advisory_speed_m_s = min(
            curve_speed_m_s(route, p.s_m, ADVISORY_LATERAL_ACCEL_M_S2, ADVISORY_DECEL_M_S2, ADVISORY_REACH_M), limit
        )
        p.neighbours = self._lane_neighbours(vehicle, p)
        self._junction(api, p)
        self._surroundings(api, b, time_s, p)
        return p

    def _route_frame(self, p: Perception) -> None:
        """Route-frame lane, lateral offset from its centre, lanes either side and the route guidance."""
        route = self.route
        p.edge_index = k = route.locate(p.s_m)[0]
        edge = route.edges[k]
        n = route.n_lanes[edge]
        if k > 0 and p.s_m < route.edge_start_s_m[k]:  # inside a junction: lanes of either edge
            n = max(n, route.n_lanes[route.edges[k - 1]])
        p.lane_width_m = route.lane_width_m[edge]
        self._lane_position = position = route.lane_of(p.s_m, p.route_lateral_m)
        if k > 0 and p.s_m < route.edge_start_s_m[k]:
            # inside a junction the lanes run parallel to the reference line (its lane index goes from the lane it
            # leaves to the lane it enters): count whole lane widths from the line, continuous at both ends
            shift = round(p.route_lateral_m / p.lane_width_m)
            p.lane_index = min(max(round(route.at(route.lane_position_list, p.s_m)) + shift, 0), n - 1)
            p.lateral_offset_m = p.route_lateral_m - shift * p.lane_width_m
        else:
            p.lane_index = min(max(round(position), 0), n - 1)
            p.lateral_offset_m = (position - p.lane_index) * p.lane_width_m
        p.lanes_left, p.lanes_right = float(n - 1 - p.lane_index), float(p.lane_index)
        p.route_lane_change, p.route_lane_distance_m = route.lane_guidance(k, p.lane_index, p.s_m)

    def _lane_neighbours(self, vehicle: Any, p: Perception) -> list[Neighbour]:
        """Leader and follower in the ego's lane and either side (SUMO's searches along the lanes)."""
        far = self.config.observation_range_m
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
                pairs = vehicle.getNeighbors(EGO_ID, mode) if (p.lanes_right if mode & 1 else p.lanes_left) else ()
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
            closing = p.speed_m_s - other_speed if leads else other_speed - p.speed_m_s
            ttc = 0.0 if gap <= 0.0 else gap / closing if closing > 0.0 else math.inf
            neighbours.append(Neighbour(other, gap, other_speed - p.speed_m_s, ttc))
        return neighbours

    def _junction(self, api: Any, p: Perception) -> None:
        """Distance to the next junction's stop line and its signal for the ego's lane."""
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

    def _keep_route(self, vehicle: Any, lane_id: str) -> None:
        """Give the ego its route back when ``moveToXY`` replaced it (after leaving the route's lanes)."""
        edge = lane_id.rsplit("_", 1)[0]
        if edge == self._route_edge:
            return
        self._route_edge = edge
        edges = self.route.edges
        if edge in edges:
            remaining = edges[edges.index(edge) :]
            if tuple(vehicle.getRoute(EGO_ID))[vehicle.getRouteIndex(EGO_ID) :] != remaining:
                vehicle.setRoute(EGO_ID, list(remaining))

    def _surroundings(self, api: Any, b: KinematicBicycle, time_s: float, p: Perception) -> None:
        """The nearest cars, conflicts, and contact: SUMO reports a collision of the ego, or the footprints overlap."""
        prm = self.params
        ego_xy = (b.x_m, b.y_m)
        c, s = math.cos(b.heading_rad), math.sin(b.heading_rad)
        poses: dict[str, tuple[tuple[float, float], float]] = {}
        others: dict[str, CarState] = {}
        nearby = []
        touching: list[tuple[float, str]] = []
        reach = 0.5 * math.hypot(prm.length_m, prm.width_m)
        for vid, values in (api.vehicle.getContextSubscriptionResults(EGO_ID) or {}).items():
            if vid == EGO_ID:
                continue
            heading = math.radians(90.0 - values[tc.VAR_ANGLE])
            length, width = values[tc.VAR_LENGTH], values[tc.VAR_WIDTH]
            front_x, front_y = values[tc.VAR_POSITION]
            centre = centre_from_front(front_x, front_y, heading, length)
            poses[vid] = (centre, heading)
            speed = values[tc.VAR_SPEED]
            others[vid] = CarState(centre[0], centre[1], heading, speed, length, width)
            dx, dy = centre[0] - ego_xy[0], centre[1] - ego_xy[1]
            distance = math.hypot(dx, dy)
            relative = math.remainder(heading - b.heading_rad, math.tau)
            nearby.append(NearbyCar(vid, distance, c * dx + s * dy, c * dy - s * dx, relative, speed, length))
            if distance <= reach + 0.5 * math.hypot(length, width) and rectangles_overlap(
                ego_xy, b.heading_rad, prm.length_m, prm.width_m, centre, heading, length, width
            ):
                touching.append((distance, vid))
        nearby.sort(key=_by_distance)
        p.nearby = nearby
        ego = CarState(b.x_m, b.y_m, b.heading_rad, b.speed_m_s, prm.length_m, prm.width_m)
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
        if partner not in poses:  # reported by SUMO but outside the context radius: read its pose
            heading = math.radians(90.0 - api.vehicle.getAngle(partner))
            front_x, front_y = api.vehicle.getPosition(partner)
            poses[partner] = (centre_from_front(front_x, front_y, heading, api.vehicle.getLength(partner)), heading)
        centre, heading = poses[partner]
        p.crash_type, p.crash_sector = classify_crash(ego_xy, b.heading_rad, prm.length_m, prm.width_m, centre, heading)
        p.crash_partner = partner
        p.sumo_collision_type = next((col.type for col in reported if partner in (col.collider, col.victim)), "")
