"""Bundled networks: reproducible netconvert builds and the checks on input files; own networks: the ego's route from
any route file, SUMO's own check of the files, the traffic's time window, and the begin_s / sumo_args settings."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from eadrl.envs.road import networks
from eadrl.envs.road.config import RoadConfig, split_sumo_args
from eadrl.envs.road.networks import (
    NETCONVERT_OPTIONS,
    NETWORKS,
    VTYPE_FILE,
    build_network,
    check_sumo_accepts,
    check_sumo_file,
    ego_route_edges,
    net_body,
    network_spec,
    read_route_file,
    sumo_binary,
    sumo_time_s,
    traffic_window_problem,
    traffic_window_s,
)
from eadrl.envs.road.route import load_net


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_rebuild_matches_committed_net(name: str, tmp_path: Path) -> None:
    spec = NETWORKS[name]
    built = build_network(spec, tmp_path / f"{name}.net.xml")
    assert net_body(built) == net_body(spec.net_file), f"{name}: sources changed, run python -m eadrl.envs.road.networks"


def test_net_body_drops_only_the_header() -> None:
    body = net_body(NETWORKS["highway"].net_file)
    assert body.startswith('<?xml version="1.0" encoding="UTF-8"?>') and "generated on" not in body
    assert "<net " in body


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_default_route_and_flows(name: str) -> None:
    spec = NETWORKS[name]
    routes = read_route_file(spec.net_file.with_name(spec.route_file)).routes
    assert spec.default_route in routes
    net = load_net(spec.net_file)
    for source in routes.values():
        assert all(net.hasEdge(e) for e in source.edges)


def test_coordinates_are_not_shifted() -> None:
    # --offset.disable-normalization: SUMO x/y are the plain-XML coordinates (the straight highway lies on y = 0)
    net = load_net(NETWORKS["highway"].net_file)
    assert list(net.getLocationOffset()) == [0.0, 0.0]
    middle = net.getLane("main_1").getShape()
    assert middle[0] == pytest.approx((400.0, 0.0)) and middle[-1] == pytest.approx((3000.0, 0.0))


def test_test_road_has_signalised_and_priority_junctions() -> None:
    net = load_net(NETWORKS["test_road"].net_file)
    assert net.getNode("j1").getType() == "traffic_light"
    assert net.getNode("j2").getType() == "priority"


def test_unknown_network() -> None:
    with pytest.raises(ValueError, match=r"unknown road network 'motorway'.*highway"):
        network_spec("motorway")


def test_missing_malformed_and_wrong_files(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="does not exist"):
        check_sumo_file(tmp_path / "nothing.net.xml", "net", "net_file")
    broken = tmp_path / "broken.net.xml"
    broken.write_text('<net><edge id="a"')
    with pytest.raises(ValueError, match="not well-formed XML"):
        check_sumo_file(broken, "net", "net_file")
    routes = tmp_path / "routes.net.xml"
    routes.write_text("<routes/>")
    with pytest.raises(ValueError, match="root element <routes>, expected a SUMO <net> file"):
        check_sumo_file(routes, "net", "net_file")


# ---------------------------------------------------------------------- own networks
DATA = Path(__file__).parent / "data"
DETOUR_NET = DATA / "detour.net.xml"
#: the cars' way round the bus-only link bus_link
DETOUR = ("west", "up", "down", "exit")


def test_fixture_net_rebuilds_from_its_sources(tmp_path: Path) -> None:
    import subprocess

    built = tmp_path / "detour.net.xml"
    command = [sumo_binary("netconvert"), "-n", str(DATA / "detour.nod.xml"), "-e", str(DATA / "detour.edg.xml")]
    subprocess.run([*command, "-o", str(built), *NETCONVERT_OPTIONS], check=True, capture_output=True)
    assert net_body(built) == net_body(DETOUR_NET)


@pytest.mark.parametrize(
    ("route_file", "route_id", "edges"),
    [
        ("detour_routes.rou.xml", "detour", DETOUR),  # a <route>
        ("detour_routes.rou.xml", "veh_ref", DETOUR),  # a <vehicle route=...>
        ("detour_routes.rou.xml", "veh_embedded", DETOUR),  # a <vehicle> with its own <route edges>
        ("detour_routes.rou.xml", "flow_on_route", DETOUR),  # a <flow route=...>
        ("detour_trips.rou.xml", "t_edges", DETOUR),  # a <trip from to>, routed for a passenger car
        ("detour_trips.rou.xml", "t_via", DETOUR),  # with via
        ("detour_trips.rou.xml", "f_edges", ("west", "up", "down")),  # a <flow from to>
        ("detour_junctions.rou.xml", "t_junctions", DETOUR),  # a <trip fromJunction toJunction>
    ],
)
def test_ego_route_of_every_kind(route_file: str, route_id: str, edges: tuple[str, ...]) -> None:
    assert ego_route_edges(DETOUR_NET, DATA / route_file, route_id) == edges


def test_trips_are_routed_for_passenger_cars() -> None:
    # Without the vehicle class the fastest way is the bus-only link; the ego, a passenger car, takes the detour.
    net = load_net(DETOUR_NET)
    anyone, _ = net.getFastestPath(net.getEdge("west"), net.getEdge("exit"))
    assert [e.getID() for e in anyone] == ["west", "bus_link", "exit"]
    assert ego_route_edges(DETOUR_NET, DATA / "detour_trips.rou.xml", "t_edges") == DETOUR


@pytest.mark.parametrize("route_id", ["", "nope"])
def test_a_missing_route_id_lists_the_ids_of_every_kind(route_id: str) -> None:
    with pytest.raises(ValueError) as error:
        ego_route_edges(DETOUR_NET, DATA / "detour_routes.rou.xml", route_id)
    message = str(error.value)
    assert "detour_routes.rou.xml" in message and "RoadConfig.route" in message
    assert "routes: detour; vehicles: veh_ref, veh_embedded; flows: flow_on_route" in message
    with pytest.raises(ValueError, match=r"trips: t_edges, t_via; flows: f_edges"):
        ego_route_edges(DETOUR_NET, DATA / "detour_trips.rou.xml", route_id)


def test_long_id_lists_are_cut(tmp_path: Path) -> None:
    trips = "".join(f'<trip id="t{k}" depart="{k}" from="west" to="exit"/>' for k in range(100))
    (tmp_path / "many.rou.xml").write_text(f"<routes>{trips}</routes>")
    with pytest.raises(ValueError, match=r"trips: t0, t1, .*, t11, \.\.\. \(88 more\)$"):
        ego_route_edges(DETOUR_NET, tmp_path / "many.rou.xml", "")


def test_a_file_without_routes_says_what_it_holds(tmp_path: Path) -> None:
    (tmp_path / "people.rou.xml").write_text(
        '<routes><vType id="walker" vClass="pedestrian"/><person id="p" depart="0"><walk from="west" to="exit"/></person>'
        '<trip id="taz_trip" depart="0" fromTaz="a" toTaz="b"/></routes>'
    )
    with pytest.raises(ValueError) as error:
        ego_route_edges(DETOUR_NET, tmp_path / "people.rou.xml", "")
    message = str(error.value)
    assert "people.rou.xml" in message and "has no <route>, <vehicle>, <trip> or <flow> that can give a route" in message
    assert "<vType> x1" in message and "<person> x1" in message and "a trip between TAZ districts" in message


@pytest.mark.parametrize(
    ("body", "route_id", "message"),
    [
        ('<route id="r" edges="west nowhere"/>', "r", r"<route id='r'> of .*: edges nowhere are not in the net"),
        ('<route id="r" edges="west down"/>', "r", r"edges 'west' and 'down' follow each other .* not connected"),
        ('<route id="r" edges="west bus_link exit"/>', "r", r"edges bus_link do not allow passenger cars"),
        ('<route id="r" edges=""/>', "r", "cannot be the ego's route: its route has no edges"),
        ('<vehicle id="v" depart="0"><route edges=""/></vehicle>', "v", "its route has no edges"),
        ('<vehicle id="v" depart="0" route="ghost"/>', "v", r"names route 'ghost', which the file does not define"),
        (
            '<routeDistribution id="d"><route id="a" edges="west up down exit"/></routeDistribution>'
            '<vehicle id="v" depart="0" route="d"/>',
            "v",
            r"drives a route distribution; name one of its routes instead: a",
        ),
        ('<trip id="t" depart="0" from="exit" to="west"/>', "t", r"no path for passenger cars from exit to west"),
        ('<trip id="t" depart="0" from="west" to="nowhere"/>', "t", r"its to edge 'nowhere' is not in the net"),
        ('<trip id="t" depart="0" from="west" to="bus_link"/>', "t", r"its to edge 'bus_link' does not allow passenger cars"),
        ('<trip id="t" depart="0" from="west"/>', "t", r"cannot be the ego's route: it needs both 'from' and 'to'"),
        ('<trip id="t" depart="0" fromJunction="w" toJunction="q"/>', "t", r"its to junction 'q' is not in the net"),
        ('<trip id="t" depart="0" fromJunction="x" toJunction="w"/>', "t", r"no edge open to passenger cars leaves"),
    ],
)
def test_bad_ego_routes_are_explained(tmp_path: Path, body: str, route_id: str, message: str) -> None:
    (tmp_path / "bad.rou.xml").write_text(f"<routes>{body}</routes>")
    with pytest.raises(ValueError, match=message) as error:
        ego_route_edges(DETOUR_NET, tmp_path / "bad.rou.xml", route_id)
    assert "bad.rou.xml" in str(error.value)


def test_ego_route_files_are_checked_first(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"route_file: .* does not exist \(expected a SUMO routes file\)"):
        ego_route_edges(DETOUR_NET, tmp_path / "none.rou.xml", "r")
    with pytest.raises(ValueError, match=r"net_file: .* has root element <routes>, expected a SUMO <net> file"):
        ego_route_edges(DATA / "detour_routes.rou.xml", DATA / "detour_routes.rou.xml", "detour")


def test_route_file_routes_are_only_its_routes() -> None:
    assert {k: v.edges for k, v in read_route_file(DATA / "detour_routes.rou.xml").routes.items()} == {"detour": DETOUR}
    assert read_route_file(DATA / "detour_trips.rou.xml").routes == {}


@pytest.mark.parametrize(
    ("text", "seconds"),
    [("25205", 25205.0), ("25205.50", 25205.5), ("7:00:05", 25205.0), ("1:00:00:01", 86401.0), ("triggered", None)],
)
def test_sumo_times(text: str, seconds: float | None) -> None:
    assert sumo_time_s(text) == seconds


def test_traffic_window_and_a_begin_before_the_traffic(tmp_path: Path) -> None:
    trips = DATA / "detour_trips.rou.xml"
    assert traffic_window_s(trips) == (25205.0, 26000.0)
    problem = traffic_window_problem(trips, begin_s=0.0, warmup_s=200.0)
    assert problem is not None and "detour_trips.rou.xml" in problem
    assert "starts at 25,205 s but begin_s is 0" in problem and "set begin_s: 25205" in problem
    assert traffic_window_problem(trips, begin_s=25205.0, warmup_s=200.0) is None
    assert traffic_window_problem(trips, begin_s=25100.0, warmup_s=200.0) is None  # it starts within the warm-up
    late = traffic_window_problem(trips, begin_s=30000.0, warmup_s=200.0)
    assert late is not None and "departs from 25,205 s to 26,000 s but begin_s is 30000" in late
    assert traffic_window_s(DATA / "detour_routes.rou.xml") == (3.0, 600.0)
    (tmp_path / "open.rou.xml").write_text('<routes><flow id="f" period="5" from="west" to="exit"/></routes>')
    assert traffic_window_s(tmp_path / "open.rou.xml") == (-math.inf, math.inf)  # a flow without begin or end
    assert traffic_window_problem(tmp_path / "open.rou.xml", begin_s=50000.0, warmup_s=0.0) is None
    (tmp_path / "empty.rou.xml").write_text('<routes><route id="r" edges="west"/></routes>')
    assert traffic_window_s(tmp_path / "empty.rou.xml") is None
    assert "has no vehicles, trips or flows" in str(traffic_window_problem(tmp_path / "empty.rou.xml", 0.0, 200.0))


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_sumo_accepts_the_bundled_networks(name: str) -> None:
    spec = NETWORKS[name]
    check_sumo_accepts(spec.net_file, spec.net_file.with_name(spec.route_file))
    assert traffic_window_problem(spec.net_file.with_name(spec.route_file), 0.0, 200.0) is None


def test_sumo_accepts_the_fixtures() -> None:
    check_sumo_accepts(DETOUR_NET, DATA / "detour_routes.rou.xml")
    check_sumo_accepts(DETOUR_NET, DATA / "detour_trips.rou.xml", begin_s=25205.0)
    check_sumo_accepts(DETOUR_NET, DATA / "detour_junctions.rou.xml", options=("--junction-taz",))


def test_sumo_refusals_name_the_file_and_give_sumos_message(tmp_path: Path) -> None:
    with pytest.raises(ValueError) as error:
        check_sumo_accepts(DETOUR_NET, DATA / "detour_junctions.rou.xml")
    message = str(error.value)
    assert message.startswith("SUMO does not accept route_file") and "detour_junctions.rou.xml" in message
    assert "Error: Source junction 'w' not known for trip 't_junctions'" in message and "--junction-taz" in message
    (tmp_path / "edge.rou.xml").write_text('<routes><trip id="t" depart="500" from="west" to="nowhere"/></routes>')
    with pytest.raises(ValueError, match=r"route_file '.*edge.rou.xml'.*\n.*nowhere"):  # late in the file: all is loaded
        check_sumo_accepts(DETOUR_NET, tmp_path / "edge.rou.xml")
    (tmp_path / "clash.rou.xml").write_text('<routes><vType id="eadrl_car"/></routes>')
    with pytest.raises(ValueError, match=r"route_file '.*clash.rou.xml'.*\n.*eadrl_car"):
        check_sumo_accepts(DETOUR_NET, tmp_path / "clash.rou.xml")
    (tmp_path / "broken.net.xml").write_text('<net version="1.20"><edge id="a" from="x" to="y"><lane id="a_0"/></edge></net>')
    with pytest.raises(ValueError, match=r"SUMO does not accept net_file '.*broken.net.xml':\nError"):
        check_sumo_accepts(tmp_path / "broken.net.xml", DATA / "detour_routes.rou.xml")
    (tmp_path / "bad.add.xml").write_text('<additional><vType id="x" accel="fast"/></additional>')
    with pytest.raises(ValueError, match=r"the additional files '.*bad.add.xml'"):
        check_sumo_accepts(DETOUR_NET, DATA / "detour_routes.rou.xml", (VTYPE_FILE, tmp_path / "bad.add.xml"))
    with pytest.raises(ValueError, match=r"the SUMO options '--no-such-option 1' \(sumo_args\):\nError"):
        check_sumo_accepts(DETOUR_NET, DATA / "detour_routes.rou.xml", options=("--no-such-option", "1"))


def test_passed_sumo_checks_are_kept_on_disk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    route_file = tmp_path / "routes.rou.xml"
    route_file.write_bytes((DATA / "detour_routes.rou.xml").read_bytes())
    check_sumo_accepts(DETOUR_NET, route_file, cache_dir=tmp_path / "cache")
    assert len(list((tmp_path / "cache" / "sumo_checked").iterdir())) == 1
    networks._check_accepted.cache_clear()
    monkeypatch.setattr(networks, "_trial", lambda *args: pytest.fail("SUMO ran again"))
    check_sumo_accepts(DETOUR_NET, route_file, cache_dir=tmp_path / "cache")
    route_file.write_text(route_file.read_text().replace('period="4"', 'period="5"'))  # new contents: checked again
    with pytest.raises(pytest.fail.Exception, match="SUMO ran again"):
        check_sumo_accepts(DETOUR_NET, route_file, cache_dir=tmp_path / "cache")


# ---------------------------------------------------------------------- RoadConfig: begin_s and sumo_args
def test_sumo_args_as_a_string_or_a_list() -> None:
    config = RoadConfig.from_mapping({"sumo_args": "--junction-taz -a 'a.add.xml,b.add.xml' --lateral-resolution=0.8"})
    assert config.sumo_args == ("--junction-taz", "-a", "a.add.xml,b.add.xml", "--lateral-resolution=0.8")
    assert config.extra_sumo_args() == ("--junction-taz", "--lateral-resolution=0.8")
    assert config.additional_files() == ("a.add.xml", "b.add.xml")
    listed = RoadConfig.from_mapping({"sumo_args": ["--device.rerouting.probability", 0.5, "--additional-files=c.add.xml"]})
    assert listed.extra_sumo_args() == ("--device.rerouting.probability", "0.5")
    assert listed.additional_files() == ("c.add.xml",)
    assert listed.replace(traffic_scale=2.0).sumo_args == listed.sumo_args
    assert RoadConfig().sumo_args == () and RoadConfig().begin_s == 0.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ("--begin 100", r"--begin is an option the task sets itself \(set begin_s\)"),
        ("-b 100", r"-b is an option the task sets itself \(set begin_s\)"),
        ("--seed=3", r"--seed=3 is an option the task sets itself"),
        ("--net x.net.xml", r"--net is an option the task sets itself \(set net_file\)"),
        ("-r x.rou.xml", r"set route_file"),
        ("-c city.sumocfg", r"give the options of the .sumocfg one by one"),
        ("--step-length 0.5", r"set step_length_s"),
        ("--load-state s.xml", r"warm states"),
        ("--collision.action teleport", r"--collision.action is an option the task sets itself"),
        ("--scale 2", r"set traffic_scale"),
        ("-W", r"set sumo_warnings"),
        ("--device.ssm.range 20", r"set ssm_device"),
        ("--time-to-teleport 300", r"the task turns teleporting off"),
        ("-a", r"-a needs a file"),
        ("-a --junction-taz", r"-a needs a file"),
        ("'unclosed", r"cannot split \"'unclosed\" like a command line"),
        ([1, True], r"expected SUMO options as a string or a list of strings"),
        ({"a": 1}, r"expected SUMO options"),
    ],
)
def test_sumo_args_the_task_owns_are_refused(args: object, message: str) -> None:
    with pytest.raises(ValueError, match=rf"RoadConfig\.sumo_args: .*{message}"):
        RoadConfig.from_mapping({"sumo_args": args})


def test_every_option_of_the_task_is_refused(make_task: Callable[..., Any]) -> None:
    # sumo_args may not repeat an option of the task (SUMO refuses an option given twice): keep TASK_SUMO_OPTIONS in step
    task = make_task(ssm_device=True)
    options = [arg for arg in task.sumo_args(1.0, 0) if arg.startswith("-") and not arg.lstrip("-").isdigit()]
    for option in [*options, "--load-state", "--begin"]:
        if option in ("-a", "--additional-files"):
            continue
        with pytest.raises(ValueError, match="an option the task sets itself"):
            split_sumo_args([option, "1"])


@pytest.mark.parametrize("value", [-1.0, 2e7, "25205"])
def test_bad_begin_times(value: object) -> None:
    with pytest.raises(ValueError, match=r"RoadConfig\.begin_s"):
        RoadConfig.from_mapping({"begin_s": value})
