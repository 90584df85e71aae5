"""The adverse scenarios: each puts its scripted car where its name says, from the episode's seed."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from eadrl.envs.road.networks import CAR_VTYPE, TRUCK_VTYPE
from eadrl.envs.road.scenarios import ADVERSARY, SCENARIO_NAMES, RedLightRunner, scenario_choices
from eadrl.envs.road.task import RoadTask
from tests.envs.road.helpers import drive

KEEP_LANE = {"action_mode": "meta", "decision_interval_s": 0.5, "duration_s": 200.0}  # meta "keep": follows the lane


def speeds(task: RoadTask, steps: int, vid: str = ADVERSARY) -> list[float]:
    """Speed of a vehicle after each of ``steps`` meta 'keep' decisions (stops early if the episode ends)."""
    out = []
    for _ in range(steps):
        task.step(np.array([[-1.0]]), np.array([True]))
        out.append(task.api.vehicle.getSpeed(vid) if vid in task.api.vehicle.getIDList() else np.nan)
        if task.outcomes()[0] is not None:
            break
    return out


def lane_keeping(throttle: float | Callable[[RoadTask], float] = 0.0) -> Callable[[RoadTask], list[float]]:
    """Continuous action: ``throttle`` (or one computed from the task) and the steering that keeps the ego on the
    lane it is in at the first call, by a PD law on the offset from the route's reference line (natural frequency
    0.8 rad/s, damping 0.9) on top of the route's curvature. Lanes are 3.5 m wide on every bundled network."""
    lane: list[int] = []

    def action(task: RoadTask) -> list[float]:
        b, route = task.bicycle, task.route
        s, lateral, _ = route.project(b.front_x_m, b.front_y_m)
        edge = route.edges[route.locate(s)[0]]
        if not lane:
            lane.append(task.lane_index - route.reference_lane[edge])
        error = lateral - 3.5 * lane[0]
        heading_error = math.remainder(b.heading_rad - route.at(route.heading_list, s), math.tau)
        v = max(b.speed_m_s, 1.0)
        omega, damping = 0.8, 0.9
        curvature = route.at(route.curvature_list, s) - (omega / v) ** 2 * error - 2.0 * damping * omega / v * heading_error
        steer = math.atan(task.params.wheelbase_m * curvature) / b.steer_limit_rad(b.speed_m_s)
        return [throttle(task) if callable(throttle) else throttle, float(np.clip(steer, -1.0, 1.0))]

    return action


def brake_when_close(task: RoadTask) -> float:
    """Full braking while the leader is within 4 s time to collision or 10 m, else coasting."""
    lead = task.neighbours[1]
    return -1.0 if lead.ttc_s < 4.0 or lead.gap_m < 10.0 else 0.0


def test_cut_in(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", scenario="cut_in", **KEEP_LANE)
    task.reset(np.random.default_rng(0))
    ego_lane = task.lane_index
    assert task.api.vehicle.getLaneIndex(ADVERSARY) == ego_lane + (1 if task.scenario.from_lane > ego_lane else -1)
    trace, gap = [], math.nan
    for _ in range(60):
        task.step(np.array([[-1.0]]), np.array([True]))
        trace.append(task.api.vehicle.getSpeed(ADVERSARY))
        if math.isnan(gap) and task.neighbours[1].vehicle == ADVERSARY:
            gap = task.neighbours[1].gap_m  # it is now the leader in the ego's lane (continuous lane change: partly)
        if task.outcomes()[0] is not None:
            break
    assert task.scenario.gap_m - 1.0 <= gap < task.scenario.gap_m + 8.0  # just ahead
    # it brakes as it changes lane, to below the ego's speed, and the ego (keep: no braking) runs into it
    assert -np.min(np.diff(trace)) / 0.5 == pytest.approx(task.scenario.decel_m_s2, rel=0.05)
    assert task.outcomes()[0] == "crash" and task.crash_partner == ADVERSARY and task.crash_type == "rear-end"


def test_hard_braking_leader(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", scenario="hard_braking", **KEEP_LANE)
    task.reset(np.random.default_rng(1))
    assert task.neighbours[1].vehicle == ADVERSARY and 15.0 <= task.neighbours[1].gap_m <= 36.0
    trace = speeds(task, 14)
    decel = -np.nanmin(np.diff(trace)) / 0.5
    assert decel >= 5.9 and task.scenario.decel_m_s2 == pytest.approx(decel, rel=0.05)
    assert np.nanmin(trace) == 0.0 or task.outcomes()[0] == "crash"  # to a standstill, unless the ego hit it first


def test_red_light_runner(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="intersection_tls", scenario="red_light_runner", **KEEP_LANE)
    task.reset(np.random.default_rng(2))
    junction = task.scenario.junction
    assert junction is not None and junction.node == "c"
    ran_red = False
    for _ in range(120):
        task.step(np.array([[-1.0]]), np.array([True]))
        vehicle = task.api.vehicle
        if ADVERSARY in vehicle.getIDList():
            assert task.signal_state == 1.0 or task.s_m > junction.entry_s_m  # the ego's approach has green
            lane = vehicle.getLaneID(ADVERSARY)
            links = task.api.trafficlight.getControlledLinks(junction.tls)
            state = task.api.trafficlight.getRedYellowGreenState(junction.tls)
            own = [state[k] for k, link in enumerate(links) if link and link[0][0] == lane]
            if own and set(own) == {"r"} and vehicle.getSpeed(ADVERSARY) > 5.0:
                ran_red = True  # still approaching fast against red: it does not stop
        if task.outcomes()[0] is not None:
            break
    assert ran_red


def test_slow_truck_on_the_bend(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="bends", scenario="slow_truck_bend", traffic_scale=0.0, **KEEP_LANE)
    task.reset(np.random.default_rng(3))
    vehicle = task.api.vehicle
    assert vehicle.getVehicleClass(ADVERSARY) == "truck"
    route = task.route
    bend_start = next(s for s, k in zip(route.s_m, route.curvature_list, strict=True) if s > task.s_m and abs(k) > 1 / 1500)
    truck_s, _, _ = route.project(*vehicle.getPosition(ADVERSARY))
    assert bend_start - 20.0 <= truck_s <= bend_start + 60.0 + 12.0  # drawn around the start of the bend (front bumper)
    assert vehicle.getLaneIndex(ADVERSARY) == task.lane_index and 6.0 <= vehicle.getSpeed(ADVERSARY) <= 11.0
    assert drive(task, [-1.0], steps=200) == "crash"  # meta 'keep' does not brake: it runs into the truck
    assert task.crash_partner == ADVERSARY and task.crash_type == "rear-end"


def test_dense_traffic(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", **KEEP_LANE)
    task.reset(np.random.default_rng(4))
    normal = task.api.vehicle.getIDCount()
    task.reset(np.random.default_rng(4), {"scenario": "dense"})
    assert task.scenario.name == "dense" and task.api.vehicle.getIDCount() > 1.8 * normal


def test_adverse_draws_every_scenario_the_route_fits(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="test_road", scenario="adverse", **KEEP_LANE)
    assert {cls.name for cls in task.scenario_choices} == set(SCENARIO_NAMES) - {"none", "adverse"}
    highway = [cls.name for cls in scenario_choices("adverse", task.route)]
    assert "red_light_runner" in highway
    drawn = set()
    for seed in range(12):
        task.reset(np.random.default_rng(seed))
        drawn.add(task.scenario.name)
    assert len(drawn) >= 4


def test_scenarios_are_seeded(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", scenario="cut_in", **KEEP_LANE)
    task.reset(np.random.default_rng(5))
    first = (task.scenario.gap_m, task.scenario.from_lane, task.api.vehicle.getPosition(ADVERSARY))
    task.reset(np.random.default_rng(5))
    assert (task.scenario.gap_m, task.scenario.from_lane, task.api.vehicle.getPosition(ADVERSARY)) == first


# ---------------------------------------------------------------- physical adversaries
def adversary_trace(task: RoadTask, action: Callable[[RoadTask], list[float]], steps: int) -> list[tuple[float, float]]:
    """(time [s], speed [m/s]) of the adversary after each SUMO step while it is in the simulation (decision 0.1 s)."""
    out = []
    for _ in range(steps):
        task.step(np.array([action(task)]), np.array([True]))
        if ADVERSARY in task.api.vehicle.getIDList():
            out.append((task.time_s, task.api.vehicle.getSpeed(ADVERSARY)))
        if task.outcomes()[0] is not None:
            break
    return out


@pytest.mark.parametrize(
    ("network", "scenario", "vtype", "seed"),
    [
        ("highway", "cut_in", CAR_VTYPE, 0),
        ("highway", "cut_in", CAR_VTYPE, 1),
        ("highway", "hard_braking", CAR_VTYPE, 1),
        ("intersection_tls", "red_light_runner", CAR_VTYPE, 2),
        ("test_road", "red_light_runner", CAR_VTYPE, 3),
        ("bends", "slow_truck_bend", TRUCK_VTYPE, 3),
    ],
)
def test_adversaries_keep_their_acceleration_limits(
    make_task: Callable[..., RoadTask], network: str, scenario: str, vtype: str, seed: int
) -> None:
    # scripted with SUMO's acceleration and deceleration checks on: within the type's accel and decel, except the
    # hard-braking leader, which brakes at its drawn 6-8 m/s^2, within the type's emergency deceleration
    far = network == "test_road"  # its signalised junction is 2.7 km away
    task = make_task(network=network, scenario=scenario, duration_s=250.0 if far else 40.0)
    task.reset(np.random.default_rng(seed))
    steps = 2500 if far else 400
    trace = np.array(adversary_trace(task, lane_keeping(brake_when_close), steps))
    assert len(trace) > 20
    dt = np.diff(trace[:, 0])
    assert np.allclose(dt, 0.1)  # present at every step
    accel = np.diff(trace[:, 1]) / dt
    types = task.api.vehicletype
    decel_limit = task.scenario.decel_m_s2 if scenario == "hard_braking" else types.getDecel(vtype)
    assert decel_limit <= types.getEmergencyDecel(vtype)
    assert -accel.min() <= decel_limit + 1e-6 and accel.max() <= types.getAccel(vtype) + 1e-6
    if scenario in ("cut_in", "hard_braking"):
        assert -accel.min() == pytest.approx(task.scenario.decel_m_s2, abs=1e-6)  # and it did brake that hard


def test_hard_braking_leader_stands_then_drives_on(make_task: Callable[..., RoadTask]) -> None:
    task = make_task(network="highway", scenario="hard_braking", traffic_scale=0.0, duration_s=40.0)
    task.reset(np.random.default_rng(1))
    trace = np.array(adversary_trace(task, lane_keeping(brake_when_close), 300))
    assert task.outcomes()[0] is None  # the ego braked in time
    standing = trace[trace[:, 1] == 0.0, 0]
    assert standing.size and np.allclose(np.diff(standing), 0.1)  # one stop
    assert 4.5 <= standing[-1] - standing[0] <= 5.5  # 5 s
    assert trace[-1, 1] > 5.0  # handed back to SUMO's driver: it drives on


def lateral_steps(task: RoadTask, action: Callable[[RoadTask], list[float]], steps: int) -> dict[str, list[float]]:
    """Per-step change of every SUMO vehicle's offset from the route's reference line [m], by vehicle.

    Only vehicles on the route's carriageway (within 12 m of the line) in consecutive steps count.
    """
    route, vehicle = task.route, task.api.vehicle
    last: dict[str, tuple[float, int]] = {}
    moves: dict[str, list[float]] = {}
    for _ in range(steps):
        task.step(np.array([action(task)]), np.array([True]))
        now: dict[str, tuple[float, int]] = {}
        for vid in vehicle.getIDList():
            if vid == task.ego_id:
                continue
            x, y = vehicle.getPosition(vid)
            _, lateral, hint = route.project(x, y, last[vid][1] if vid in last else -1)
            if abs(lateral) < 12.0:
                now[vid] = (lateral, hint)
                if vid in last:
                    moves.setdefault(vid, []).append(abs(lateral - last[vid][0]))
        last = now
        if task.outcomes()[0] is not None:
            break
    return moves


def test_lane_changes_take_time(make_task: Callable[..., RoadTask]) -> None:
    # SUMO runs with --lanechange.duration (simulation.SUMO_OPTIONS): a changing vehicle moves sideways a little
    # every step (0.1 s), the cut-in car and the traffic alike, instead of a lane width (3.5 m) in one step
    task = make_task(network="highway", scenario="cut_in", duration_s=40.0)
    task.reset(np.random.default_rng(0))
    assert float(task.api.simulation.getOption("lanechange.duration")) > 0.0
    moves = lateral_steps(task, lane_keeping(brake_when_close), 300)
    travelled = {vid: sum(m) for vid, m in moves.items()}
    assert travelled[ADVERSARY] >= 3.0  # it changed lane
    assert sum(1 for vid, d in travelled.items() if vid != ADVERSARY and d >= 3.0) >= 1  # and so did traffic
    assert max(max(m) for m in moves.values()) <= 1.0


def test_red_light_runner_conflict_point(make_task: Callable[..., RoadTask]) -> None:
    # intersection_tls: the ego drives east on WC (lane 0 centre y = -5.25, lane 1 y = -1.75; the reference line is
    # lane 0, x = s - 300 through the junction), the runner north on SC (x = +1.75) or south on NC (x = -1.75)
    task = make_task(network="intersection_tls", scenario="red_light_runner", traffic_scale=0.0, duration_s=60.0)
    for seed in range(4):
        task.reset(np.random.default_rng(seed))
        lane = task.lane_index
        drive(task, lane_keeping(0.0), steps=600)
        scenario = task.scenario
        assert isinstance(scenario, RedLightRunner) and scenario.conflict_xy is not None
        x = 1.75 if scenario.runner_from == "SC" else -1.75
        assert scenario.runner_from in ("SC", "NC")
        assert scenario.conflict_xy == pytest.approx((x, -5.25 + 3.5 * lane), abs=0.05)
        assert scenario.conflict_s_m == pytest.approx(x + 300.0, abs=0.5)


def arrival_times(task: RoadTask, action: Callable[[RoadTask], list[float]], steps: int) -> tuple[float, float]:
    """Episode times [s] at which the ego's and the red-light runner's front bumpers reach the conflict point.

    Interpolated between steps; if the episode ends (a crash) before one of them arrives, extrapolated at its speed.
    """
    scenario = task.scenario
    assert isinstance(scenario, RedLightRunner)
    arrived = [math.nan, math.nan]
    last: tuple[float, float, float] | None = None
    for _ in range(steps):
        task.step(np.array([action(task)]), np.array([True]))
        if scenario.state == "running":
            now = (task.time_s, scenario.conflict_s_m - task.s_m, scenario.runner_to_go_m(task))
            if last is not None:
                for k in (0, 1):
                    if math.isnan(arrived[k]) and last[k + 1] > 0.0 >= now[k + 1]:
                        arrived[k] = last[0] + (now[0] - last[0]) * last[k + 1] / (last[k + 1] - now[k + 1])
            last = now
        if task.outcomes()[0] is not None or not any(math.isnan(t) for t in arrived):
            break
    assert last is not None, "the runner never ran"
    speeds_now = (task.speed_m_s, task.api.vehicle.getSpeed(ADVERSARY))
    return tuple(  # type: ignore[return-value]
        t if not math.isnan(t) else last[0] + last[k + 1] / max(speeds_now[k], 0.1) for k, t in enumerate(arrived)
    )


def test_red_light_runner_meets_the_ego(make_task: Callable[..., RoadTask]) -> None:
    # an ego holding its speed on test_road (no other traffic): the runner reaches the conflict point lead_s
    # (0-0.3 s) before it, and the ego, which does not brake, crashes into it (or it into the ego)
    task = make_task(network="test_road", scenario="red_light_runner", traffic_scale=0.0, duration_s=250.0)
    for seed in range(6):
        task.reset(np.random.default_rng(seed))
        ego_t, runner_t = arrival_times(task, lane_keeping(0.0), 3000)
        assert abs(runner_t - ego_t) < 0.5
        assert runner_t - ego_t == pytest.approx(-task.scenario.lead_s, abs=0.1)
        assert task.outcomes()[0] == "crash" or drive(task, lane_keeping(0.0), steps=100) == "crash"
        assert task.crash_partner == ADVERSARY and task.crash_type == "angle"
