"""The ego route as a reference line: arc length, heading, curvature, junctions and signals along it.

Built once per (net file, route) from the ``.net.xml`` with sumolib: the centre line of one lane of every route
edge (the middle lane of the first edge, then the lanes its connections lead to) joined through the junctions'
internal lanes, resampled every metre. The task projects the ego's front bumper onto it every step, which gives
progress, the heading error to the lane direction, the curvature ahead and the distance to the next junction
without depending on how SUMO maps the freely moved ego onto lanes (``moveToXY`` may even replace its route).
"""

from __future__ import annotations

import bisect
import functools
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString

from eadrl.envs.common.scalars import clamp

#: spacing of the resampled reference line [m]
STEP_M = 1.0
#: half width of the moving average applied to the heading [m] (spreads the small kinks at edge joins)
SMOOTHING_HALF_WINDOW_M = 2.0
#: a projection farther than this from the line around the last position falls back to a full search [m]
_LOCAL_SEARCH_LIMIT_M = 12.0


@dataclass(frozen=True)
class Junction:
    """A junction the route passes.

    :param node: SUMO node id
    :param incoming_edge: the route edge ending at the junction
    :param outgoing_edge: the route edge leaving it
    :param entry_s_m: arc length of the stop line (end of the incoming route edge) [m]
    :param exit_s_m: arc length where the outgoing route edge starts [m]
    :param tls: traffic-light id, or "" for an unsignalised junction
    :param link_by_lane: incoming lane index -> index of its link to the next route edge in the signal state
    """

    node: str
    incoming_edge: str
    outgoing_edge: str
    entry_s_m: float
    exit_s_m: float
    tls: str
    link_by_lane: dict[int, int]


@functools.lru_cache(maxsize=16)
def read_net(net_file: str, mtime_ns: int) -> Any:
    """The sumolib network of ``net_file``, internal lanes included (cached per file version)."""
    del mtime_ns  # cache key only
    from eadrl.envs.road.networks import sumo_home

    sumo_home()
    import sumolib

    return sumolib.net.readNet(net_file, withInternal=True)


def load_net(net_file: str | Path) -> Any:
    path = Path(net_file).resolve()
    return read_net(str(path), path.stat().st_mtime_ns)


@dataclass(frozen=True)
class LaneInfo:
    """Static facts of one lane.

    :param index: lane index on its edge (0 = rightmost)
    :param n_lanes: lanes of its edge
    :param width_m: lane width [m]
    :param speed_limit_m_s: lane speed limit [m/s]
    :param opposite_on_left: the edge has a reverse edge whose lanes lie beyond the leftmost lane (a two-way road)
    """

    index: int
    n_lanes: int
    width_m: float
    speed_limit_m_s: float
    opposite_on_left: bool


@functools.lru_cache(maxsize=16)
def _lane_table(net_file: str, mtime_ns: int) -> dict[str, LaneInfo]:
    net = read_net(net_file, mtime_ns)
    table = {}
    for edge in net.getEdges(withInternal=True):
        internal = edge.getID().startswith(":")
        reverse = not internal and any(
            e.getToNode() is edge.getFromNode() and not e.getID().startswith(":") for e in edge.getToNode().getOutgoing()
        )
        for lane in edge.getLanes():
            table[lane.getID()] = LaneInfo(
                lane.getIndex(), edge.getLaneNumber(), float(lane.getWidth()), float(lane.getSpeed()), reverse
            )
    return table


def lane_table(net_file: str | Path) -> dict[str, LaneInfo]:
    """Lane id -> :class:`LaneInfo` of every lane of a network, internal lanes included (cached)."""
    path = Path(net_file).resolve()
    return _lane_table(str(path), path.stat().st_mtime_ns)


def _is_junction(node: Any) -> bool:
    """A node where traffic meets: signalised, or with several incoming and several outgoing (normal) edges."""
    incoming = [e for e in node.getIncoming() if not e.getID().startswith(":")]
    outgoing = [e for e in node.getOutgoing() if not e.getID().startswith(":")]
    return node.getType() == "traffic_light" or (len(incoming) >= 2 and len(outgoing) >= 2)


class RouteGeometry:
    """Reference line of a route of a network, and which lanes of it go on along the route.

    The line follows one chain of lanes joined by connections wherever the network has one: the lane chain is chosen
    backwards from the route's end (the fewest lane changes, then the lanes nearest the middle), so the line turns
    from a turning lane and enters the next edge on the lane the connection leads to. Where no chain without a lane
    change exists (the connection arrives on a lane the next turn does not leave from), the line changes lanes
    smoothly over the first :data:`LANE_CHANGE_FRACTION` of that edge. The line is continuous, so the lateral
    distance from it (:meth:`project`) is continuous through junctions; :attr:`lane_position_list` says which lane
    (a fractional lane index of the edge at that arc length) the line is on.

    :param net_file: the ``.net.xml``
    :param edges: the route's edge ids in driving order
    :raises ValueError: an edge is not in the net or two consecutive edges are not connected
    """

    def __init__(self, net_file: str | Path, edges: tuple[str, ...]) -> None:
        net = load_net(net_file)
        self.edges = tuple(edges)
        if not self.edges:
            raise ValueError("a route needs at least one edge")
        missing = [e for e in self.edges if not net.hasEdge(e)]
        if missing:
            raise ValueError(f"route edges {missing} are not in the network {net_file}")
        net_edges = [net.getEdge(e) for e in self.edges]
        self.n_lanes = {e.getID(): e.getLaneNumber() for e in net_edges}
        connections = []  # per junction k: the connections from route edge k to route edge k + 1
        for edge, following in itertools.pairwise(net_edges):
            found = edge.getOutgoing().get(following, [])
            if not found:
                raise ValueError(f"route edges {edge.getID()!r} and {following.getID()!r} are not connected in {net_file}")
            connections.append(found)
        chosen = _lane_chain(net_edges, connections)
        line = _Polyline()
        starts: list[float] = []
        ends: list[float] = []
        lane_marks: list[tuple[float, float]] = []  # (arc length, fractional lane index of the line) knots
        #: the lane of each route edge the reference line ends on (turns: the lane its connection leaves from)
        self.reference_lane: dict[str, int] = {}
        entry = chosen[0].getFromLane().getIndex() if chosen else net_edges[0].getLaneNumber() // 2
        for k, edge in enumerate(net_edges):
            connection = chosen[k] if k < len(chosen) else None
            leave = connection.getFromLane().getIndex() if connection is not None else entry
            self.reference_lane[edge.getID()] = leave
            start_s = _extend_edge(line, edge, entry, leave, lane_marks)
            starts.append(start_s)
            ends.append(line.length_m)
            if connection is None:
                break
            via = connection.getViaLaneID()
            while via:  # internal lanes across the junction (several for turns with internal stops)
                internal = net.getLane(via)
                line.extend(internal.getShape())
                outgoing = internal.getOutgoing()
                via = outgoing[0].getViaLaneID() if outgoing else ""
            entry = connection.getToLane().getIndex()
        self._junction_parts = [
            (
                edge.getToNode(),
                {c.getFromLane().getIndex(): c.getTLLinkIndex() for c in found if c.getTLLinkIndex() >= 0},
                chosen[k].getTLSID() or "",
            )
            for k, (edge, found) in enumerate(zip(net_edges, connections, strict=False))
        ]
        self._build_samples(line, starts, ends, lane_marks)
        self.lane_width_m = {e.getID(): float(e.getLane(0).getWidth()) for e in net_edges}
        self._build_continuation(net_edges, connections)

    def _build_samples(
        self, line: _Polyline, starts: list[float], ends: list[float], lane_marks: list[tuple[float, float]]
    ) -> None:
        """Resample the line every :data:`STEP_M`: position, heading, curvature and lane position per sample."""
        xy = np.asarray(line.points, dtype=np.float64)
        delta = np.diff(xy, axis=0)
        segment = np.hypot(delta[:, 0], delta[:, 1])
        arc = np.concatenate(([0.0], np.cumsum(segment)))
        self.length_m = float(arc[-1])
        self.s_m = np.append(np.arange(0.0, self.length_m, STEP_M), self.length_m)
        self.x_m = np.interp(self.s_m, arc, xy[:, 0])
        self.y_m = np.interp(self.s_m, arc, xy[:, 1])
        # Heading: the turn at each vertex is spread evenly over the half lengths of its shorter neighbouring
        # segment, so a circle drawn with equal chords of length l (turning l / R at each vertex) gets curvature
        # 1 / R exactly, and a long straight stays straight up to a bend. Math convention: counter-clockwise from +x.
        segment_heading = np.unwrap(np.arctan2(delta[:, 1], delta[:, 0]))
        turn = np.diff(segment_heading)
        spread = 0.5 * np.minimum(segment[:-1], segment[1:])
        ramp = np.clip((self.s_m[:, None] - (arc[1:-1] - spread)) / (2.0 * spread), 0.0, 1.0)
        # A moving average then rounds off the kinks at edge joins (internal lanes shorter than a metre).
        half = round(SMOOTHING_HALF_WINDOW_M / STEP_M)
        kernel = np.ones(2 * half + 1) / (2 * half + 1)
        raw = segment_heading[0] + ramp @ turn
        self.heading_rad = np.convolve(np.pad(raw, half, mode="edge"), kernel, mode="valid")
        self.curvature_1_m = np.gradient(self.heading_rad, self.s_m)
        marks = np.array(lane_marks)
        #: fractional lane index (of the edge at that arc length) the line is on, per sample; across a junction it
        #: goes linearly from the lane it leaves to the lane it enters
        self.lane_position = np.interp(self.s_m, marks[:, 0], marks[:, 1])
        # Python lists for the per-step scalar look-ups (several times faster than indexing numpy arrays).
        self._s, self._x, self._y = self.s_m.tolist(), self.x_m.tolist(), self.y_m.tolist()
        self._heading = self.heading_rad.tolist()
        self.heading_list: list[float] = self._heading
        self.curvature_list: list[float] = self.curvature_1_m.tolist()
        self.lane_position_list: list[float] = self.lane_position.tolist()
        self.edge_start_s_m = np.array(starts)
        self.edge_end_s_m = np.array(ends)
        self.edge_start_list: list[float] = self.edge_start_s_m.tolist()
        self.edge_end_list: list[float] = self.edge_end_s_m.tolist()
        #: the highest speeds for the bends ahead
        self.curve_speeds = CurveSpeeds(self.s_m, self.curvature_1_m)
        self.junctions: tuple[Junction, ...] = tuple(
            Junction(node.getID(), self.edges[k], self.edges[k + 1], ends[k], starts[k + 1], tls, links)
            for k, (node, links, tls) in enumerate(self._junction_parts)
            if _is_junction(node)
        )
        self._junction_exit = [j.exit_s_m for j in self.junctions]

    def _build_continuation(self, net_edges: list[Any], connections: list[list[Any]]) -> None:
        """Per route edge and lane: the arc length up to which the route can be driven from it without a lane change
        (SUMO's "best lanes": following its connections onto the next route edges)."""
        last = len(net_edges) - 1
        #: per junction k: lane of route edge k -> the lane of edge k + 1 its connection leads to
        self.lane_links: list[dict[int, int]] = [
            {c.getFromLane().getIndex(): c.getToLane().getIndex() for c in reversed(found)} for found in connections
        ]
        #: route edge index -> per lane index: arc length where driving on in that lane leaves the route [m]
        self.usable_end_s_m: list[list[float]] = [[]] * len(net_edges)
        self.usable_end_s_m[last] = [self.length_m] * net_edges[last].getLaneNumber()
        for k in range(last - 1, -1, -1):
            ends = [float(self.edge_end_s_m[k])] * net_edges[k].getLaneNumber()
            for c in connections[k]:
                lane = c.getFromLane().getIndex()
                ends[lane] = max(ends[lane], self.usable_end_s_m[k + 1][c.getToLane().getIndex()])
            self.usable_end_s_m[k] = ends
        #: route edge index -> per lane index: the signed lane changes to the nearest lane that goes on farthest
        self._guidance_change: list[list[int]] = [
            [min((j - lane for j, end in enumerate(ends) if end >= max(ends) - 1e-6), key=abs) for lane in range(len(ends))]
            for ends in self.usable_end_s_m
        ]

    def lane_guidance(self, edge_index: int, lane: int, s_m: float) -> tuple[int, float]:
        """Lane changes needed to stay on the route, and the distance left to make them.

        :param edge_index: the route edge at the ego's arc length (:meth:`locate`)
        :param lane: the ego's lane index on that edge
        :return: (signed lane changes to the nearest lane of the edge that goes on farthest along the route, positive
            to the left; distance [m] from ``s_m`` to where the ego's lane leaves the route, 0 if it already has)
        """
        ends = self.usable_end_s_m[edge_index]
        lane = clamp(lane, 0, len(ends) - 1)
        return self._guidance_change[edge_index][lane], max(ends[lane] - s_m, 0.0)

    def next_lane(self, edge_index: int, lane: int) -> int:
        """The lane of route edge ``edge_index + 1`` reached from ``lane`` of edge ``edge_index`` (from the nearest lane
        with a connection when ``lane`` has none)."""
        links = self.lane_links[edge_index]
        return links[min(links, key=lambda j: (abs(j - lane), j))]

    def project(self, x_m: float, y_m: float, hint: int = -1) -> tuple[float, float, int]:
        """Arc length and signed lateral distance (positive to the left) of a point.

        :param hint: index of the last projection: the nearest sample is then found by walking from it (a car
            moves a few samples per step); -1 searches the whole line
        :return: (s [m], lateral [m], index of the nearest sample: the next ``hint``)
        """
        xs, ys = self._x, self._y
        last = len(xs) - 1
        if hint < 0:
            k = int(np.argmin((self.x_m - x_m) ** 2 + (self.y_m - y_m) ** 2))
        else:
            k = min(hint, last)
            best = (xs[k] - x_m) ** 2 + (ys[k] - y_m) ** 2
            for direction in (1, -1):
                while 0 <= k + direction <= last:
                    d2 = (xs[k + direction] - x_m) ** 2 + (ys[k + direction] - y_m) ** 2
                    if d2 >= best:
                        break
                    k, best = k + direction, d2
            if best > _LOCAL_SEARCH_LIMIT_M**2:  # jumped (or a local minimum of a winding line): search everywhere
                return self.project(x_m, y_m, -1)
        heading = self._heading[k]
        c, s = math.cos(heading), math.sin(heading)
        dx, dy = x_m - xs[k], y_m - ys[k]
        along = clamp(self._s[k] + c * dx + s * dy, 0.0, self.length_m)
        return along, c * dy - s * dx, k

    def sample_index(self, s_m: float) -> int:
        """Index of the sample nearest arc length ``s_m`` (clamped to the line)."""
        return clamp(int(s_m / STEP_M + 0.5), 0, len(self._s) - 1)

    def at(self, values: list[float], s_m: float) -> float:
        """Value of a per-sample list (:attr:`heading_list`, :attr:`curvature_list`) at arc length ``s_m`` (clamped)."""
        return values[self.sample_index(s_m)]

    def next_junction(self, s_m: float) -> Junction | None:
        """The first junction not yet left at arc length ``s_m`` (the one inside which the ego may be)."""
        k = bisect.bisect_right(self._junction_exit, s_m)
        return self.junctions[k] if k < len(self.junctions) else None

    def edge_index_at(self, s_m: float) -> int:
        """Route edge index of arc length ``s_m`` (junction gaps go to the next edge)."""
        ends = self.edge_end_list
        return min(bisect.bisect_left(ends, s_m), len(ends) - 1)

    def locate(self, s_m: float) -> tuple[int, float]:
        """Route edge index (:meth:`edge_index_at`) and position along it [m] of arc length ``s_m``."""
        k = self.edge_index_at(s_m)
        start = self.edge_start_list[k]
        return k, clamp(s_m - start, 0.0, self.edge_end_list[k] - start)


class _Polyline:
    """A polyline grown shape by shape, with its running length."""

    def __init__(self) -> None:
        self.points: list[tuple[float, float]] = []
        self.length_m = 0.0

    def extend(self, shape: list[tuple[float, float]]) -> float:
        """Append a lane shape (dropping a repeated joint point); return the arc length where the shape starts."""
        start = None
        for x, y in shape:
            if self.points:
                step = float(np.hypot(x - self.points[-1][0], y - self.points[-1][1]))
                if step <= 1e-6:
                    start = self.length_m if start is None else start
                    continue
                self.length_m += step
            start = self.length_m if start is None else start
            self.points.append((float(x), float(y)))
        return self.length_m if start is None else start


#: part of an edge (from its start) over which the reference line changes lanes where the lane chain needs it
LANE_CHANGE_FRACTION = 0.6


def _lane_chain(edges: list[Any], connections: list[list[Any]]) -> list[Any]:
    """The connection used at each junction of the route: fewest lane changes along the route, then nearest the
    middle lanes (dynamic programming backwards from the last edge)."""
    if not connections:
        return []
    last = edges[-1].getLaneNumber()
    # cost[j]: lane changes (plus a small pull to the middle) from entering edge k on lane j to the route's end
    cost = [1e-3 * abs(j - (last - 1) / 2.0) for j in range(last)]
    choice: list[dict[int, Any]] = []
    for k in range(len(connections) - 1, -1, -1):
        n = edges[k].getLaneNumber()
        best_leave: dict[int, tuple[float, Any]] = {}
        for c in connections[k]:
            value = cost[c.getToLane().getIndex()]
            lane = c.getFromLane().getIndex()
            if lane not in best_leave or value < best_leave[lane][0]:
                best_leave[lane] = (value, c)
        # entering edge k on lane j and leaving it from lane i costs |i - j| lane changes
        cost = [min(v + abs(i - j) for i, (v, _) in best_leave.items()) + 1e-3 * abs(j - (n - 1) / 2.0) for j in range(n)]
        choice.append({j: min(best_leave.items(), key=lambda item: item[1][0] + abs(item[0] - j))[1][1] for j in range(n)})
    choice.reverse()
    chain = []
    lane = min(range(edges[0].getLaneNumber()), key=cost.__getitem__)
    for k in range(len(connections)):
        connection = choice[k][lane]
        chain.append(connection)
        lane = connection.getToLane().getIndex()
    return chain


def _extend_edge(line: _Polyline, edge: Any, entry: int, leave: int, lane_marks: list[tuple[float, float]]) -> float:
    """Append an edge to the line, along lane ``entry`` changing smoothly to lane ``leave`` (smoothstep over the first
    :data:`LANE_CHANGE_FRACTION` of the edge); record the lane position knots; return the edge's start arc length."""
    if entry == leave:
        start = line.extend(edge.getLane(leave).getShape())
        lane_marks += [(start, float(leave)), (line.length_m, float(leave))]
        return start
    a = LineString(edge.getLane(entry).getShape())
    b = LineString(edge.getLane(leave).getShape())
    n = max(int(max(a.length, b.length) / STEP_M), 2)
    fraction = np.linspace(0.0, 1.0, n + 1)
    blend = np.clip(fraction / LANE_CHANGE_FRACTION, 0.0, 1.0)
    weight = blend * blend * (3.0 - 2.0 * blend)
    shape = []
    for f, w in zip(fraction, weight, strict=True):
        pa, pb = a.interpolate(f, normalized=True), b.interpolate(f, normalized=True)
        shape.append(((1.0 - w) * pa.x + w * pb.x, (1.0 - w) * pa.y + w * pb.y))
    start = line.extend(shape)
    length = line.length_m - start
    lane_marks += [(start + length * f, entry + (leave - entry) * w) for f, w in zip(fraction, weight, strict=True)]
    return start


class CurveSpeeds:
    """The highest speed from which a car braking at ``decel_m_s2`` takes every bend within ``reach_m`` ahead at no more
    than ``lateral_accel_m_s2``, along a line sampled every :data:`STEP_M`.

    :param s_m: arc length of the samples [m]
    :param curvature_1_m: curvature at the samples [1/m]
    """

    def __init__(self, s_m: NDArray[np.float64], curvature_1_m: NDArray[np.float64]) -> None:
        self.s_m = np.asarray(s_m, dtype=np.float64)
        self.abs_curvature_1_m = np.abs(np.asarray(curvature_1_m, dtype=np.float64))
        #: bent samples (non-zero curvature) before sample j, at j (a window without any is straight)
        self._bent_before: list[int] = [0, *np.cumsum(self.abs_curvature_1_m != 0.0).tolist()]
        self._ratios: dict[float, NDArray[np.float64]] = {}  # lateral acceleration -> a_lat / |kappa| per sample

    def speed_m_s(self, s_m: float, lateral_accel_m_s2: float, decel_m_s2: float, reach_m: float) -> float:
        """``min_j sqrt(a_lat / |kappa_j| + 2 b d_j)`` over the samples ``j`` at distances ``d_j`` in [0, reach] from
        ``s_m`` (``inf`` on a straight) [m/s]."""
        n = len(self._bent_before) - 1
        first = clamp(int(s_m / STEP_M), 0, n - 1)
        last = min(int((s_m + reach_m) / STEP_M) + 1, n - 1)
        if self._bent_before[last + 1] <= self._bent_before[first]:
            return math.inf
        ratio = self._ratios.get(lateral_accel_m_s2)
        if ratio is None:
            with np.errstate(divide="ignore"):
                ratio = self._ratios[lateral_accel_m_s2] = lateral_accel_m_s2 / self.abs_curvature_1_m
        squared = self.s_m[first : last + 1] - s_m
        np.maximum(squared, 0.0, out=squared)
        squared *= 2.0 * decel_m_s2
        squared += ratio[first : last + 1]
        return math.sqrt(squared.min())
