"""Forced collisions of every crash type, and TTC / bumper-to-bumper gap against SUMO's SSM device.

SUMO's safety checks and lane changes are off for both cars (the ego always; the other by ``add_car``), so the
collisions really happen; the crash type comes from the cars' geometry, not from SUMO's label.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from eadrl.envs.road.crash import ANGLE, HEAD_ON, OFF_ROAD, REAR_END, SIDESWIPE
from eadrl.envs.road.sensing import EGO_ID
from eadrl.envs.road.task import RoadTask
from tests.envs.road.helpers import add_car, drive

QUIET = {"traffic_scale": 0.0, "duration_s": 60.0}  # no SUMO traffic: only the cars a test adds


def hold_y(target_y_m: float) -> Callable[[RoadTask], list[float]]:
    """Steering towards a line y = target with a PD law on the bicycle state (keeps the speed)."""

    def action(task: RoadTask) -> list[float]:
        b = task.bicycle
        lateral_speed = b.speed_m_s * math.sin(b.heading_rad)
        return [0.0, float(np.clip(0.15 * (target_y_m - b.front_y_m) - 0.3 * lateral_speed, -1.0, 1.0))]

    return action


def test_rear_end(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", **QUIET)
    task.reset(np.random.default_rng(1))
    add_car(task, "other", task.lane_id, task.api.vehicle.getLanePosition(EGO_ID) + 30.0, 5.0)
    assert drive(task, [1.0, 0.0]) == "crash"
    assert (task.crash_type, task.crash_sector, task.crash_partner) == (REAR_END, "front", "other")
    assert task.sumo_collision_type == "collision"
    metrics = task.episode_metrics(0)
    assert metrics["collision"] == 1 and metrics["min_ttc_s"] == 0.0 and metrics["min_gap_m"] <= 0.0


def test_sideswipe(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", **QUIET)
    task.reset(np.random.default_rng(2))
    side = 1 if task.lane_index < 2 else -1  # a lane to the left if there is one
    edge = task.lane_id.rsplit("_", 1)[0]
    add_car(task, "other", f"{edge}_{task.lane_index + side}", task.api.vehicle.getLanePosition(EGO_ID) + 1.0, task.speed_m_s)
    assert drive(task, [0.0, 0.3 * side]) == "crash"
    assert task.crash_type == SIDESWIPE and task.crash_sector == ("left" if side > 0 else "right")


def test_head_on(make_task: Callable[..., RoadTask]) -> None:
    # the ego (eastbound on WC) moves into the westbound lane next to the centre line (y = +1.75) of oncoming traffic
    task = make_task(network="intersection_tls", **QUIET)
    task.reset(np.random.default_rng(4))
    oncoming_start = task.api.lane.getShape("CW_1")[0][0]
    add_car(task, "other", "CW_1", oncoming_start - (task.bicycle.front_x_m + 80.0), 8.0)
    assert drive(task, hold_y(1.75)) == "crash"
    assert (task.crash_type, task.crash_sector) == (HEAD_ON, "front")
    assert task.lane_id == "CW_1"  # on the opposite carriageway: not off-road


def test_angle_at_the_intersection(make_task: Callable[..., RoadTask]) -> None:
    # a car from the south arm (SC) is moved across the ego's path so that it reaches the ego's lane with the ego
    task = make_task(network="intersection_tls", **QUIET)
    task.reset(np.random.default_rng(5))
    crossing_x = task.api.lane.getShape("SC_0")[0][0]
    add_car(task, "other", "SC_0", 50.0, 10.0)
    b = task.bicycle
    meet_s = (crossing_x - b.x_m) / b.speed_m_s  # the ego's centre reaches the crossing lane

    def cross(task: RoadTask) -> list[float]:
        centre_y = b.y_m + 10.0 * (task.time_s + 0.1 - meet_s)
        task.api.vehicle.moveToXY("other", "", -1, crossing_x, centre_y + 2.25, 0.0, 2)
        return [0.0, 0.0]

    assert drive(task, cross, steps=600) == "crash"
    assert task.crash_type == ANGLE and task.crash_sector in ("right", "front")
    assert task.lane_id.startswith(":c_")  # inside the junction
    assert task.sumo_collision_type == "junction"  # SUMO's label names the place, not the kind


def test_off_road(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", **QUIET)
    task.reset(np.random.default_rng(3))
    assert drive(task, [0.0, -0.5]) == "off_road"
    assert task.crash_type == OFF_ROAD
    terms = dict(zip(task.reward_term_names, task.reward_terms()[0], strict=True))
    assert terms["crash"] == -1.0
    assert task.episode_metrics(0)["collision"] == 1


def test_ttc_and_gap_agree_with_the_ssm_device(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", ssm_device=True, **QUIET)
    task.reset(np.random.default_rng(0))
    vehicle = task.api.vehicle
    add_car(task, "lead", task.lane_id, vehicle.getLanePosition(EGO_ID) + 60.0, 10.0)
    checked = 0
    for step in range(40):
        task.step(np.zeros((1, 2)), np.array([True]))
        lead = task.neighbours[1]
        assert lead.vehicle == "lead"
        ssm_ttc = float(vehicle.getParameter(EGO_ID, "device.ssm.minTTC"))
        closing = task.speed_m_s - vehicle.getSpeed("lead")
        geometric_gap = vehicle.getPosition("lead")[0] - vehicle.getLength("lead") - task.bicycle.front_x_m
        assert lead.gap_m == pytest.approx(geometric_gap, abs=1e-6)  # getLeader's gap + the ego's minGap
        if step >= 1:  # the device's encounter starts with the first step
            assert lead.ttc_s == pytest.approx(ssm_ttc, abs=1e-5)
            assert lead.gap_m == pytest.approx(ssm_ttc * closing, abs=1e-4)  # the SSM's space gap
            checked += 1
    assert checked == 39 and task.neighbours[1].ttc_s < 3.0
