"""The maritime envs end to end: API checks, determinism, termination, reward terms, traces, adapters, bad input."""

from __future__ import annotations

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from shapely.geometry import Polygon
from stable_baselines3 import TD3
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import eadrl  # noqa: F401  (registers the ids)
from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.envs import ENV_IDS
from eadrl.envs.common.trace import EPISODE_COLUMNS, STEP_COLUMNS, TraceRecorder, read_table
from eadrl.envs.common.vec_env import SharedPolicyVecEnv
from eadrl.envs.maritime.envs import SeaEncounterEnv, SeaParallelEnv
from eadrl.envs.maritime.land import LandMap
from eadrl.envs.maritime.scenario import Manoeuvre, RecordedTrack, Scenario, VesselSpec
from eadrl.envs.maritime.task import MaritimeTask

SEA_IDS = [env_id for env_id in ENV_IDS if env_id.startswith("eadrl/Sea")]


def straight(name: str, start: tuple[float, float], end: tuple[float, float], speed: float = 7.0, **kwargs) -> VesselSpec:
    return VesselSpec(name, np.array([start, end], dtype=float), speed, **kwargs)


def run_episode(env: gym.Env, action: np.ndarray, seed: int | None = None, options: dict | None = None, max_steps: int = 2000):
    """Step ``env`` with a constant action until the episode ends; return (steps, last info, terminated, truncated)."""
    env.reset(seed=seed, options=options)
    for step in range(1, max_steps + 1):
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return step, info, terminated, truncated
    raise AssertionError("episode did not end")


@pytest.mark.parametrize("env_id", SEA_IDS)
def test_gymnasium_and_sb3_check_env(env_id: str) -> None:
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
    sb3_check_env(env.unwrapped, warn=True)


def _random_trajectory(env: gym.Env, seed: int, steps: int = 40) -> list[np.ndarray]:
    """The first observation, then each step's observation and reward, under fixed random actions."""
    rng = np.random.default_rng(123)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        out.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("env_id", SEA_IDS)
def test_same_seed_same_trajectory(env_id: str) -> None:
    def trajectory(seed: int) -> list[np.ndarray]:
        return _random_trajectory(gym.make(env_id), seed)

    first, second = trajectory(7), trajectory(7)
    assert len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    if gym.make(env_id).unwrapped.task.fixed_scenario is None:  # drawn scenarios differ between seeds
        assert not np.array_equal(first[0], trajectory(8)[0])


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_a_reset_env_runs_as_a_fresh_one(kernels: str) -> None:
    """What an episode leaves behind (the reused fleet dynamics, the monitor, the paths) does not reach the next."""

    used = gym.make("eadrl/SeaMultiVessel-v0", config={"kernels": kernels})
    _random_trajectory(used, 1, steps=30)
    fresh = gym.make("eadrl/SeaMultiVessel-v0", config={"kernels": kernels})
    for a, b in zip(_random_trajectory(used, 7, steps=30), _random_trajectory(fresh, 7, steps=30), strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_joint_env_reports_each_agents_own_episode_metrics() -> None:
    """The one-pass metrics of every agent (``all_episode_metrics``) are each agent's ``episode_metrics``."""
    env = gym.make("eadrl/SeaMultiVessel-v0")
    env.reset(seed=3)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(action)
    task = env.unwrapped.task
    each = [task.episode_metrics(i) for i in range(len(task.agent_names))]
    reported = [{k: v for k, v in m.items() if k in each[0]} for m in info["episode_metrics"]]
    assert len(reported) == len(task.agent_names) == 5
    for got, expected in zip(reported, each, strict=True):
        assert got.keys() == expected.keys()
        assert all(a == b or (a != a and b != b) for a, b in zip(got.values(), expected.values(), strict=True))
    assert sum(m["colregs_n_encounters"] for m in reported) > 0


def test_reward_terms_sum_to_reward_and_terminal_steps_carry_a_reason() -> None:
    env = gym.make("eadrl/SeaEncounter-v0")
    task: MaritimeTask = env.unwrapped.task
    reasons = set()
    for seed in range(6):
        env.reset(seed=seed)
        while True:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert set(info["reward_terms"]) == set(task.reward_term_names)
            assert reward == pytest.approx(sum(info["reward_terms"].values()))
            assert set(STEP_COLUMNS) - {"episode"} <= set(info["trace"])
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            if terminated or truncated:
                assert info["termination_reason"] in task.termination_reasons
                assert truncated == (info["termination_reason"] == "timeout")
                assert set(EPISODE_COLUMNS) - {"episode"} <= set(info["episode_metrics"])
                reasons.add(info["termination_reason"])
                break
    assert reasons  # every episode ended with a named reason


def test_lone_vessel_following_los_arrives() -> None:
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (3000.0, 0.0)),), duration_s=1200.0)
    steps, info, terminated, _ = run_episode(SeaEncounterEnv(), np.zeros(2), seed=0, options={"scenario": scenario})
    assert terminated and info["termination_reason"] == "arrived"
    metrics = info["episode_metrics"]
    assert metrics["success"] == 1 and metrics["collision"] == 0
    # 3 km at about 7 m/s with 5 s decisions; arrival on crossing the line abeam of the end
    assert 3000.0 / 7.3 / 5 < steps < 3000.0 / 6.5 / 5 + 2
    assert abs(metrics["mean_abs_cross_track_m"]) < 1.0
    assert info["reward_terms"]["arrival"] == pytest.approx(20.0)


def test_turning_away_without_encounter_departs_the_path() -> None:
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (8000.0, 0.0)),), duration_s=2000.0)
    env = SeaEncounterEnv(config={"off_path_lengths": 2.0})
    _, info, terminated, _ = run_episode(env, np.array([1.0, 0.0]), seed=0, options={"scenario": scenario})
    assert terminated and info["termination_reason"] == "off_path"
    assert info["trace"]["cross_track_m"] > 2.0 * 82.45  # turned to starboard
    assert info["reward_terms"]["navigation_failure"] == pytest.approx(-20.0)


def test_a_held_full_offset_departs_the_path_at_the_default_limit() -> None:
    # Held offset settles at lookahead * tan(60 deg) = 4.33 L, beyond the default limit of 4 L.
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (20000.0, 0.0)),), duration_s=4000.0)
    _, info, terminated, _ = run_episode(SeaEncounterEnv(), np.array([-1.0, 0.0]), seed=0, options={"scenario": scenario})
    assert terminated and info["termination_reason"] == "off_path"
    assert info["trace"]["cross_track_m"] < -4.0 * 82.45


def test_passing_the_goal_outside_the_gate_is_a_missed_destination() -> None:
    # a[0] = 0.9 offsets the course by 0.729 * 60 deg = 43.7 deg: settles at 2.5 L * tan(43.7 deg) = 2.4 L to
    # starboard, outside a 1 L gate and inside the 4 L off-path limit.
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (4000.0, 0.0)),), duration_s=1500.0)
    env = SeaEncounterEnv(config={"arrival_gate_lengths": 1.0})
    _, info, terminated, _ = run_episode(env, np.array([0.9, 0.0]), seed=0, options={"scenario": scenario})
    assert terminated and info["termination_reason"] == "missed_destination"
    assert info["trace"]["x_m"] > 4000.0 - 50.0  # at the line abeam of the final waypoint
    assert 82.45 < info["trace"]["cross_track_m"] < 4.0 * 82.45
    assert info["reward_terms"]["navigation_failure"] == pytest.approx(-20.0)
    assert info["episode_metrics"]["success"] == 0
    # the same run with the default 3 L gate arrives
    _, info, _, _ = run_episode(SeaEncounterEnv(), np.array([0.9, 0.0]), seed=0, options={"scenario": scenario})
    assert info["termination_reason"] == "arrived"


def test_generator_and_colregs_monitor_settings_reach_the_task() -> None:
    env = SeaEncounterEnv(config={"generator": {"adverse_probability": 1.0}, "colregs": {"early_action_tcpa_s": 900.0}})
    env.reset(seed=0)
    assert env.task.generator.config.adverse_probability == 1.0
    assert env.task.scenario is not None and env.task.scenario.name.startswith("adverse/")
    assert env.task.colregs.early_action_tcpa_s == 900.0


def test_current_and_autopilot_settings_reach_the_dynamics() -> None:
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (3000.0, 0.0)),), duration_s=1200.0)
    calm, _, _, _ = run_episode(SeaEncounterEnv(), np.zeros(2), seed=0, options={"scenario": scenario})
    # 2 kn setting north, along the path: about 1 m/s more speed over ground than the 7 m/s through the water
    env = SeaEncounterEnv(config={"drift": {"current_knots": 2.0, "current_direction_deg": 0.0}})
    following, info, _, _ = run_episode(env, np.zeros(2), seed=0, options={"scenario": scenario})
    assert info["termination_reason"] == "arrived"
    assert following < calm * 7.0 / 7.8
    gains = SeaEncounterEnv(config={"autopilot": {"heading_kp": 2.0}}).task
    gains.reset(np.random.default_rng(0), {"scenario": scenario})
    assert gains.dynamics.autopilot.gains[0].heading_kp == 2.0


def test_cubic_heading_action_map_and_its_inverse() -> None:
    cubic, linear = SeaEncounterEnv().task, SeaEncounterEnv(config={"heading_action_map": "linear"}).task
    actions = np.array([-1.0, -0.5, 0.0, 0.3, 1.0])
    np.testing.assert_allclose(np.rad2deg(cubic.heading_offset_rad(actions)), [-60.0, -7.5, 0.0, 1.62, 60.0])
    np.testing.assert_allclose(np.rad2deg(linear.heading_offset_rad(actions)), [-60.0, -30.0, 0.0, 18.0, 60.0])
    for task in (cubic, linear):
        np.testing.assert_allclose(task.heading_action(task.heading_offset_rad(actions)), actions, atol=1e-12)
        np.testing.assert_array_equal(task.heading_action(np.deg2rad([-90.0, 90.0])), [-1.0, 1.0])  # clipped


def test_observation_carries_the_previous_action_and_the_rudder() -> None:
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (8000.0, 0.0)),), duration_s=2000.0)
    env = SeaEncounterEnv()
    env.reset(seed=0, options={"scenario": scenario})
    layout = env.observation_layout
    obs, *_ = env.step(np.array([0.8, -0.4]))
    raw = layout.denormalise(obs)
    assert raw[layout.index("previous_heading_action")] == pytest.approx(0.8)
    assert raw[layout.index("previous_speed_action")] == pytest.approx(-0.4)
    assert raw[layout.index("rudder_deg")] > 1.0  # turning to starboard
    assert raw[layout.index("rudder_deg")] == pytest.approx(np.rad2deg(env.task.dynamics.rudder_rad[0]))


def test_speed_keeping_is_symmetric_and_risk_charges_closing_targets_only() -> None:
    lone = Scenario("lone", (straight("own", (0.0, 0.0), (8000.0, 0.0)),), duration_s=2000.0)
    penalties = []
    for speed_action in (0.8, -0.8):
        env = SeaEncounterEnv(config={"max_speed_change_m_s": 2.0, "min_speed_m_s": 0.5})
        env.reset(seed=0, options={"scenario": lone})
        for _ in range(60):  # settle at cruise +- 1.6 m/s
            _, _, _, _, info = env.step(np.array([0.0, speed_action]))
        penalties.append(info["reward_terms"]["speed_keeping"])
    assert penalties[0] == pytest.approx(penalties[1], rel=0.1) and penalties[0] < -0.1
    # a target on a parallel course 500 m abeam: close, but never closing inside the domain, costs no risk
    parallel = Scenario(
        "parallel",
        (straight("own", (0.0, 0.0), (8000.0, 0.0)), straight("target", (0.0, 500.0), (8000.0, 500.0), role="scripted")),
        duration_s=2000.0,
    )
    env = SeaEncounterEnv()
    env.reset(seed=0, options={"scenario": parallel})
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(2))
        assert info["reward_terms"]["collision_risk"] == 0.0
    assert env.task.risk.collision_risk[0, 1] > 0.5  # the index alone would have charged it


def test_budget_end_is_a_truncation() -> None:
    scenario = Scenario("lone", (straight("own", (0.0, 0.0), (8000.0, 0.0)),), duration_s=100.0)
    steps, info, terminated, truncated = run_episode(SeaEncounterEnv(), np.zeros(2), seed=0, options={"scenario": scenario})
    assert truncated and not terminated and info["termination_reason"] == "timeout"
    assert steps == 20  # 100 s / 5 s


def test_head_on_with_a_target_ignoring_colregs_collides_under_pure_los() -> None:
    scenario = Scenario(
        "head_on_line",
        (
            straight("own", (0.0, 0.0), (6000.0, 0.0)),
            straight("target", (4000.0, 0.0), (-2000.0, 0.0), role="scripted", colregs_compliant=False),
        ),
        duration_s=1500.0,
    )
    _, info, terminated, _ = run_episode(SeaEncounterEnv(), np.zeros(2), seed=0, options={"scenario": scenario})
    assert terminated and info["termination_reason"] == "collision"
    assert info["episode_metrics"]["collision"] == 1
    assert info["reward_terms"]["collision"] == pytest.approx(-50.0)
    assert info["episode_metrics"]["colregs_n_head_on"] >= 1


def test_compliant_target_gives_way_to_starboard() -> None:
    # Target crossing from the ego's port side: the target has the ego on its starboard side and gives way.
    scenario = Scenario(
        "crossing",
        (
            straight("own", (0.0, 0.0), (8000.0, 0.0)),
            straight("target", (2500.0, -2500.0), (2500.0, 5500.0), role="scripted"),
        ),
        duration_s=1500.0,
    )
    env = SeaEncounterEnv()
    env.reset(seed=0, options={"scenario": scenario})
    task: MaritimeTask = env.unwrapped.task
    initial = task.dynamics.state[1, 2].copy()
    turned = 0.0
    for _ in range(60):
        env.step(np.zeros(2))
        turned = max(turned, float(task.dynamics.state[1, 2] - initial))
    assert np.rad2deg(turned) > 25.0  # a clear starboard turn


def test_sudden_course_change_holds_the_new_course() -> None:
    scenario = Scenario(
        "turn",
        (
            straight("own", (0.0, 0.0), (8000.0, 0.0)),
            straight("target", (0.0, 3000.0), (8000.0, 3000.0), role="scripted", manoeuvres=(Manoeuvre(50.0, -np.pi / 4),)),
        ),
        duration_s=1500.0,
    )
    env = SeaEncounterEnv()
    env.reset(seed=0, options={"scenario": scenario})
    task: MaritimeTask = env.unwrapped.task
    for _ in range(60):
        env.step(np.zeros(2))
    assert np.rad2deg(task.dynamics.state[1, 2]) == pytest.approx(-45.0, abs=1.0)


def test_grounding_on_land() -> None:
    island = LandMap([Polygon([(1500.0, -200.0), (1500.0, 200.0), (1800.0, 200.0), (1800.0, -200.0)])])
    scenario = Scenario("island", (straight("own", (0.0, 0.0), (4000.0, 0.0)),), duration_s=1500.0, land=island)
    env = SeaEncounterEnv()
    _, info, terminated, _ = run_episode(env, np.zeros(2), seed=0, options={"scenario": scenario})
    assert terminated and info["termination_reason"] == "grounding"
    assert info["trace"]["x_m"] == pytest.approx(1500.0, abs=60.0)


def test_observation_and_partition_of_a_starboard_target() -> None:
    scenario = Scenario(
        "starboard",
        (
            straight("own", (0.0, 0.0), (8000.0, 0.0)),
            straight("target", (1000.0, 1000.0), (1000.0, -7000.0), role="scripted", colregs_compliant=False),
        ),
        duration_s=1500.0,
    )
    env = SeaEncounterEnv()
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    layout, partition = env.observation_layout, env.behaviour_partition
    raw = layout.denormalise(obs)
    assert raw[layout.index("target0_present")] == 1.0
    assert np.rad2deg(raw[layout.index("target0_relative_bearing_rad")]) == pytest.approx(45.0, abs=0.1)
    assert raw[layout.index("target0_give_way")] == 1.0  # crossing from starboard: own ship gives way
    assert raw[layout.index("target1_present")] == 0.0
    # Chun domain of the 82.45 m x 18.8 m supply vessel at 45 deg: semi-axes 3.5 L ahead, 3 L + B/2 to starboard
    a, b = 3.0 * 82.45 + 9.4, 3.5 * 82.45
    radius = 1.0 / np.hypot(np.sin(np.pi / 4) / a, np.cos(np.pi / 4) / b)
    assert raw[layout.index("target0_clearance_m")] == pytest.approx(np.hypot(1000.0, 1000.0) - radius, abs=0.5)
    # 1143 m of clearance lies in the band 6 L .. 20 L ("near")
    assert partition.cell_labels(obs) == ("starboard_crossing", "near", "on_path")


def test_render_draws_the_scene() -> None:
    env = gym.make("eadrl/SeaEncounter-v0", render_mode="rgb_array")
    env.reset(seed=3)
    env.step(np.zeros(2))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert (frame < 200).any() and (frame == 255).any()  # something drawn on a white background


def test_trace_recorder_writes_tables(tmp_path: Path) -> None:
    env = TraceRecorder(gym.make("eadrl/SeaEncounter-v0"), tmp_path)
    steps, _, _, _ = run_episode(env, np.zeros(2), seed=1)
    env.close()
    step_table, episode_table = read_table(tmp_path / "steps.csv"), read_table(tmp_path / "episodes.csv")
    assert list(step_table.columns[: len(STEP_COLUMNS)]) == list(STEP_COLUMNS)
    assert len(step_table) == steps and len(episode_table) == 1
    assert episode_table["length_steps"].iloc[0] == steps
    with pytest.raises(ValueError, match="table_format must be one of"):
        TraceRecorder(gym.make("eadrl/SeaEncounter-v0"), tmp_path, table_format=".xlsx")


@pytest.mark.parametrize("case", range(1, 23))
def test_imazu_cases_run(case: int) -> None:
    env = gym.make("eadrl/SeaImazu-v0", config={"scenario": f"imazu-{case}"})
    obs, _ = env.reset(seed=0)
    task: MaritimeTask = env.unwrapped.task
    assert task.scenario is not None and len(task.scenario.vessels) == 1 + (1 if case <= 4 else 2 if case <= 11 else 3)
    for _ in range(5):
        obs, _, terminated, truncated, _ = env.step(np.zeros(2))
        assert not (terminated or truncated)
    assert env.observation_space.contains(obs)


def test_parallel_env_vessels_leave_when_they_finish() -> None:
    scenario = Scenario(
        "two_lanes",
        (straight("short", (0.0, 0.0), (1000.0, 0.0)), straight("long", (0.0, 2000.0), (4000.0, 2000.0))),
        duration_s=1500.0,
    )
    env = SeaParallelEnv(config={"n_vessels": 2})
    env.reset(seed=0, options={"scenario": scenario})
    assert env.agents == ["vessel_0", "vessel_1"]
    finished_at = {}
    for step in range(1, 400):
        _, _, terminations, _, infos = env.step({agent: np.zeros(2) for agent in env.agents})
        for agent, done in terminations.items():
            if done:
                finished_at[agent] = step
                assert infos[agent]["termination_reason"] == "arrived"
        if not env.agents:
            break
    assert finished_at["vessel_0"] < finished_at["vessel_1"]  # the short path ends first; the other goes on
    with pytest.raises(RuntimeError, match="no agent left"):
        env.step({})


def test_shared_policy_vec_env_trains_five_vessels_with_one_network() -> None:
    vec_env = SharedPolicyVecEnv(SeaParallelEnv())
    assert vec_env.num_envs == 5
    model = TD3(
        "MlpPolicy",
        vec_env,
        learning_starts=50,
        train_freq=1,
        gradient_steps=1,
        batch_size=32,
        policy_kwargs={"net_arch": [32, 32]},
        replay_buffer_class=ActiveTransitionReplayBuffer,
        seed=0,
    )
    model.learn(total_timesteps=5 * 120)
    buffer: ActiveTransitionReplayBuffer = model.replay_buffer  # type: ignore[assignment]
    assert buffer.pos == 120
    assert buffer.valid_mask[:120].any()


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ({"decision_intervall_s": 5.0}, "did you mean 'decision_interval_s'"),
        ({"decision_interval_s": 5.5}, "must be a multiple of integration_step_s"),
        ({"controlled": "some"}, "expected 'first' or 'all'"),
        ({"scenario": "imazu-23"}, "imazu-1'..'imazu-22'"),
        ({"encounter_kinds": "head_on,spiral"}, r"unknown kind\(s\) \['spiral'\]"),
        ({"reward_weights": {"progres": 1.0}}, r"unknown term\(s\) \['progres'\]"),
        ({"n_observed_targets": 0}, r"outside \[1, 20\]"),
        ({"max_heading_offset_deg": "wide"}, "expected a finite number"),
        ({"heading_action_map": "quadratic"}, "expected 'cubic' or 'linear'"),
        ({"arrival_gate_lengths": 0.0}, r"arrival_gate_lengths: 0.0 is outside \[0.1, 100.0\] L"),
        ({"off_path_lengths": 0.2}, r"off_path_lengths: 0.2 is outside \[0.5, 1000.0\] L"),
        ({"off_path_grace_s": -5.0}, r"off_path_grace_s: -5.0 is outside \[0.0, 3600.0\] s"),
        ({"generator": {"adverse_fraction": 0.5}}, r"unknown setting\(s\) \['adverse_fraction'\]"),
        ({"generator": {"adverse_probability": 2.0}}, "adverse_probability: expected a probability"),
        ({"autopilot": {"heading_kp": -1.0}}, "MaritimeConfig.autopilot: .*heading_kp"),
        ({"drift": {"current_knots": -1.0}}, "MaritimeConfig.drift: .*current_knots"),
        ({"drift": {"current_speed": 1.0}}, r"drift: unknown setting\(s\) \['current_speed'\]"),
        ({"colregs": {"early_action_tcpa": 600.0}}, r"colregs: unknown setting\(s\) \['early_action_tcpa'\]"),
        ({"colregs": {"thresholds": {"head_on_deg": 5.0}}}, r"colregs.thresholds: unknown setting\(s\) \['head_on_deg'\]"),
    ],
)
def test_bad_configs_give_clear_errors(config: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("eadrl/SeaEncounter-v0", config=config)


def test_bad_actions_and_options_give_clear_errors() -> None:
    env = SeaEncounterEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(2,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="reset option 'scenario' must be a Scenario"):
        env.reset(options={"scenario": "head_on"})
    two = Scenario("two", (straight("a", (0.0, 0.0), (100.0, 0.0)), straight("b", (0.0, 500.0), (100.0, 500.0))), 100.0)
    with pytest.raises(ValueError, match="has 2 controlled vessels, this env drives 1"):
        env.reset(options={"scenario": two})
    with pytest.raises(ValueError, match="render_mode"):
        SeaEncounterEnv(render_mode="human")


def test_replayed_vessel_follows_its_recorded_track() -> None:
    # A recorded target that appears at t = 100 s, runs east at 5 m/s with a heading wrap, and leaves at t = 600 s.
    times = np.array([100.0, 350.0, 600.0])
    track = RecordedTrack(
        time_s=times,
        position_m=np.array([[2000.0, -1000.0], [2000.0, 250.0], [2000.0, 1500.0]]),
        heading_rad=np.deg2rad([359.0, 1.0, 3.0]),
        speed_m_s=np.array([5.0, 5.0, 5.0]),
    )
    target = VesselSpec("recorded", track.position_m[[0, -1]], 5.0, role="replayed", track=track)
    scenario = Scenario("replay", (straight("own", (0.0, 0.0), (8000.0, 0.0)), target), duration_s=1000.0)
    env = SeaEncounterEnv()
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    task: MaritimeTask = env.unwrapped.task
    present = env.observation_layout.index("target0_present")
    assert env.observation_layout.denormalise(obs)[present] == 0.0  # not yet in the scene
    for step in range(1, 140):
        obs, *_ = env.step(np.zeros(2))
        t = 5.0 * step
        inside = 100.0 <= t <= 600.0
        assert task.alive[1] == inside
        assert env.observation_layout.denormalise(obs)[present] == float(inside)
        if inside:
            east = -1000.0 + 5.0 * (t - 100.0)
            np.testing.assert_allclose(task.dynamics.state[1, :2], [2000.0, east], atol=1e-9)
            heading = np.deg2rad(-1.0 + 4.0 * (t - 100.0) / 500.0)  # across the 359/0 wrap, the short way
            assert task.dynamics.state[1, 2] == pytest.approx(heading, abs=1e-9)


def test_recorded_track_rejects_bad_samples() -> None:
    with pytest.raises(ValueError, match="strictly increasing"):
        RecordedTrack(np.array([0.0, 0.0]), np.zeros((2, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="must be finite"):
        RecordedTrack(np.array([0.0, 1.0]), np.array([[0.0, np.nan], [1.0, 1.0]]), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="T >= 2"):
        RecordedTrack(np.array([0.0, 1.0]), np.zeros((3, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="required for, and only for, role 'replayed'"):
        VesselSpec("x", np.array([[0.0, 0.0], [1.0, 0.0]]), 5.0, role="replayed")


NARROW_HEAD_ON = {"colregs": {"thresholds": {"head_on_course_diff_deg": 1.0, "head_on_bearing_deg": 1.0}}}


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_configured_colregs_thresholds_classify_the_encounters(kernels: str) -> None:
    """Imazu case 1 is head-on; with a head-on window of 1 deg the target becomes a crossing once the courses
    differ from reciprocal by more (the thresholds were given to the monitor only, the classification kept the
    defaults)."""
    from eadrl.envs.maritime import compiled
    from eadrl.envs.maritime.colregs import Encounter

    if kernels == "numba" and not compiled.AVAILABLE:
        pytest.skip("numba is not installed")
    seen = {}
    for name, config in (("default", {}), ("narrow", NARROW_HEAD_ON)):
        env = gym.make("eadrl/SeaImazu-v0", config={"scenario": "imazu-1", "kernels": kernels, **config}).unwrapped
        env.reset(seed=0)
        found: set[int] = set()
        for _ in range(40):
            env.step(np.zeros(2))
            found |= set(np.unique(env.task.encounters).tolist())
        seen[name] = found
    crossing = {int(Encounter.CROSSING_GIVE_WAY), int(Encounter.CROSSING_STAND_ON)}
    assert int(Encounter.HEAD_ON) in seen["default"] and not seen["default"] & crossing
    assert seen["narrow"] & crossing


def test_batched_env_classifies_with_the_configured_thresholds() -> None:
    from eadrl.envs.maritime.batched import BatchedSeaEnv

    config = {"scenario": "imazu-1", **NARROW_HEAD_ON}
    batched = BatchedSeaEnv(2, "eadrl/SeaImazu-v0", config=config)
    batched.reset(seed=[0, 1])
    singles = [gym.make("eadrl/SeaImazu-v0", config=config).unwrapped for _ in range(2)]
    for seed, env in enumerate(singles):
        env.reset(seed=seed)
    for _ in range(40):
        batched.step(np.zeros((2, 2)))
        for scene, env in enumerate(singles):
            env.step(np.zeros(2))
            n = env.task.n_vessels
            assert np.array_equal(batched.task.encounters[scene, :n, :n], env.task.encounters)
