"""The road baselines: IDM and MOBIL by hand, SUMO's own driver on the ego, IDM + MOBIL in traffic, at a slow
leader and at a red light; the follow mode's car following (its zero action, FollowLane) at a slow leader and a red
light."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from eadrl.baselines.road import FollowLane, IdmMobil, MobilParams, SumoDriver, mobil_incentive, route_lanes
from eadrl.envs.road.car_following import IdmParams, idm_acceleration
from eadrl.envs.road.config import RoadConfig
from eadrl.envs.road.envs import RoadEnv, RoadHighwayEnv, RoadIntersectionEnv
from eadrl.envs.road.route import CurveSpeeds
from eadrl.envs.road.sensing import SIGNAL_RED
from eadrl.envs.road.task import RoadTask
from eadrl.evaluation.policy import Policy
from tests.envs.road.helpers import add_car

#: a parameter set with round numbers: sqrt(a b) = 2 m/s^2
HAND = IdmParams(time_headway_s=1.0, min_gap_m=2.0, accel_m_s2=1.0, comfort_decel_m_s2=4.0, exponent=4.0)


@pytest.fixture
def make_env() -> Iterator[Callable[..., RoadEnv]]:
    """``make_env(env_class, **config)``: a road env, closed after the test (one libsumo simulation per process)."""
    made: list[RoadEnv] = []

    def make(env_class: type[RoadEnv], **config: Any) -> RoadEnv:
        env = env_class(config)
        made.append(env)
        return env

    yield make
    for env in made:
        env.close()


def run_episode(env: RoadEnv, policy: Policy, seed: int, steps: int = 2000) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Drive one episode with ``policy``; return the trace rows and the last info. Every action must be in [-1, 1]."""
    obs, _ = env.reset(seed=seed)
    task = env.task
    policy.reset(task)
    rows = []
    for _ in range(steps):
        action = policy.predict(obs[None, :], task)
        assert action.shape == (1, 2) and np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action[0].astype(np.float32))
        rows.append(info["trace"])
        if terminated or truncated:
            break
    return rows, info


# ---------------------------------------------------------------------------------------------- the models by hand
def test_idm_acceleration_by_hand() -> None:
    # free term 1 - (10 / 20)^4 = 0.9375; s* = 2 + 10 * 1 + 10 * 4 / (2 * 2) = 22 m; (22 / 20)^2 = 1.21
    assert idm_acceleration(10.0, 20.0, 20.0, 4.0, HAND) == pytest.approx(0.9375 - 1.21)
    # a faster leader: v T + v dv / (2 sqrt(ab)) = 10 - 25 < 0, so s* = s0 = 2 m
    assert idm_acceleration(10.0, 20.0, 20.0, -10.0, HAND) == pytest.approx(0.9375 - 0.01)
    assert idm_acceleration(10.0, 20.0, math.inf, 4.0, HAND) == pytest.approx(0.9375)
    # in equilibrium at the gap (s0 + v T) / sqrt(1 - (v / v0)^4) the acceleration vanishes
    assert idm_acceleration(10.0, 20.0, 12.0 / math.sqrt(0.9375), 0.0, HAND) == pytest.approx(0.0, abs=1e-12)
    assert idm_acceleration(10.0, 20.0, 0.0, 0.0, HAND) == -math.inf
    assert IdmParams().exponent == 4.0
    with pytest.raises(ValueError, match="desired_speed_m_s"):
        idm_acceleration(10.0, 0.0, 20.0, 0.0, HAND)


def test_mobil_incentive_by_hand() -> None:
    params = MobilParams(politeness=0.5, threshold_m_s2=0.2, safe_decel_m_s2=4.0)
    # own gain 0.5 - (-1.0) = 1.5; followers: new -0.6 - 0.2 = -0.8, old 0.1 - (-0.3) = 0.4; 1.5 + 0.5 * (-0.4) = 1.3
    assert mobil_incentive(-1.0, 0.5, 0.2, -0.6, -0.3, 0.1, params) == pytest.approx(1.3)
    assert mobil_incentive(-1.0, 0.5, 0.2, -4.5, -0.3, 0.1, params) == -math.inf  # the new follower brakes too hard
    assert mobil_incentive(-1.0, -4.5, 0.2, -0.6, -0.3, 0.1, params) == -math.inf  # so would the ego
    selfish = MobilParams(politeness=0.0)
    assert mobil_incentive(-1.0, 0.5, 0.2, -0.6, -0.3, 0.1, selfish) == pytest.approx(1.5)


def test_curve_speed_by_hand() -> None:
    # one sample with curvature 0.01 1/m (radius 100 m) 50 m ahead: sqrt(3 * 100 + 2 * 2 * 50) = sqrt(500) m/s
    s_m = np.arange(0.0, 101.0)
    curvature = np.where(s_m == 50.0, 0.01, 0.0)
    speeds = CurveSpeeds(s_m, curvature)
    assert speeds.speed_m_s(0.0, 3.0, 2.0, 60.0) == pytest.approx(math.sqrt(500.0))
    assert speeds.speed_m_s(50.0, 3.0, 2.0, 60.0) == pytest.approx(math.sqrt(300.0))
    assert speeds.speed_m_s(0.0, 3.0, 2.0, 40.0) == math.inf  # beyond the reach
    assert speeds.speed_m_s(60.0, 3.0, 2.0, 40.0) == math.inf  # behind


def test_bad_parameters_and_settings() -> None:
    with pytest.raises(ValueError, match=r"IdmParams\.min_gap_m: expected a positive finite number"):
        IdmParams(min_gap_m=-1.0)
    with pytest.raises(ValueError, match=r"MobilParams\.politeness: expected a finite number >= 0"):
        MobilParams(politeness=math.nan)
    with pytest.raises(ValueError, match=r"RoadConfig\.ego_driver: expected one of \('bicycle', 'sumo'\), got 'human'"):
        RoadConfig.from_mapping({"ego_driver": "human"})
    # the policies check the env they are given (no simulation is started: the task starts SUMO at its first reset)
    with pytest.raises(ValueError, match="needs action_mode='continuous' and ego_driver='bicycle'"):
        IdmMobil().reset(RoadTask({"ego_driver": "sumo"}))
    with pytest.raises(ValueError, match="ego_driver='sumo'"):
        SumoDriver().reset(RoadTask({}))
    with pytest.raises(ValueError, match="FollowLane needs a road env with action_mode='follow', got action_mode='lane'"):
        FollowLane().reset(RoadTask({"action_mode": "lane"}))
    with pytest.raises(ValueError, match="expected a RoadTask"):
        IdmMobil().reset(object())  # type: ignore[arg-type]
    with pytest.raises(RuntimeError, match="before reset"):
        IdmMobil().predict(np.zeros((1, 31), dtype=np.float32), RoadTask({}))


def test_route_lanes_follow_the_connections() -> None:
    # the straight route of the crossing: both lanes of the west arm go straight on; a left turn only from lane 1
    assert route_lanes(RoadTask({"network": "intersection_tls"})) == {"WC": frozenset({0, 1}), "CE": frozenset({0, 1})}
    assert route_lanes(RoadTask({"network": "intersection_tls", "route": "left"}))["WC"] == frozenset({1})
    assert route_lanes(RoadTask({"network": "intersection_tls", "route": "right"}))["WC"] == frozenset({0})


# ---------------------------------------------------------------------------------------------- SUMO's own driver
def test_sumo_driver_reaches_the_end_of_the_highway(make_env: Callable[..., RoadEnv]) -> None:
    # arrival_margin_m 0: the episode ends when SUMO takes the ego out at the route's end (the arrival of that driver)
    env = make_env(RoadHighwayEnv, **SumoDriver.env_overrides, duration_s=150.0, arrival_margin_m=0.0)
    policy = SumoDriver()
    obs, _ = env.reset(seed=1)
    task = env.task
    vehicle = task.api.vehicle
    assert (vehicle.getSpeedMode("ego"), vehicle.getLaneChangeMode("ego")) == (31, 1621)  # SUMO's defaults
    policy.reset(task)
    rows = []
    while True:
        action = policy.predict(obs[None, :], task)
        assert np.array_equal(action, np.zeros((1, 2)))
        obs, _, terminated, truncated, info = env.step(action[0])
        rows.append(info["trace"])
        if terminated or truncated:
            break
        # the trace is SUMO's ego: its speed, its front bumper, and the acceleration is the speed change per step
        assert rows[-1]["speed_m_s"] == vehicle.getSpeed("ego")
        assert (rows[-1]["x_m"], rows[-1]["y_m"]) == pytest.approx(vehicle.getPosition("ego"), abs=1e-9)
        if len(rows) > 1:
            assert rows[-1]["acceleration_m_s2"] == pytest.approx((rows[-1]["speed_m_s"] - rows[-2]["speed_m_s"]) / 0.1)
    assert info["termination_reason"] == "arrived" and "ego" not in vehicle.getIDList()
    assert info["episode_metrics"]["collision"] == 0 and info["episode_metrics"]["route_progress"] > 0.99
    speeds = [row["speed_m_s"] for row in rows]
    assert 20.0 < np.mean(speeds) < 34.0 and np.ptp(speeds) > 1.0  # SUMO's speeds, not a constant


def test_sumo_mode_keeps_the_bicycle_drivers_modes(make_env: Callable[..., RoadEnv]) -> None:
    env = make_env(RoadHighwayEnv)
    env.reset(seed=1)
    vehicle = env.task.api.vehicle
    assert (vehicle.getSpeedMode("ego"), vehicle.getLaneChangeMode("ego")) == (32, 0)


# ---------------------------------------------------------------------------------------------- IDM + MOBIL
def test_idm_mobil_arrives_on_the_highway(make_env: Callable[..., RoadEnv]) -> None:
    rows, info = run_episode(make_env(RoadHighwayEnv, duration_s=150.0), IdmMobil(), seed=1)
    metrics = info["episode_metrics"]
    assert info["termination_reason"] == "arrived" and metrics["collision"] == 0
    assert metrics["min_gap_m"] > 2.0 and metrics["mean_speed_m_s"] > 25.0
    assert len({row["lane"].rsplit("_", 1)[1] for row in rows if not row["lane"].startswith(":")}) > 1  # changed lanes


def slow_leader_rows(env: RoadEnv, policy: IdmMobil, steps: int) -> tuple[RoadTask, list[dict[str, Any]]]:
    """An empty highway with a car driving 10 m/s 80 m ahead of the ego in its lane; ``steps`` steps of ``policy``."""
    obs, _ = env.reset(seed=0)
    task = env.task
    policy.reset(task)
    add_car(task, "slow", task.lane_id, task.api.vehicle.getLanePosition("ego") + 80.0, 10.0)
    rows = []
    for _ in range(steps):
        action = policy.predict(obs[None, :], task)
        assert np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action[0].astype(np.float32))
        rows.append(info["trace"])
        assert not (terminated or truncated)
    return task, rows


def test_idm_settles_at_the_equilibrium_gap_behind_a_slow_leader(make_env: Callable[..., RoadEnv]) -> None:
    env = make_env(RoadHighwayEnv, traffic_scale=0.0)
    task, rows = slow_leader_rows(env, IdmMobil(mobil=MobilParams(threshold_m_s2=1e9)), steps=600)  # no lane changes
    # IDM equilibrium at v = 10 m/s, v0 = 30 m/s: s = (s0 + v T) / sqrt(1 - (v / v0)^4) = 18 / sqrt(80 / 81) = 18.112 m
    assert task.neighbours[1].vehicle == "slow"
    assert task.speed_m_s == pytest.approx(10.0, abs=0.01)
    assert task.neighbours[1].gap_m == pytest.approx(18.0 / math.sqrt(80.0 / 81.0), abs=0.05)
    assert min(row["lead_gap_m"] for row in rows) > 17.5  # it never came closer on the way in
    assert {row["lane"] for row in rows} <= {"entry_0", "main_0"} and max(abs(row["lateral_offset_m"]) for row in rows) < 0.1


def test_mobil_overtakes_a_slow_leader(make_env: Callable[..., RoadEnv]) -> None:
    env = make_env(RoadHighwayEnv, traffic_scale=0.0)
    policy = IdmMobil()
    task, rows = slow_leader_rows(env, policy, steps=300)
    slow_s = task.route.project(*task.api.vehicle.getPosition("slow"))[0]
    assert policy.target_lane == 1 and task.lane_id == "main_1"  # one lane to the left, and stays there (no bias)
    assert task.s_m - task.params.length_m > slow_s  # past the slow car
    assert min(row["lead_gap_m"] for row in rows) > 17.5


def test_idm_mobil_takes_the_turning_lane_and_slows_for_the_turn(make_env: Callable[..., RoadEnv]) -> None:
    env = make_env(RoadIntersectionEnv, route="left", traffic_scale=0.0, duration_s=90.0)
    obs, _ = env.reset(seed=0)
    task = env.task
    assert task.lane_id == "WC_0"  # the left turn goes from lane 1 only: a lane change is needed
    signals = len(task.api.trafficlight.getRedYellowGreenState(task.route.junctions[0].tls))
    task.api.trafficlight.setRedYellowGreenState(task.route.junctions[0].tls, "G" * signals)
    policy = IdmMobil()
    policy.reset(task)
    lanes, lateral = [task.lane_id], []
    while True:
        action = policy.predict(obs[None, :], task)
        assert np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action[0].astype(np.float32))
        lateral.append(task.speed_m_s * task.bicycle.yaw_rate_rad_s)
        if task.lane_id != lanes[-1]:
            lanes.append(task.lane_id)
        if terminated or truncated:
            break
    assert info["termination_reason"] == "arrived"
    assert lanes[:2] == ["WC_0", "WC_1"] and lanes[-1] == "CN_0"
    # the turn (radius 11.7 m) at 13.9 m/s would need 16.5 m/s^2; slowed for 3 m/s^2 it stays well under the tyre limit
    assert 2.0 < max(np.abs(lateral)) < 5.0


def test_idm_stops_at_a_red_light_and_goes_on_green(make_env: Callable[..., RoadEnv]) -> None:
    env = make_env(RoadIntersectionEnv, traffic_scale=0.0, duration_s=90.0)
    obs, _ = env.reset(seed=0)
    task = env.task
    policy = IdmMobil()
    policy.reset(task)
    junction = task.route.junctions[0]
    signals = len(task.api.trafficlight.getRedYellowGreenState(junction.tls))
    task.api.trafficlight.setRedYellowGreenState(junction.tls, "r" * signals)

    def drive(steps: int) -> dict[str, Any]:
        nonlocal obs
        for _ in range(steps):
            action = policy.predict(obs[None, :], task)
            assert np.all(np.abs(action) <= 1.0)
            obs, _, terminated, truncated, info = env.step(action[0].astype(np.float32))
            if terminated or truncated:
                break
        return info

    info = drive(400)
    assert "termination_reason" not in info and task.signal_state == SIGNAL_RED
    assert task.speed_m_s < 0.01 and task.s_m < junction.entry_s_m
    assert task.junction_distance_m == pytest.approx(IdmParams().min_gap_m, abs=0.05)  # s0 before the stop line
    task.api.trafficlight.setRedYellowGreenState(junction.tls, "G" * signals)
    info = drive(500)
    assert info["termination_reason"] == "arrived" and info["episode_metrics"]["collision"] == 0


# ---------------------------------------------------------------------------------------------- the follow mode
def test_follow_mode_zero_action_settles_behind_a_slow_leader_where_lane_mode_hits_it(
    make_env: Callable[..., RoadEnv],
) -> None:
    env = make_env(RoadHighwayEnv, traffic_scale=0.0, action_mode="follow")
    task, rows = slow_leader_rows(env, FollowLane(), steps=600)
    # the IDM equilibrium at v = 10 m/s, v0 = 30 m/s, as for IdmMobil above: 18 / sqrt(80 / 81) = 18.112 m
    assert task.speed_m_s == pytest.approx(10.0, abs=0.01)
    assert task.neighbours[1].gap_m == pytest.approx(18.0 / math.sqrt(80.0 / 81.0), abs=0.05)
    assert min(row["lead_gap_m"] for row in rows) > 17.5
    assert {row["lane"] for row in rows} <= {"entry_0", "main_0"}
    env.close()
    lane_env = make_env(RoadHighwayEnv, traffic_scale=0.0, action_mode="lane")
    lane_env.reset(seed=0)
    add_car(lane_env.task, "slow", lane_env.task.lane_id, lane_env.task.api.vehicle.getLanePosition("ego") + 80.0, 10.0)
    for _ in range(600):  # the same zero action in the lane mode holds the speed: into the slow car
        _, _, terminated, _, info = lane_env.step(np.zeros(2, dtype=np.float32))
        if terminated:
            break
    assert info["termination_reason"] == "crash" and info["episode_metrics"]["crash_partner"] == "slow"


def test_follow_mode_adds_the_action_to_car_following(make_env: Callable[..., RoadEnv]) -> None:
    env = make_env(RoadHighwayEnv, traffic_scale=0.0, action_mode="follow")
    env.reset(seed=0)
    task = env.task
    cfg = task.config
    for action, scale in ((0.5, cfg.max_accel_m_s2), (-0.25, cfg.max_decel_m_s2), (0.0, 0.0)):
        speed = task.speed_m_s
        desired = min(cfg.target_speed_m_s, task.speed_limit_m_s, task.perception.advisory_speed_m_s)
        expected = idm_acceleration(speed, desired, math.inf, 0.0, IdmParams()) + action * scale  # a free road
        assert task.follow_accel_m_s2() == pytest.approx(expected - action * scale, rel=1e-12)
        env.step(np.array([action, 0.0], dtype=np.float32))
        assert task.bicycle.accel_m_s2 == pytest.approx(min(expected, cfg.max_accel_m_s2), rel=1e-9)
    idm = task.follow_accel_m_s2()
    env.step(np.array([-1.0, 0.0], dtype=np.float32))  # full braking added to IDM's acceleration, clipped
    assert 0.0 < idm and task.bicycle.accel_m_s2 == pytest.approx(idm - cfg.max_decel_m_s2, rel=1e-9)
    manoeuvres = task.manoeuvres
    # keeping and changing lanes, each on car following (IDM plus a fixed throttle or brake is not declared)
    assert manoeuvres is not None and manoeuvres.names == ("keep_lane", "change_left", "change_right")
    assert all("following the traffic (IDM)" in text for text in manoeuvres.descriptions)
    np.testing.assert_array_equal(manoeuvres.actions, [[0, 0], [0, 1], [0, -1]])


def test_follow_mode_stops_at_a_red_light_between_decisions_and_goes_on_green(make_env: Callable[..., RoadEnv]) -> None:
    # two SUMO steps per decision: the signal is read again at the step inside the decision
    env = make_env(RoadIntersectionEnv, traffic_scale=0.0, duration_s=90.0, action_mode="follow", decision_interval_s=0.2)
    env.reset(seed=0)
    task = env.task
    junction = task.route.junctions[0]
    signals = len(task.api.trafficlight.getRedYellowGreenState(junction.tls))
    task.api.trafficlight.setRedYellowGreenState(junction.tls, "r" * signals)
    zero = np.zeros(2, dtype=np.float32)
    for _ in range(200):
        _, _, terminated, truncated, info = env.step(zero)
        assert not (terminated or truncated)
    assert task.signal_state == SIGNAL_RED and task.speed_m_s < 0.01 and task.s_m < junction.entry_s_m
    assert task.junction_distance_m == pytest.approx(IdmParams().min_gap_m, abs=0.1)  # s0 before the stop line
    task.api.trafficlight.setRedYellowGreenState(junction.tls, "G" * signals)
    for _ in range(300):
        _, _, terminated, truncated, info = env.step(zero)
        if terminated or truncated:
            break
    assert info["termination_reason"] == "arrived" and info["episode_metrics"]["collision"] == 0
