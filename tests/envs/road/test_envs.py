"""The road envs through gymnasium: API checks, seeding, reset cost, rendering, parallelism and bad input."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.vec_env import SubprocVecEnv

from eadrl.data_paths import SUMO_NETS_DIR
from eadrl.envs.common.trace import STEP_COLUMNS, TraceRecorder, read_table
from eadrl.envs.road import ROAD_ENV_IDS
from eadrl.envs.road.envs import RoadHighwayEnv
from eadrl.envs.road.simulation import SumoInstanceError, has_display
from eadrl.envs.road.task import RoadTask


@pytest.mark.parametrize("env_id", sorted(ROAD_ENV_IDS))
def test_check_env(env_id: str, make_env: Callable[..., gym.Env]) -> None:
    env = make_env(env_id)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True, skip_render_check=True)


@pytest.mark.parametrize("action_mode", ["lane", "follow"])
def test_check_env_of_the_lane_modes(action_mode: str, make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadAdverse-v0", config={"action_mode": action_mode, "decision_interval_s": 0.2})
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True, skip_render_check=True)


def test_registered_ids_make_their_classes(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadHighwayMeta-v0")
    assert isinstance(env.action_space, gym.spaces.Discrete) and env.action_space.n == 5
    assert env.unwrapped.task.config.decision_interval_s == 1.0


def rollout(env: gym.Env, seed: int, steps: int) -> tuple[np.ndarray, list[float]]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    for _ in range(steps):
        action = env.action_space.sample() * np.array([1.0, 0.05], dtype=np.float32)  # gentle steering: stays on the road
        obs, reward, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(observations), rewards


def test_seeded_reset_is_bit_reproducible(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadTestRoad-v0")
    first, rewards = rollout(env, 11, 150)
    again, rewards_again = rollout(env, 11, 150)
    other, _ = rollout(env, 12, 150)
    assert np.array_equal(first, again) and rewards == rewards_again
    assert not np.array_equal(first[:1], other[:1])


def test_every_reset_starts_in_warm_traffic(make_env: Callable[..., gym.Env]) -> None:
    # The reset time itself is measured by benchmarks/bench_road.py (BENCHMARKS.md), not by a timed test.
    env = make_env("eadrl/RoadHighway-v0")
    for seed in range(3):
        env.reset(seed=seed)
        assert env.unwrapped.task.api.vehicle.getIDCount() > 30  # warm traffic, not an empty road


def test_observation_layout_and_partition(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadTestRoad-v0")
    obs, _ = env.reset(seed=3)
    layout = env.unwrapped.observation_layout
    raw = layout.denormalise(obs)
    assert raw[layout.index("lanes_left")] + raw[layout.index("lanes_right")] == pytest.approx(2.0)  # three lanes
    assert raw[layout.index("speed_m_s")] > 1.0
    partition = env.unwrapped.behaviour_partition
    assert partition.n_cells == 5 * 4 * 4
    assert partition.cell_labels(obs)[2] == "no_signal"  # the first signal is 2.7 km down the road


def test_info_trace_and_recorder(make_env: Callable[..., gym.Env], tmp_path: Path) -> None:
    env = TraceRecorder(make_env("eadrl/RoadHighway-v0", config={"duration_s": 2.0}), tmp_path)
    env.reset(seed=5)
    terminated = truncated = False
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        assert sum(info["reward_terms"].values()) == pytest.approx(reward)
    assert truncated and info["termination_reason"] == "timeout"
    metrics = info["episode_metrics"]
    assert metrics["duration_s"] == pytest.approx(2.0) and metrics["collision"] == 0 and metrics["crash_type"] == ""
    env.close()
    steps = read_table(env.steps_path)
    assert set(STEP_COLUMNS) <= set(steps.columns) and len(steps) == 20  # 2 s of 0.1 s steps
    assert {"lateral_offset_m", "lead_ttc_s", "lead_gap_m", "steering_rad", "yaw_rate_rad_s"} <= set(steps.columns)


def test_rgb_render(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadIntersection-v0", render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (640, 640, 3) and image.dtype == np.uint8 and image.std() > 0


@pytest.mark.skipif(has_display(), reason="a display is present: sumo-gui would open")
def test_human_render_needs_a_display() -> None:
    with pytest.raises(RuntimeError, match="sumo-gui needs a display"):
        RoadHighwayEnv(render_mode="human")


def test_traci_backend_matches_libsumo(make_env: Callable[..., gym.Env]) -> None:
    libsumo_env = make_env("eadrl/RoadIntersection-v0")
    traci_env = make_env("eadrl/RoadIntersection-v0", config={"backend": "traci"})  # may run next to libsumo
    first, _ = rollout(libsumo_env, 4, 30)
    second, _ = rollout(traci_env, 4, 30)
    assert np.array_equal(first, second)


def test_single_libsumo_instance_per_process() -> None:
    first, second = RoadHighwayEnv(), RoadHighwayEnv()
    try:
        first.reset(seed=0)
        with pytest.raises(SumoInstanceError, match="already open in this process"):
            second.reset(seed=0)
        first.close()
        second.reset(seed=0)  # free again once the first is closed
        assert second.unwrapped.task.api.simulation.getTime() > 0.0
    finally:
        first.close()
        second.close()


def test_subproc_vec_env_of_two() -> None:
    # The parent runs its own libsumo simulation too: each forked worker starts its own, the parent's is untouched.
    parent = RoadHighwayEnv()
    try:
        parent.reset(seed=1)
        parent_clock = parent.task.api.simulation.getTime()
        make = functools.partial(RoadHighwayEnv, {"duration_s": 5.0})
        envs = SubprocVecEnv([make, make], start_method="fork")  # fork: the workers need not import torch again
        try:
            envs.seed(3)
            obs = envs.reset()
            assert obs.shape == (2, len(parent.task.layout))
            for _ in range(60):  # past one timeout: auto-reset inside the workers
                obs, rewards, _dones, infos = envs.step(np.zeros((2, 2), dtype=np.float32))
            assert obs.shape == (2, len(parent.task.layout)) and np.isfinite(rewards).all()
            assert all(info["trace"]["time_s"] < 1.05 for info in infos)  # both restarted at the 5 s timeout
        finally:
            envs.close()
        assert parent.task.api.simulation.getTime() == parent_clock
        parent.step(np.zeros(2, dtype=np.float32))
    finally:
        parent.close()


def test_bad_input(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"net_file: '.*nothing.net.xml' does not exist"):
        RoadTask({"net_file": str(tmp_path / "nothing.net.xml"), "route_file": str(tmp_path / "r.rou.xml")})
    broken = tmp_path / "broken.net.xml"
    broken.write_text('<net><edge id="a"')
    routes = SUMO_NETS_DIR / "highway.rou.xml"
    with pytest.raises(ValueError, match=r"net_file: .* is not well-formed XML"):
        RoadTask({"net_file": str(broken), "route_file": str(routes)})
    with pytest.raises(ValueError, match=r"'ramp' is not an id in route_file .*highway.rou.xml.*routes: main; flows: traffic"):
        RoadTask({"route": "ramp"})
    with pytest.raises(ValueError, match="unknown scenario 'fog'"):
        RoadTask({"scenario": "fog"})
    with pytest.raises(ValueError, match=r"red_light_runner.*needs a signalised junction"):
        RoadTask({"network": "highway", "scenario": "red_light_runner"})
    with pytest.raises(ValueError, match="needs a route_file"):
        RoadTask({"net_file": str(broken)})
    with pytest.raises(ValueError, match="multiple of step_length_s"):
        RoadTask({"decision_interval_s": 0.25})
    with pytest.raises(ValueError, match="unknown RoadConfig key"):
        RoadTask({"netwrok": "bends"})
    modes = r"\('continuous', 'meta', 'lane', 'follow'\)"
    with pytest.raises(ValueError, match=rf"RoadConfig.action_mode: expected one of {modes}"):
        RoadTask({"action_mode": "steer"})


def test_bad_actions(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadHighwayMeta-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"meta action must be an integer in \[0, 5\)"):
        env.step(7)
    with pytest.raises(ValueError, match="meta action"):
        env.step(1.5)
    env.step(np.int64(0))
    env.step(np.array([3]))


def test_bad_lane_actions(make_env: Callable[..., gym.Env]) -> None:
    lane = make_env("eadrl/RoadHighway-v0", config={"action_mode": "lane"})
    lane.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(2,\), got \(1,\)"):
        lane.step(np.array([0.5]))
    with pytest.raises(ValueError, match="action must be finite"):
        lane.step(np.array([0.0, np.nan]))


def test_meta_actions_change_lane_and_speed(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadHighwayMeta-v0", config={"traffic_scale": 0.0})
    env.reset(seed=1)
    task = env.unwrapped.task
    lane = task.lane_index
    action = 1 if lane < 2 else 2  # left if there is a lane to the left
    _, _, _, _, info = env.step(action)
    for _ in range(5):
        _, _, _, _, info = env.step(0)
    assert task.lane_index == lane + (1 if action == 1 else -1)
    assert abs(info["trace"]["lateral_offset_m"]) < 0.3  # centred in the new lane
    speed = task.speed_m_s
    for _ in range(4):
        env.step(4)  # slower: 5 m/s less each time
    assert task.speed_m_s < speed - 15.0


def test_meta_keep_follows_the_route_through_a_turn(make_env: Callable[..., gym.Env]) -> None:
    config = {"route": "left", "traffic_scale": 0.0, "target_speed_m_s": 6.0, "decision_interval_s": 0.5, "duration_s": 200.0}
    env = make_env("eadrl/RoadIntersection-v0", config={**config, "action_mode": "meta"})
    env.reset(seed=1)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(0)
    assert info["termination_reason"] == "arrived" and info["trace"]["lane"] == "CN_0"


def test_a_file_sumo_rejects_raises_and_frees_the_process(tmp_path: Path) -> None:
    routes = tmp_path / "broken.rou.xml"
    routes.write_text('<routes><route id="main" edges="entry main"/><route id="bad" edges="entry nowhere"/></routes>')
    net = SUMO_NETS_DIR / "highway.net.xml"
    config = {"net_file": str(net), "route_file": str(routes), "cache_dir": str(tmp_path)}
    # SUMO itself checks the files in a subprocess when the task is built (libsumo would crash the process)
    with pytest.raises(ValueError, match=r"(?s)SUMO does not accept route_file '.*broken.rou.xml'.*The edge 'nowhere'"):
        RoadTask({**config, "route": "main"})
    working = RoadTask({"network": "highway"})  # the failed task holds no claim on libsumo
    try:
        working.reset(np.random.default_rng(0))
        assert working.api.vehicle.getIDCount() > 0
    finally:
        working.close()


def test_a_user_vehicle_type_named_car(tmp_path: Path) -> None:
    # the bundled types are prefixed (eadrl_car, ...), so a route file may define its own "car"
    routes = tmp_path / "own.rou.xml"
    routes.write_text(
        '<routes><vType id="car" vClass="passenger" length="5.0"/><route id="main" edges="entry main"/>'
        '<flow id="mine" type="car" route="main" begin="0" end="1000" period="2" departLane="random"/></routes>'
    )
    task = RoadTask(
        {
            "net_file": str(SUMO_NETS_DIR / "highway.net.xml"),
            "route_file": str(routes),
            "route": "main",
            "cache_dir": str(tmp_path),
            "warmup_s": 60.0,
        }
    )
    try:
        task.reset(np.random.default_rng(0))
        vehicle = task.api.vehicle
        # SUMO names a vehicle's own copy of a type "<type>@<vehicle>" (the ego's, once its size is set)
        types = {vehicle.getTypeID(v).split("@")[0] for v in vehicle.getIDList()}
        assert types == {"car", "eadrl_ego"}
    finally:
        task.close()


def test_lane_actions_keep_and_change_lanes(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadHighway-v0", config={"traffic_scale": 0.0, "action_mode": "lane"})
    env.reset(seed=1)
    task = env.unwrapped.task
    lane = task.lane_index
    side = 1.0 if lane < 2 else -1.0
    for _ in range(30):  # inside the dead zone: the lane's centre, the speed held
        _, _, _, _, info = env.step(np.array([0.0, 0.4 * side]))
    assert task.lane_index == lane and abs(info["trace"]["lateral_offset_m"]) < 0.05
    while task.lane_index == lane:  # beyond it: over to the next lane
        env.step(np.array([0.0, side]))
    for _ in range(60):
        _, _, _, _, info = env.step(np.array([0.0, 0.0]))
    assert task.lane_index == lane + int(side) and abs(info["trace"]["lateral_offset_m"]) < 0.1


def test_a_lane_change_towards_no_lane_keeps_the_lane(make_env: Callable[..., gym.Env]) -> None:
    env = make_env("eadrl/RoadHighway-v0", config={"traffic_scale": 0.0, "action_mode": "lane"})
    env.reset(seed=1)
    task = env.unwrapped.task
    side = 1.0 if task.lane_index == 2 else -1.0 if task.lane_index == 0 else 0.0
    while side == 0.0:  # over to an outer lane first
        env.step(np.array([0.0, 1.0]))
        side = 1.0 if task.lane_index == 2 else 0.0
    for _ in range(80):  # then on towards the road's edge: no lane there
        _, _, terminated, _, info = env.step(np.array([0.0, side]))
        assert not terminated
    assert abs(info["trace"]["lateral_offset_m"]) < 0.1
