"""The road networks: plain-XML sources, building them with SUMO's ``netconvert``, and checking input files.

Every network lives in ``sumo_nets/`` as plain-XML sources (nodes, edges with shapes, the shared edge types) next
to the ``.net.xml`` that ``netconvert`` from the ``eclipse-sumo`` wheel builds from them, a route/flow file and the
shared vehicle types. The built nets are committed; :func:`build_network` rebuilds one and the tests check that a
rebuild matches the committed file (outside netconvert's header comment, which records the date and paths).
``python -m eadrl.envs.road.networks`` rebuilds all of them (``--check`` only compares).

libsumo crashes the whole process (segmentation fault) on a malformed XML file, so every file is parsed here
first (:func:`check_sumo_file`) and a bad one raises ``ValueError`` before SUMO sees it; :func:`check_sumo_accepts`
also has the ``sumo`` binary load the files in a subprocess and reports SUMO's own error.

Own networks: :func:`ego_route_edges` finds the ego's route in any route file (a ``<route>``, a ``<vehicle>`` or
``<flow>`` with a route, or a ``<trip>`` / ``<flow>`` given by its ends, routed here with sumolib), and
:func:`traffic_window_s` / :func:`traffic_window_problem` tell when the file's traffic departs, so a run that would
begin before (or after) all of it is caught.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import itertools
import math
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eadrl.data_paths import SUMO_NETS_DIR

NETS_DIR = SUMO_NETS_DIR
TYPE_FILE = NETS_DIR / "road.typ.xml"
VTYPE_FILE = NETS_DIR / "vtypes.add.xml"
#: vehicle types of :data:`VTYPE_FILE` (prefixed so that a user's route file may define its own ``car``)
CAR_VTYPE, TRUCK_VTYPE, EGO_VTYPE = "eadrl_car", "eadrl_truck", "eadrl_ego"

#: netconvert options of every network: no U-turn connections, rounded junction corners, fixed-time signal
#: programs, and node coordinates kept as written (no shift of the origin), so SUMO x/y are the source x/y.
NETCONVERT_OPTIONS: tuple[str, ...] = (
    "--no-turnarounds",
    "true",
    "--junctions.corner-detail",
    "5",
    "--tls.default-type",
    "static",
    "--offset.disable-normalization",
    "true",
)

_HEADER = re.compile(r"<!--.*?-->\s*", re.DOTALL)


@dataclass(frozen=True)
class NetworkSpec:
    """One bundled network.

    :param name: network name (``config["network"]``)
    :param node_file: plain-XML node file in ``sumo_nets/``
    :param edge_file: plain-XML edge file
    :param route_file: routes and flows (the ego routes are routes of this file)
    :param default_route: the ego route used when the config names none
    :param description: what the network is
    """

    name: str
    node_file: str
    edge_file: str
    route_file: str
    default_route: str
    description: str

    @property
    def net_file(self) -> Path:
        """The built network next to the sources."""
        return NETS_DIR / f"{self.name}.net.xml"

    @property
    def sources(self) -> tuple[Path, ...]:
        return (NETS_DIR / self.node_file, NETS_DIR / self.edge_file, TYPE_FILE)


NETWORKS: dict[str, NetworkSpec] = {
    spec.name: spec
    for spec in (
        NetworkSpec(
            "highway", "highway.nod.xml", "highway.edg.xml", "highway.rou.xml", "main", "straight three-lane highway, 3 km"
        ),
        NetworkSpec(
            "bends",
            "bends.nod.xml",
            "bends.edg.xml",
            "bends.rou.xml",
            "main",
            "three-lane highway with an S-bend and a 200 m curve",
        ),
        NetworkSpec(
            "intersection_tls",
            "intersection_tls.nod.xml",
            "intersection.edg.xml",
            "intersection.rou.xml",
            "straight",
            "signalised four-arm crossing of a two-lane main road and a minor road",
        ),
        NetworkSpec(
            "intersection_priority",
            "intersection_priority.nod.xml",
            "intersection.edg.xml",
            "intersection.rou.xml",
            "straight",
            "unsignalised (priority) four-arm crossing of a two-lane main road and a minor road",
        ),
        NetworkSpec(
            "test_road",
            "test_road.nod.xml",
            "test_road.edg.xml",
            "test_road.rou.xml",
            "main",
            "the EADRL test road (Fig. 3b): straight, S-bend, curve, signalised and priority intersections",
        ),
    )
}


def network_spec(name: str) -> NetworkSpec:
    """The bundled network ``name`` (``ValueError`` listing the valid names otherwise)."""
    try:
        return NETWORKS[name]
    except KeyError:
        raise ValueError(f"unknown road network {name!r}; bundled networks: {', '.join(NETWORKS)}") from None


def sumo_home() -> str:
    """SUMO_HOME of the ``eclipse-sumo`` wheel (set in the environment if unset, as sumolib and libsumo expect)."""
    if "SUMO_HOME" not in os.environ:
        import sumo

        os.environ["SUMO_HOME"] = sumo.SUMO_HOME
    return os.environ["SUMO_HOME"]


def sumo_binary(name: str) -> str:
    """Path of a SUMO executable (``netconvert``, ``sumo``, ``sumo-gui``) of the installed SUMO."""
    sumo_home()
    import sumolib

    return str(sumolib.checkBinary(name))


def build_network(spec: NetworkSpec, output: Path) -> Path:
    """Build ``spec``'s plain-XML sources into ``output`` with netconvert (about 0.1 s).

    :raises RuntimeError: netconvert failed (its message is included)
    """
    command = [
        sumo_binary("netconvert"),
        "--node-files",
        str(NETS_DIR / spec.node_file),
        "--edge-files",
        str(NETS_DIR / spec.edge_file),
        "--type-files",
        str(TYPE_FILE),
        "--output-file",
        str(output),
        *NETCONVERT_OPTIONS,
    ]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"netconvert failed for network {spec.name!r}:\n{result.stderr.strip()}")
    return output


def net_body(path: Path) -> str:
    """A net file's text without netconvert's leading header comment (date, options, paths)."""
    return _HEADER.sub("", Path(path).read_text(encoding="utf-8"), count=1)


def rebuild_matches(spec: NetworkSpec) -> bool:
    """True if building ``spec`` now gives the committed net (header comment aside)."""
    with tempfile.TemporaryDirectory() as tmp:
        built = build_network(spec, Path(tmp) / spec.net_file.name)
        return net_body(built) == net_body(spec.net_file)


def check_sumo_file(path: str | Path, root: str, what: str) -> Path:
    """Check that ``path`` is a readable, well-formed SUMO XML file whose root element is ``root``.

    Parsed results are cached per (path, size, modification time).

    :param what: the config setting it came from, for the message (``"net_file"``)
    :raises ValueError: missing, unreadable, malformed or of the wrong kind
    """
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"{what}: {str(path)!r} does not exist (expected a SUMO {root} file)")
    stat = file.stat()
    _check_parsed(str(file.resolve()), stat.st_size, stat.st_mtime_ns, root, what)
    return file


@functools.lru_cache(maxsize=64)
def _check_parsed(path: str, size: int, mtime_ns: int, root: str, what: str) -> None:
    del size, mtime_ns  # cache key only
    try:
        tag = ET.parse(path).getroot().tag
    except ET.ParseError as error:
        raise ValueError(f"{what}: {path!r} is not well-formed XML ({error})") from None
    if tag != root:
        raise ValueError(f"{what}: {path!r} has root element <{tag}>, expected a SUMO <{root}> file")


#: kinds of route-file elements that can give the ego's route, as :func:`ego_route_edges` names them
ROUTE_KINDS: tuple[str, ...] = ("route", "vehicle", "trip", "flow")
#: the vehicle class the ego's route must allow (:data:`EGO_VTYPE` is a passenger car)
EGO_VCLASS = "passenger"
#: most ids of one kind an error message lists
_LISTED_IDS = 12


@dataclass(frozen=True)
class RouteSource:
    """One element of a route file that can give the ego's route.

    :param kind: one of :data:`ROUTE_KINDS`
    :param id: its id
    :param edges: the edges of a whole route (a ``<route>``, or one embedded in a vehicle or flow)
    :param route_ref: the ``route=`` attribute of a vehicle or flow (a route id)
    :param from_edge: first edge of a trip or flow given by its ends (``from``)
    :param to_edge: last edge (``to``)
    :param via: edges the trip must pass (``via``)
    :param from_junction: start junction of a trip given by junctions (``fromJunction``)
    :param to_junction: end junction (``toJunction``)
    :param unusable: why it cannot be the ego's route ("" if it can)
    """

    kind: str
    id: str
    edges: tuple[str, ...] = ()
    route_ref: str = ""
    from_edge: str = ""
    to_edge: str = ""
    via: tuple[str, ...] = ()
    from_junction: str = ""
    to_junction: str = ""
    unusable: str = ""


@dataclass(frozen=True)
class RouteFileContents:
    """What a route file holds (:func:`read_route_file`).

    :param path: the file
    :param routes: ``<route id>`` (also those inside a ``<routeDistribution>``) by id
    :param vehicles: vehicles, trips and flows by id (one id space in SUMO), in file order
    :param distributions: ``<routeDistribution id>`` -> the ids of its routes
    :param other_tags: count of every other top-level element (``vType``, ``person``, ...)
    :param first_depart_s: earliest departure of its traffic (vehicles, trips, flows' ``begin``; ``-inf`` when a
        flow has no ``begin``, so starts with the simulation); None without traffic
    :param last_depart_s: latest departure (flows' ``end``; ``inf`` for a flow without ``end``); None without traffic
    """

    path: str
    routes: dict[str, RouteSource]
    vehicles: dict[str, RouteSource]
    distributions: dict[str, tuple[str, ...]]
    other_tags: dict[str, int]
    first_depart_s: float | None
    last_depart_s: float | None

    def ids_text(self) -> str:
        """The usable ids of every kind, for messages (``routes: a, b; trips: t0, t1, ... (998 more)``)."""
        groups: dict[str, list[str]] = {kind: [] for kind in ROUTE_KINDS}
        for source in (*self.routes.values(), *self.vehicles.values()):
            if not source.unusable:
                groups[source.kind].append(source.id)
        parts = []
        for kind, ids in groups.items():
            if ids:
                more = f", ... ({len(ids) - _LISTED_IDS} more)" if len(ids) > _LISTED_IDS else ""
                parts.append(f"{kind}s: {', '.join(ids[:_LISTED_IDS])}{more}")
        if parts:
            return "; ".join(parts)
        held = ", ".join(f"<{tag}> x{n}" for tag, n in self.other_tags.items())
        unusable = [s for s in self.vehicles.values() if s.unusable]
        if unusable:
            held = ", ".join(filter(None, [held, *(f"<{s.kind} id={s.id!r}> ({s.unusable})" for s in unusable[:3])]))
        return f"the file has no <route>, <vehicle>, <trip> or <flow> that can give a route (it holds {held or 'nothing'})"


_TIME_FORMAT = re.compile(r"(?:(?:(\d+):)?(\d+):)?(\d+):(\d+(?:\.\d*)?)")


def sumo_time_s(text: str | None) -> float | None:
    """A SUMO time value in seconds (``"25205"``, ``"25205.5"``, ``"7:00:05"``, ``"1:07:00:05"``); None for an
    absent or non-numeric one (``"triggered"``, ``"now"``, ``"begin"``)."""
    if text is None:
        return None
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        pass
    match = _TIME_FORMAT.fullmatch(text)
    if not match:
        return None
    days, hours, minutes, seconds = (float(g) if g else 0.0 for g in match.groups())
    return ((days * 24 + hours) * 60 + minutes) * 60 + seconds


def _trip_source(kind: str, element: ET.Element) -> RouteSource:
    """A trip or flow (also a vehicle without a route) given by its ends, edges or junctions."""
    ident = element.get("id", "")
    if element.get("from") or element.get("to"):
        if not (element.get("from") and element.get("to")):
            return RouteSource(kind, ident, unusable="it needs both 'from' and 'to'")
        from_edge, to_edge, via = element.get("from", ""), element.get("to", ""), tuple(element.get("via", "").split())
        return RouteSource(kind, ident, from_edge=from_edge, to_edge=to_edge, via=via)
    if element.get("fromJunction") and element.get("toJunction"):
        return RouteSource(
            kind, ident, from_junction=element.get("fromJunction", ""), to_junction=element.get("toJunction", ""),
            via=tuple(element.get("via", "").split()),
        )  # fmt: skip
    if element.get("fromTaz") or element.get("toTaz"):
        return RouteSource(kind, ident, unusable="a trip between TAZ districts; give one by edges or junctions")
    return RouteSource(kind, ident, unusable="it has no route, 'route=', 'from'/'to' or 'fromJunction'/'toJunction'")


def _route_source(kind: str, ident: str, route: ET.Element) -> RouteSource:
    edges = tuple(route.get("edges", "").split())
    return RouteSource(kind, ident, edges=edges, unusable="" if edges else "its route has no edges")


def _vehicle_source(kind: str, element: ET.Element) -> RouteSource:
    ident = element.get("id", "")
    embedded = element.find("route")
    if embedded is not None:
        return _route_source(kind, ident, embedded)
    if element.get("route"):
        return RouteSource(kind, ident, route_ref=element.get("route", ""))
    return _trip_source(kind, element)


@functools.lru_cache(maxsize=32)
def _parse_route_file(path: str, size: int, mtime_ns: int) -> RouteFileContents:
    del size, mtime_ns  # cache key only
    root = ET.parse(path).getroot()
    routes: dict[str, RouteSource] = {}
    vehicles: dict[str, RouteSource] = {}
    distributions: dict[str, tuple[str, ...]] = {}
    other: dict[str, int] = {}
    firsts: list[float] = []
    lasts: list[float] = []
    for element in root:
        tag, ident = element.tag, element.get("id", "")
        if tag == "route" and ident:
            routes[ident] = _route_source("route", ident, element)
        elif tag == "routeDistribution" and ident:
            members = [r for r in element.iter("route") if r.get("id")]
            for route in members:
                routes[route.get("id", "")] = _route_source("route", route.get("id", ""), route)
            distributions[ident] = tuple(r.get("id", "") for r in members)
        elif tag in ("vehicle", "trip", "flow") and ident:
            vehicles[ident] = _vehicle_source(tag, element) if tag != "trip" else _trip_source(tag, element)
            if tag == "flow":
                begin, end = sumo_time_s(element.get("begin")), sumo_time_s(element.get("end"))
                firsts.append(-math.inf if begin is None else begin)
                lasts.append(math.inf if end is None else end)
            elif (depart := sumo_time_s(element.get("depart"))) is not None:
                firsts.append(depart)
                lasts.append(depart)
        else:
            other[tag] = other.get(tag, 0) + 1
            if tag in ("person", "container") and (depart := sumo_time_s(element.get("depart"))) is not None:
                firsts.append(depart)
                lasts.append(depart)
    return RouteFileContents(
        path, routes, vehicles, distributions, other, min(firsts) if firsts else None, max(lasts) if lasts else None
    )


def read_route_file(route_file: str | Path) -> RouteFileContents:
    """The routes, vehicles, trips and flows of a (checked) route file and the times of its traffic (cached per file
    version).

    :raises ValueError: missing, malformed or not a ``<routes>`` file
    """
    file = check_sumo_file(route_file, "routes", "route_file")
    stat = file.stat()
    return _parse_route_file(str(file.resolve()), stat.st_size, stat.st_mtime_ns)


def traffic_window_s(route_file: str | Path) -> tuple[float, float] | None:
    """Earliest and latest departure of a route file's traffic [s]: vehicles' and trips' ``depart``, flows' ``begin``
    and ``end`` (``-inf`` / ``inf`` where a flow has none: it starts with the simulation / runs to its end); None if the
    file has no traffic."""
    contents = read_route_file(route_file)
    if contents.first_depart_s is None or contents.last_depart_s is None:
        return None
    return contents.first_depart_s, contents.last_depart_s


def traffic_window_problem(route_file: str | Path, begin_s: float, warmup_s: float) -> str | None:
    """Why the warm traffic states of a run starting at ``begin_s`` would hold no traffic, or None if they will.

    The warm-up runs from ``begin_s`` for ``warmup_s``; it finds no traffic if the file has none, if its first vehicle
    departs after the warm-up, or if the last departs before ``begin_s`` (SUMO skips departures before the begin).
    """

    def seconds(value: float) -> str:
        return f"{value:,.0f} s" if math.isfinite(value) else ("the simulation begin" if value < 0 else "the end")

    window = traffic_window_s(route_file)
    if window is None:
        return f"route_file {str(route_file)!r} has no vehicles, trips or flows: the ego drives alone"
    first, last = window
    span = f"departs from {seconds(first)} to {seconds(last)}"
    if first > begin_s + warmup_s:
        return (
            f"the traffic of route_file {str(route_file)!r} starts at {seconds(first)} but begin_s is {begin_s:g} "
            f"(warm-up to {begin_s + warmup_s:g} s): every episode would start with the ego alone; set begin_s: {first:g}"
        )
    if last < begin_s:
        return (
            f"the traffic of route_file {str(route_file)!r} {span} but begin_s is {begin_s:g}: no vehicle would enter; "
            f"set begin_s to {max(first, 0.0):g} or later, before {last:g}"
        )
    return None


def _route_id_error(contents: RouteFileContents, route_id: str) -> ValueError:
    what = "name the ego's route" if not route_id else f"{route_id!r} is not an id"
    return ValueError(
        f"RoadConfig.route: {what} in route_file {contents.path!r} (a <route>, <vehicle>, <trip> or <flow> id); "
        f"{contents.ids_text()}"
    )


def _is_normal(edge: Any) -> bool:
    return bool(edge.getFunction() != "internal")


def _fastest(net: Any, starts: list[Any], ends: list[Any]) -> tuple[Any, ...] | None:
    """The fastest passenger-car path from any of ``starts`` to any of ``ends`` (None if there is none)."""
    best: tuple[float, tuple[Any, ...]] | None = None
    for start in starts:
        for end in ends:
            if start is end:
                path, cost = (start,), start.getLength() / start.getSpeed()
            else:
                path, cost = net.getFastestPath(start, end, vClass=EGO_VCLASS)
            if path is not None and (best is None or cost < best[0]):
                best = (cost, tuple(path))
    return None if best is None else best[1]


def _trip_edges(net: Any, source: RouteSource, where: str) -> tuple[str, ...]:
    """Route a trip or flow given by its ends (and ``via``) for a passenger car."""

    def edge(ident: str, role: str) -> Any:
        if not net.hasEdge(ident):
            raise ValueError(f"{where}: its {role} edge {ident!r} is not in the net")
        found = net.getEdge(ident)
        if not found.allows(EGO_VCLASS):
            raise ValueError(f"{where}: its {role} edge {ident!r} does not allow passenger cars (the ego's class)")
        return found

    def node(ident: str, role: str, outgoing: bool) -> list[Any]:
        if not net.hasNode(ident):
            raise ValueError(f"{where}: its {role} junction {ident!r} is not in the net")
        edges = net.getNode(ident).getOutgoing() if outgoing else net.getNode(ident).getIncoming()
        usable = [e for e in edges if _is_normal(e) and e.allows(EGO_VCLASS)]
        if not usable:
            direction = "leaves" if outgoing else "enters"
            raise ValueError(f"{where}: no edge open to passenger cars {direction} its {role} junction {ident!r}")
        return usable

    if source.from_edge:
        legs = [[edge(source.from_edge, "from")], *([edge(v, "via")] for v in source.via), [edge(source.to_edge, "to")]]
    else:
        legs = [
            node(source.from_junction, "from", outgoing=True),
            *([edge(v, "via")] for v in source.via),
            node(source.to_junction, "to", outgoing=False),
        ]
    path: list[Any] = []
    for starts, ends in itertools.pairwise(legs):
        leg = _fastest(net, [path[-1]] if path else starts, ends)
        if leg is None:
            a = path[-1].getID() if path else " / ".join(e.getID() for e in starts)
            b = " / ".join(e.getID() for e in ends)
            raise ValueError(f"{where}: the net has no path for passenger cars from {a} to {b}")
        path.extend(leg[1:] if path else leg)
    return tuple(e.getID() for e in path)


def _check_edges(net: Any, edges: tuple[str, ...], where: str) -> tuple[str, ...]:
    if not edges:
        raise ValueError(f"{where}: the route has no edges")
    missing = [e for e in edges if not net.hasEdge(e)]
    if missing:
        raise ValueError(f"{where}: edges {', '.join(missing)} are not in the net")
    closed = [e for e in edges if not net.getEdge(e).allows(EGO_VCLASS)]
    if closed:
        raise ValueError(f"{where}: edges {', '.join(closed)} do not allow passenger cars (the ego's class)")
    for a, b in itertools.pairwise(edges):
        if net.getEdge(b) not in net.getEdge(a).getOutgoing():
            raise ValueError(f"{where}: edges {a!r} and {b!r} follow each other on the route but are not connected")
    return edges


@functools.lru_cache(maxsize=64)
def _resolve_route(net_key: tuple[str, int, int], route_key: tuple[str, int, int], route_id: str) -> tuple[str, ...]:
    from eadrl.envs.road.route import load_net

    contents = _parse_route_file(*route_key)
    source = contents.routes.get(route_id) or contents.vehicles.get(route_id)
    if source is None:
        raise _route_id_error(contents, route_id)
    where = f"RoadConfig.route: <{source.kind} id={route_id!r}> of {contents.path!r} (net {net_key[0]!r})"
    if source.unusable:
        raise ValueError(f"{where} cannot be the ego's route: {source.unusable}; {contents.ids_text()}")
    net = load_net(net_key[0])
    if source.route_ref:
        if source.route_ref in contents.distributions:
            members = ", ".join(contents.distributions[source.route_ref]) or "none"
            raise ValueError(f"{where} drives a route distribution; name one of its routes instead: {members}")
        if source.route_ref not in contents.routes:
            raise ValueError(f"{where} names route {source.route_ref!r}, which the file does not define")
        return _check_edges(net, contents.routes[source.route_ref].edges, where)
    if source.edges:
        return _check_edges(net, source.edges, where)
    return _trip_edges(net, source, where)


def _file_key(path: str | Path, what: str, root: str) -> tuple[str, int, int]:
    file = check_sumo_file(path, root, what)
    stat = file.stat()
    return str(file.resolve()), stat.st_size, stat.st_mtime_ns


def ego_route_edges(net_file: str | Path, route_file: str | Path, route_id: str) -> tuple[str, ...]:
    """The edges of the ego's route ``route_id`` of ``route_file`` (cached per file versions).

    ``route_id`` may name a ``<route>``; a ``<vehicle>`` or ``<flow>`` with an embedded ``<route edges>`` or a
    ``route=`` attribute; or a ``<trip>`` or ``<flow>`` given by ``from``/``to`` edges (and ``via`` edges) or by
    ``fromJunction``/``toJunction``, routed here as SUMO routes trips: the fastest path at the speed limits, on edges
    open to passenger cars (the ego's class). A route id is looked up before vehicle ids (SUMO keeps them apart).

    :raises ValueError: a missing or malformed file; ``route_id`` empty or not in the file (the message lists the
        file's usable ids of every kind, or says what it holds instead); edges not in the net, closed to passenger
        cars or not connected; no path between a trip's ends
    """
    return _resolve_route(
        _file_key(net_file, "net_file", "net"), _file_key(route_file, "route_file", "routes"), str(route_id or "")
    )


#: options of :func:`check_sumo_accepts`' trial run besides the files and times
_TRIAL_OPTIONS: tuple[str, ...] = ("--no-step-log", "true", "--duration-log.disable", "true", "--no-warnings", "true")
#: the longest a trial run may take [s]
_TRIAL_TIMEOUT_S = 300.0


def _sumo_errors(output: str) -> str:
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("Error")]
    return "\n".join(errors or lines[-5:]) or "no message"


def _trial(files: list[tuple[str, str]], options: tuple[str, ...], begin_s: float) -> str | None:
    """Run the ``sumo`` binary on ``files`` ((option, path) pairs) for one second; SUMO's errors, or None."""
    command = [sumo_binary("sumo")]
    for option, path in files:
        command += [option, path]
    command += ["--begin", f"{begin_s:g}", "--end", f"{begin_s + 1:g}", *_TRIAL_OPTIONS]
    if not {"-s", "--route-steps"} & {o.split("=")[0] for o in options}:
        command += ["--route-steps", "0"]  # load the whole route file now, so an error anywhere in it shows
    command += list(options)
    try:
        result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=_TRIAL_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return None  # too big to try whole: leave it to the simulation
    return None if result.returncode == 0 else _sumo_errors(result.stderr + result.stdout)


#: hint added to SUMO's message when it names a junction it does not know
_JUNCTION_TAZ_HINT = "trips between junctions (fromJunction, toJunction) need SUMO option --junction-taz; add it to sumo_args"


def _accepted_marker(cache_dir: Path, keys: list[tuple[str, int, int]], options: tuple[str, ...], begin_s: float) -> Path:
    """The file that records a passed check of these file contents, options and SUMO binary."""
    digest = hashlib.sha256()
    binary = Path(sumo_binary("sumo"))
    digest.update(repr((str(binary), binary.stat().st_mtime_ns, options, begin_s)).encode())
    for path, _, _ in keys:
        digest.update(path.encode())
        digest.update(Path(path).read_bytes())
    return cache_dir / "sumo_checked" / f"{digest.hexdigest()[:24]}.ok"


@functools.lru_cache(maxsize=64)
def _check_accepted(
    net: tuple[str, int, int], routes: tuple[str, int, int], additional: tuple[tuple[str, int, int], ...],
    options: tuple[str, ...], begin_s: float, cache_dir: str,
) -> None:  # fmt: skip
    marker = _accepted_marker(Path(cache_dir), [net, routes, *additional], options, begin_s) if cache_dir else None
    if marker is not None and marker.is_file():
        return
    extra = ",".join(a[0] for a in additional)
    files = [("-n", net[0]), ("-r", routes[0])] + ([("-a", extra)] if extra else [])
    message = _trial(files, options, begin_s)
    if message is None:
        if marker is not None:
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.touch()
        return
    # Find the file at fault: the net alone, then with the additional files, then without the options.
    if _trial([("-n", net[0])], (), begin_s) is not None:
        culprit = f"net_file {net[0]!r}"
    elif extra and _trial([files[0], files[2]], (), begin_s) is not None:
        culprit = f"the additional files {extra!r} (with net_file {net[0]!r})"
    elif options and _trial(files, (), begin_s) is None:
        culprit = f"the SUMO options {' '.join(options)!r} (sumo_args)"
    else:
        culprit = f"route_file {routes[0]!r} (with net_file {net[0]!r})"
    if "junction" in message.lower() and "--junction-taz" not in options:
        message += f"\n({_JUNCTION_TAZ_HINT})"
    raise ValueError(f"SUMO does not accept {culprit}:\n{message}")


def check_sumo_accepts(
    net_file: str | Path,
    route_file: str | Path,
    additional_files: tuple[str | Path, ...] = (VTYPE_FILE,),
    options: tuple[str, ...] = (),
    begin_s: float = 0.0,
    cache_dir: str | Path | None = None,
) -> None:
    """Check that SUMO itself loads the files: run the ``sumo`` binary in a subprocess (libsumo would crash the
    process on a bad file) for one simulated second from ``begin_s``, with the whole route file loaded at once.

    Cached in the process per file versions, options and begin time and, with ``cache_dir``, on disk per file
    contents. Cost: about 0.15 s for a bundled network; 3 s for an 11 MB net (a 30 x 30 grid) with 18,000 trips
    (2 s of it loading the net).

    :param additional_files: ``-a`` files (default: the bundled vehicle types, which the route files use)
    :param options: further SUMO options of the runs (:meth:`~eadrl.envs.road.config.RoadConfig.extra_sumo_args`),
        checked too
    :param cache_dir: folder for the record of passed checks (None: only the in-process cache)
    :raises ValueError: a file is missing or malformed, or SUMO refuses them; the message names the file at fault (or
        the options) and gives SUMO's error
    """
    _check_accepted(
        _file_key(net_file, "net_file", "net"),
        _file_key(route_file, "route_file", "routes"),
        tuple(_file_key(a, "additional file", "additional") for a in additional_files),
        tuple(options),
        float(begin_s),
        str(cache_dir or ""),
    )


def main(argv: list[str] | None = None) -> int:
    """Rebuild the bundled networks (or, with ``--check``, report which differ from their sources)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare rebuilt nets with the committed ones")
    args = parser.parse_args(argv)
    stale = []
    for spec in NETWORKS.values():
        if args.check:
            if not rebuild_matches(spec):
                stale.append(spec.name)
        else:
            build_network(spec, spec.net_file)
            print(f"built {spec.net_file}")
    if stale:
        print(f"out of date: {', '.join(stale)} (run python -m eadrl.envs.road.networks)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
