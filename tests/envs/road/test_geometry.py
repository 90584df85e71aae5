"""Route reference lines, the kinematic bicycle model and crash geometry, against hand-solved cases."""

from __future__ import annotations

import math

import pytest

from eadrl.envs.common.geometry import rectangles_overlap
from eadrl.envs.road.bicycle import BicycleParams, KinematicBicycle
from eadrl.envs.road.crash import (
    ANGLE,
    HEAD_ON,
    REAR_END,
    SIDESWIPE,
    centre_from_front,
    classify_crash,
    heading_difference_deg,
    sector,
)
from eadrl.envs.road.networks import NETWORKS, ego_route_edges
from eadrl.envs.road.route import RouteGeometry


def route_of(name: str) -> RouteGeometry:
    spec = NETWORKS[name]
    return RouteGeometry(
        spec.net_file, ego_route_edges(spec.net_file, spec.net_file.with_name(spec.route_file), spec.default_route)
    )


# ---------------------------------------------------------------- route
def test_straight_highway_route() -> None:
    route = route_of("highway")
    assert route.length_m == pytest.approx(3000.0)
    assert max(abs(k) for k in route.curvature_list) < 1e-9
    assert route.junctions == ()  # a plain join of two edges is no junction
    s, lateral, _ = route.project(100.0, 1.0)  # the middle lane lies on y = 0
    assert s == pytest.approx(100.0) and lateral == pytest.approx(1.0)
    s, lateral, _ = route.project(2000.0, -2.0, hint=1990)
    assert s == pytest.approx(2000.0) and lateral == pytest.approx(-2.0)
    assert route.locate(1000.0) == (1, pytest.approx(600.0))


def test_bend_curvatures() -> None:
    route = route_of("bends")
    # S-bend y = 250 (1 - cos(pi x / 1000)): curvature 250 pi^2 / 1000^2 at its ends, 0 at the inflection point
    # (the route follows the middle lane, which lies on the shape: spreadType center)
    start = route.edge_start_s_m[route.edges.index("s_bend")]
    assert route.at(route.curvature_list, start + 30.0) == pytest.approx(250.0 * math.pi**2 / 1e6, rel=0.08)
    middle = 0.5 * (start + route.edge_end_s_m[route.edges.index("s_bend")])
    assert abs(route.at(route.curvature_list, middle)) < 2e-4
    # quarter circle of radius 200 m to the left, then heading north
    curve = 0.5 * (route.edge_start_s_m[route.edges.index("curve")] + route.edge_end_s_m[route.edges.index("curve")])
    assert route.at(route.curvature_list, curve) == pytest.approx(1.0 / 200.0, rel=0.02)
    assert route.heading_rad[-1] == pytest.approx(math.pi / 2.0, abs=1e-6)
    assert route.length_m == pytest.approx(500.0 + 1127.0 + 300.0 + math.pi * 100.0 + 800.0, rel=0.01)


def test_test_road_junctions() -> None:
    route = route_of("test_road")
    assert [j.node for j in route.junctions] == ["j1", "j2"]
    j1, j2 = route.junctions
    assert j1.tls == "j1" and j2.tls == ""
    assert (j1.incoming_edge, j1.outgoing_edge) == ("approach", "between")
    assert sorted(j1.link_by_lane) == [0, 1, 2]
    assert route.next_junction(0.0) is j1
    assert route.next_junction(j1.entry_s_m + 1.0) is j1  # inside it
    assert route.next_junction(j1.exit_s_m + 1.0) is j2
    assert route.next_junction(route.length_m) is None


def test_unconnected_route_is_rejected() -> None:
    with pytest.raises(ValueError, match="not connected"):
        RouteGeometry(NETWORKS["test_road"].net_file, ("start", "finish"))
    with pytest.raises(ValueError, match="not in the network"):
        RouteGeometry(NETWORKS["test_road"].net_file, ("start", "nowhere"))


# ---------------------------------------------------------------- bicycle
def test_straight_driving_and_sumo_pose() -> None:
    car = KinematicBicycle(BicycleParams())
    car.reset_from_sumo(front_x_m=10.0, front_y_m=5.0, angle_deg=90.0, speed_m_s=20.0)  # SUMO 90 deg = east
    assert (car.x_m, car.y_m, car.heading_rad) == (pytest.approx(7.75), pytest.approx(5.0), pytest.approx(0.0))
    for _ in range(10):
        car.step(0.0, 0.0, 0.1)
    assert (car.front_x_m, car.front_y_m) == (pytest.approx(30.0), pytest.approx(5.0))
    assert car.sumo_angle_deg == pytest.approx(90.0)
    car.reset_from_sumo(0.0, 0.0, angle_deg=0.0, speed_m_s=5.0)  # north
    assert car.heading_rad == pytest.approx(math.pi / 2.0)


def test_steady_turn_radius() -> None:
    # kinematic bicycle: beta = atan(l_r / L tan(delta)); the centre of gravity drives a circle of radius l_r / sin(beta)
    params = BicycleParams(max_steer_rate_rad_s=10.0)
    car = KinematicBicycle(params)
    car.reset_from_sumo(0.0, 0.0, 90.0, 5.0)
    delta = 0.2
    for _ in range(10):  # settle the steering (rate-limited)
        car.step(0.0, delta, 0.01)
    beta = math.atan(params.rear_axle_to_cg_m / params.wheelbase_m * math.tan(delta))
    assert car.yaw_rate_rad_s == pytest.approx(5.0 / params.rear_axle_to_cg_m * math.sin(beta))
    radius = params.rear_axle_to_cg_m / math.sin(beta)
    centre = (car.x_m - radius * math.sin(car.heading_rad + beta), car.y_m + radius * math.cos(car.heading_rad + beta))
    for _ in range(int(2 * math.pi * radius / 5.0 / 0.01) // 2):
        car.step(0.0, delta, 0.01)
        assert math.hypot(car.x_m - centre[0], car.y_m - centre[1]) == pytest.approx(radius, rel=1e-4)


def test_limits() -> None:
    params = BicycleParams()
    car = KinematicBicycle(params)
    car.reset_from_sumo(0.0, 0.0, 90.0, 2.0)
    car.step(-100.0, 0.0, 0.1)  # braking is clipped to max_decel (8 m/s^2)
    assert car.speed_m_s == pytest.approx(1.2) and car.accel_m_s2 == pytest.approx(-params.max_decel_m_s2)
    car.step(-100.0, 0.0, 0.2)  # and stops at standstill (no reversing)
    assert car.speed_m_s == 0.0 and car.accel_m_s2 == pytest.approx(-6.0)
    car.step(100.0, 1.0, 0.1)
    assert car.accel_m_s2 == pytest.approx(params.max_accel_m_s2)
    assert car.steer_rad == pytest.approx(params.max_steer_rate_rad_s * 0.1)  # rate limit
    # at 30 m/s the tyres limit the steady lateral acceleration v^2 tan(delta) / L to 7.85 m/s^2
    limit = car.steer_limit_rad(30.0)
    assert 30.0**2 * math.tan(limit) / params.wheelbase_m == pytest.approx(params.max_lateral_accel_m_s2)
    assert car.steer_limit_rad(1.0) == params.max_steer_rad
    with pytest.raises(ValueError, match="wheelbase"):
        BicycleParams(wheelbase_m=5.0)


# ---------------------------------------------------------------- crash geometry
def test_rectangles_overlap() -> None:
    car = (4.5, 1.8)
    assert rectangles_overlap((0.0, 0.0), 0.0, *car, (4.4, 0.0), 0.0, *car)  # bumpers overlap by 0.1 m
    assert not rectangles_overlap((0.0, 0.0), 0.0, *car, (4.6, 0.0), 0.0, *car)
    assert rectangles_overlap((0.0, 0.0), 0.0, *car, (0.0, 1.7), 0.0, *car)
    assert not rectangles_overlap((0.0, 0.0), 0.0, *car, (0.0, 1.9), 0.0, *car)
    # a car across the ego's nose reaches half its width towards it
    assert rectangles_overlap((0.0, 0.0), 0.0, *car, (2.25 + 0.9 - 0.05, 0.0), math.pi / 2, *car)
    assert not rectangles_overlap((0.0, 0.0), 0.0, *car, (2.25 + 0.9 + 0.05, 0.0), math.pi / 2, *car)
    # a 2 m square turned 45 degrees points a corner sqrt(2) m ahead of its centre at the ego's front face
    assert rectangles_overlap((0.0, 0.0), 0.0, *car, (2.25 + math.sqrt(2.0) - 0.05, 0.0), math.pi / 4, 2.0, 2.0)
    assert not rectangles_overlap((0.0, 0.0), 0.0, *car, (2.25 + math.sqrt(2.0) + 0.05, 0.0), math.pi / 4, 2.0, 2.0)
    # a diamond off the corner (2, 1) of a 4 x 2 box: bounding circles and boxes intersect, but the diamond's edge
    # x + y = 2.9 + 1.9 - sqrt(2) = 3.386 passes beyond the corner (x + y = 3): only its own axis separates them
    assert not rectangles_overlap((0.0, 0.0), 0.0, 4.0, 2.0, (2.9, 1.9), math.pi / 4, 2.0, 2.0)
    assert rectangles_overlap((0.0, 0.0), 0.0, 4.0, 2.0, (2.6, 1.6), math.pi / 4, 2.0, 2.0)


def test_sectors_and_heading_difference() -> None:
    corner_deg = math.degrees(math.atan2(0.9, 2.25))  # 21.8 deg
    ahead = math.radians(corner_deg - 1.0)
    assert sector((0.0, 0.0), 0.0, 4.5, 1.8, (math.cos(ahead), math.sin(ahead))) == "front"
    beside = math.radians(corner_deg + 1.0)
    assert sector((0.0, 0.0), 0.0, 4.5, 1.8, (math.cos(beside), math.sin(beside))) == "left"
    assert sector((0.0, 0.0), 0.0, 4.5, 1.8, (0.0, -3.0)) == "right"
    assert sector((0.0, 0.0), math.pi / 2, 4.5, 1.8, (0.0, -5.0)) == "rear"
    assert heading_difference_deg(math.radians(170.0), math.radians(-170.0)) == pytest.approx(20.0)
    assert centre_from_front(10.0, 0.0, math.pi, 4.0) == pytest.approx((12.0, 0.0))


@pytest.mark.parametrize(
    ("other_xy", "other_heading_deg", "expected"),
    [
        ((4.4, 0.0), 5.0, (REAR_END, "front")),  # ego runs into a leader
        ((-4.4, 0.3), 0.0, (REAR_END, "rear")),  # ego is run into
        ((4.4, 0.5), 45.0, (ANGLE, "front")),
        ((4.4, 0.0), 175.0, (HEAD_ON, "front")),
        ((0.5, 1.7), 3.0, (SIDESWIPE, "left")),  # same direction
        ((0.5, -1.7), 178.0, (SIDESWIPE, "right")),  # opposite direction
        ((0.5, 2.5), -90.0, (ANGLE, "left")),  # a crossing car hits the ego's side
    ],
)
def test_crash_types(other_xy: tuple[float, float], other_heading_deg: float, expected: tuple[str, str]) -> None:
    assert classify_crash((0.0, 0.0), 0.0, 4.5, 1.8, other_xy, math.radians(other_heading_deg)) == expected
