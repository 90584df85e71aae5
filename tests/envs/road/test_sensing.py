"""The ego's perception: route-frame lane offset through junctions, route guidance, the nearest cars, conflicts.

Hand-solved on the bundled intersection (a two-lane main road WC -> CE with a signalised crossing; the left turn
WC -> CN leaves from lane 1 only, the right turn WC -> CS from lane 0 only) and the highway (three lanes one lane
width apart, the middle one on y = 0: the reference line follows it).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from eadrl.envs.road.sensing import EGO_ID
from eadrl.envs.road.task import RoadTask
from tests.envs.road.helpers import add_car, drive

QUIET = {"traffic_scale": 0.0, "duration_s": 60.0}  # no SUMO traffic: only the cars a test adds


def meta_keep(task: RoadTask, steps: int = 2000) -> list[tuple[float, float, float, int]]:
    """Drive the meta action 'keep' to the end; (s, route lateral, lane offset, route lane) after every step."""
    seen = []
    for _ in range(steps):
        task.step(np.array([[-1.0]]), np.array([True]))  # code -1: keep
        p = task.perception
        seen.append((p.s_m, p.route_lateral_m, p.lateral_offset_m, p.lane_index))
        if task.outcomes()[0] is not None:
            break
    return seen


@pytest.mark.parametrize("route", ["left", "right", "straight"])
def test_lane_offset_is_continuous_through_the_junction(make_task: Callable[..., RoadTask], route: str) -> None:
    task = make_task(network="intersection_tls", route=route, action_mode="meta", **QUIET)
    task.reset(np.random.default_rng(3))
    seen = meta_keep(task)
    assert task.outcomes()[0] == "arrived"
    s, lateral, offset, _ = (np.array(column) for column in zip(*seen, strict=True))
    junction = task.route.junctions[0]
    inside = (s > junction.entry_s_m - 5.0) & (s < junction.exit_s_m + 5.0)
    assert inside.sum() > 10
    # the route-frame offset moves no more than the car does sideways in a step (<= 0.1 s x 15 m/s)
    assert np.abs(np.diff(lateral)).max() < 0.5
    # the offset from the lane centre: continuous, except a whole lane width where the front crosses a lane line
    jumps = np.abs(np.diff(offset))
    widths = np.abs(jumps - task.lane_width_m)
    assert np.minimum(jumps, widths).max() < 0.5
    assert np.abs(offset[inside]).max() < 1.5  # inside its lane (half width 1.75 m) through the turn


def test_route_guidance_names_the_turning_lane(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="intersection_tls", route="left", **QUIET)
    route = task.route
    end = float(route.edge_end_s_m[0])
    # lane 1 of WC turns left; lane 0 must change once to the left before the stop line
    assert route.lane_guidance(0, 0, end - 100.0) == (1, pytest.approx(100.0))
    assert route.lane_guidance(0, 1, end - 100.0) == (0, pytest.approx(route.length_m - end + 100.0))
    right = make_task(network="intersection_tls", route="right", **QUIET).route
    assert right.lane_guidance(0, 1, 10.0)[0] == -1
    straight = make_task(network="intersection_tls", route="straight", **QUIET).route
    assert straight.lane_guidance(0, 0, 10.0)[0] == straight.lane_guidance(0, 1, 10.0)[0] == 0


def test_guidance_reaches_the_observation(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="intersection_tls", route="left", **QUIET)
    for seed in range(20):  # a start in lane 0
        task.reset(np.random.default_rng(seed))
        if task.lane_index == 0:
            break
    assert task.lane_index == 0
    row = dict(zip(task.layout.names, task.observe()[0], strict=True))
    assert row["route_lane_change"] == 1.0
    assert row["route_lane_distance_m"] == pytest.approx(min(task.route.edge_end_s_m[0] - task.s_m, 500.0), abs=1e-6)


def test_the_meta_controller_changes_to_the_turning_lane_by_itself(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="intersection_tls", route="left", action_mode="meta", **QUIET)
    for seed in range(20):
        task.reset(np.random.default_rng(seed))
        if task.lane_index == 0:
            break
    seen = meta_keep(task)
    assert task.outcomes()[0] == "arrived"
    before_stop_line = [lane for s, _, _, lane in seen if s < task.route.edge_end_s_m[0]]
    assert before_stop_line[-1] == 1


def test_advisory_speed_slows_for_the_turn(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="intersection_tls", route="right", action_mode="meta", **QUIET)
    task.reset(np.random.default_rng(0))
    seen_speeds = []
    junction = task.route.junctions[0]
    for _ in range(2000):
        task.step(np.array([[-1.0]]), np.array([True]))
        if junction.entry_s_m < task.s_m < junction.exit_s_m:
            seen_speeds.append((task.speed_m_s, abs(task.perception.curvature_1_m)))
        if task.outcomes()[0] is not None:
            break
    assert task.outcomes()[0] == "arrived" and seen_speeds
    # in the turn the lateral acceleration v^2 kappa stays near the advisory 3 m/s^2 (1 m/s^2 of tracking lag)
    assert max(v * v * kappa for v, kappa in seen_speeds) < 4.0


def test_nearest_cars_in_the_ego_frame(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", **QUIET)
    task.reset(np.random.default_rng(1))
    ego_position = task.api.vehicle.getLanePosition(EGO_ID)
    edge = task.lane_id.rsplit("_", 1)[0]
    side = 1 if task.lane_index < 2 else -1
    add_car(task, "beside", f"{edge}_{task.lane_index + side}", ego_position + 20.0, task.speed_m_s)
    add_car(task, "ahead", task.lane_id, ego_position + 40.0, task.speed_m_s)
    task.step(np.zeros((1, 2)), np.array([True]))
    nearby = {car.vehicle: car for car in task.perception.nearby}
    b = task.bicycle
    # body centres: each added car's front is 20 / 40 m ahead of the ego's front; both are 4.5 m long like the ego
    assert nearby["beside"].x_m == pytest.approx(20.0, abs=0.5)
    # the highway's lanes lie one lane width apart, the middle one on y = 0
    beside_y = (task.lane_index + side - 1) * task.lane_width_m
    assert nearby["beside"].y_m == pytest.approx(beside_y - b.y_m, abs=0.3)
    assert nearby["ahead"].x_m == pytest.approx(40.0, abs=0.5) and abs(nearby["ahead"].y_m) < 0.3
    assert abs(nearby["ahead"].relative_heading_rad) < 1e-3 and nearby["ahead"].length_m == 4.5
    assert [car.vehicle for car in task.perception.nearby[:2]] == ["beside", "ahead"]  # nearest first
    row = dict(zip(task.layout.names, task.observe()[0], strict=True))
    assert row["near0_present"] == 1.0 and row["near2_present"] == 0.0
    assert row["near1_x_m"] == pytest.approx(nearby["ahead"].x_m)


def test_crossing_conflict_is_measured(make_task: Callable[..., RoadTask]) -> None:
    # a car from the south arm crosses the ego's path and is hit: the crossing TTC falls to 0 before the contact
    task = make_task(network="intersection_tls", **QUIET)
    task.reset(np.random.default_rng(5))
    crossing_x = task.api.lane.getShape("SC_0")[0][0]
    add_car(task, "other", "SC_0", 50.0, 10.0)
    b = task.bicycle
    meet_s = (crossing_x - b.x_m) / b.speed_m_s

    def cross(task: RoadTask) -> list[float]:
        centre_y = b.y_m + 10.0 * (task.time_s + 0.1 - meet_s)
        task.api.vehicle.moveToXY("other", "", -1, crossing_x, centre_y + 2.25, 0.0, 2)
        return [0.0, 0.0]

    assert drive(task, cross, steps=600) == "crash"
    metrics = task.episode_metrics(0)
    assert metrics["min_ttc_crossing_s"] < 0.5
    assert metrics["min_ttc_lead_s"] == math.inf and metrics["min_ttc_oncoming_s"] == math.inf
    assert metrics["min_ttc_s"] <= metrics["min_ttc_crossing_s"]


def test_reward_ranks_a_crash_below_any_arrival(make_task: Callable[..., RoadTask]) -> None:
    # the whole route is worth the progress weight; a crash costs more than any episode can earn
    task = make_task(network="highway", **QUIET)
    weights = dict(zip(task.reward_term_names, task.reward_weights, strict=True))
    assert weights["crash"] > weights["progress"] + weights["arrival"]
