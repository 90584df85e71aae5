"""The road networks: plain-XML sources, building them with SUMO's ``netconvert``, and checking input files.

Every network lives in ``sumo_nets/`` as plain-XML sources (nodes, edges with shapes, the shared edge types) next
to the ``.net.xml`` that ``netconvert`` from the ``eclipse-sumo`` wheel builds from them, a route/flow file and the
shared vehicle types. The built nets are committed; :func:`build_network` rebuilds one and the tests check that a
rebuild matches the committed file (outside netconvert's header comment, which records the date and paths).
``python -m eadrl.envs.road.networks`` rebuilds all of them (``--check`` only compares).

libsumo crashes the whole process (segmentation fault) on a malformed XML file, so every file is parsed here
first (:func:`check_sumo_file`) and a bad one raises ``ValueError`` before SUMO sees it.
"""

from __future__ import annotations

import argparse
import functools
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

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


@functools.lru_cache(maxsize=32)
def _route_table(path: str, mtime_ns: int) -> dict[str, tuple[str, ...]]:
    del mtime_ns  # cache key only
    return {
        element.get("id", ""): tuple(element.get("edges", "").split())
        for element in ET.parse(path).getroot().iter("route")
        if element.get("id")
    }


def read_routes(route_file: str | Path) -> dict[str, tuple[str, ...]]:
    """Route id -> edge ids of every ``<route>`` with an id in a (checked) route file."""
    file = check_sumo_file(route_file, "routes", "route_file")
    return dict(_route_table(str(file.resolve()), file.stat().st_mtime_ns))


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
