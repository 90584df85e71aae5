"""The batched sea vector env against the single envs it batches (issue 13), and its stacked parts against one scene.

B single envs seeded s_0 ... s_{B-1} and stepped with the same actions (autoresets included, in every gymnasium
autoreset mode) and a :class:`BatchedSeaEnv` seeded alike must give the same observations, rewards, terminations
and truncations bit for bit (float arrays compared as their bit patterns), and equal trace rows, termination reasons
and episode metrics (floats compared by ``repr``, so -0.0 and NaN count). No tolerance is needed anywhere: every
stacked operation is bit-exact (the one that is not when fused, the BLAS product of the RK4 step, is made once per
scene, see :class:`~eadrl.envs.maritime.dynamics.StackedFleetDynamics`). Bit-exact results depend on the machine's
numpy and BLAS kernels in the same way for both sides, so unlike the step recording these tests hold on any machine.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_returned_data_not_reused, data_equivalence
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space
from gymnasium.wrappers.vector import DictInfoToList
from shapely.geometry import Polygon
from stable_baselines3 import TD3
from stable_baselines3.common.vec_env import DummyVecEnv

import eadrl  # noqa: F401  (registers the ids)
from eadrl.envs.common.vec_env import VectorEnvAdapter
from eadrl.envs.maritime.autopilot import SUPPLY_VESSEL_GAINS, HeadingSpeedAutopilot
from eadrl.envs.maritime.batched import BatchedSeaEnv, _sum_of_active, batches, max_vessels_of
from eadrl.envs.maritime.colregs import ColregsMonitor, StackedColregsMonitor, classify_encounters_of
from eadrl.envs.maritime.dynamics import FleetDynamics, StackedFleetDynamics
from eadrl.envs.maritime.envs import SeaEncounterEnv, SeaMultiVesselEnv
from eadrl.envs.maritime.guidance import StackedPaths, WaypointPaths
from eadrl.envs.maritime.land import LandMap
from eadrl.envs.maritime.risk import domain_coefficients, pairwise_risk_of, vessel_arrays
from eadrl.envs.maritime.scenario import Scenario, VesselSpec
from eadrl.envs.maritime.task import MaritimeConfig
from eadrl.envs.maritime.vessel import SUPPLY_VESSEL

ADVERSE_WITH_CURRENT = {
    "drift": {"current_knots": 1.2, "current_direction_deg": 40.0, "wind_knots": 20.0, "wind_from_deg": 250.0},
    "generator": {"adverse_probability": 0.6},
}


def bits(array: np.ndarray) -> np.ndarray:
    """The bit patterns of a float array (equal exactly when the floats are identical, -0.0 and NaN included)."""
    array = np.ascontiguousarray(array)
    return array.view(np.int32 if array.dtype == np.float32 else np.int64)


def same(a: Any, b: Any) -> bool:
    """Equal values of equal types; floats by ``repr`` (exact, NaN equal to NaN, -0.0 not equal to 0.0)."""
    if isinstance(a, float) and isinstance(b, float):
        return repr(a) == repr(b)
    if isinstance(a, dict) and isinstance(b, dict):
        return list(a) == list(b) and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def _actions(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Random actions, a little beyond [-1, 1] (clipped by the envs), with some scenes on the zero action."""
    actions = rng.uniform(-1.2, 1.2, shape).astype(np.float32)
    actions[rng.random(shape[0]) < 0.3] = 0.0
    return actions


class _SingleEnvs:
    """B single envs driven like a vector env of the given autoreset mode (the reference)."""

    def __init__(self, env_id: str, config: dict[str, Any], n: int, mode: AutoresetMode) -> None:
        self.envs = [gym.make(env_id, config=config, disable_env_checker=True) for _ in range(n)]
        self.mode = mode
        self.due = np.zeros(n, dtype=bool)  # NEXT_STEP: reset at the next step

    def reset(self, seeds: list[int]) -> np.ndarray:
        return np.stack([env.reset(seed=seed)[0] for env, seed in zip(self.envs, seeds, strict=True)])

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[Any]]:
        """(obs, rewards, terminated, truncated) and per env (info, final obs), None for an env reset at this step."""
        out: list[tuple[Any, float, bool, bool]] = []
        infos: list[tuple[dict[str, Any], Any] | None] = []
        for i, env in enumerate(self.envs):
            if self.due[i]:
                out.append((env.reset()[0], 0.0, False, False))
                infos.append(None)
                self.due[i] = False
                continue
            obs, reward, terminated, truncated, info = env.step(actions[i])
            final = None
            if terminated or truncated:
                if self.mode == AutoresetMode.SAME_STEP:
                    final, obs = obs, env.reset()[0]
                elif self.mode == AutoresetMode.NEXT_STEP:
                    self.due[i] = True
            out.append((obs, float(reward), terminated, truncated))
            infos.append((info, final))
        columns = [np.array(column) for column in zip(*out, strict=True)]
        return columns[0], columns[1], columns[2], columns[3], infos


def _compare_rollouts(
    env_id: str,
    config: dict[str, Any],
    n: int,
    steps: int,
    mode: AutoresetMode,
    manual_reset: Callable[[int, int], int | None] | None = None,
) -> int:
    """Step B single envs and a BatchedSeaEnv side by side, asserting equality; return the number of episode ends.

    :param manual_reset: DISABLED mode: (scene, step) -> the seed to reset an ended scene with (None: its generator)
    """
    seeds = [1000 + 17 * i for i in range(n)]
    single = _SingleEnvs(env_id, config, n, mode)
    batched = BatchedSeaEnv(n, env_id, config, autoreset_mode=mode, trace=True)
    assert np.array_equal(bits(single.reset(seeds)), bits(batched.reset(seed=seeds)[0]))
    rng = np.random.default_rng(n)
    ends = 0
    for step in range(steps):
        actions = _actions(rng, (n, 2 * batched.task.n_agents))
        obs, rewards, terminated, truncated, infos = single.step(actions)
        b_obs, b_rewards, b_terminated, b_truncated, b_infos = batched.step(actions)
        assert np.array_equal(bits(obs), bits(b_obs)), f"step {step}: observations differ"
        assert np.array_equal(bits(rewards), bits(b_rewards)), f"step {step}: rewards differ"
        assert np.array_equal(terminated, b_terminated) and np.array_equal(truncated, b_truncated), f"step {step}"
        ended_info = b_infos.get("final_info", b_infos)
        for i, pair in enumerate(infos):
            if pair is None:  # NEXT_STEP: reset at this step, nothing stepped
                assert not b_infos["_trace"][i]
                continue
            info, final = pair
            assert same(info["trace"], b_infos["trace"][i]), f"step {step}, scene {i}: trace rows differ"
            terms = b_infos["reward_terms"]
            if batched.joint:  # per agent that acted: its terms; the batched env has a column per agent
                names = batched.task.tasks[i].agent_names
                per_agent = {name: {k: float(terms[k][i][names.index(name)]) for k in terms} for name in info["reward_terms"]}
                assert same(info["reward_terms"], per_agent)
            else:
                assert same(info["reward_terms"], {k: float(terms[k][i]) for k in terms})
            if "episode_metrics" in info:
                ends += 1
                assert ended_info["_episode_metrics"][i]
                assert same(info["episode_metrics"], ended_info["episode_metrics"][i]), f"step {step}, scene {i}"
                assert same(info["termination_reason"], ended_info["termination_reason"][i])
                if final is not None:
                    assert np.array_equal(bits(final), bits(b_infos["final_obs"][i]))
        if manual_reset is not None and (terminated | truncated).any():
            done = terminated | truncated
            reseeds = [manual_reset(i, step) if done[i] else None for i in range(n)]
            reset_obs = np.stack(
                [
                    e.reset(seed=s)[0] if d else obs[i]
                    for i, (e, s, d) in enumerate(zip(single.envs, reseeds, done, strict=True))
                ]
            )
            b_reset = batched.reset(seed=reseeds, options={"reset_mask": done})[0]
            assert np.array_equal(bits(reset_obs), bits(b_reset))
    return ends


@pytest.mark.parametrize(
    ("env_id", "config", "n", "steps", "mode"),
    [
        ("eadrl/SeaEncounter-v0", {}, 6, 260, AutoresetMode.NEXT_STEP),
        ("eadrl/SeaEncounter-v0", ADVERSE_WITH_CURRENT, 6, 220, AutoresetMode.SAME_STEP),
        ("eadrl/SeaMultiVessel-v0", {}, 3, 230, AutoresetMode.SAME_STEP),
    ],
    ids=["encounter-next-step", "encounter-adverse-current-same-step", "multi-vessel-same-step"],
)
def test_batched_scenes_give_exactly_the_trajectories_of_single_envs(
    env_id: str, config: dict[str, Any], n: int, steps: int, mode: AutoresetMode
) -> None:
    assert _compare_rollouts(env_id, config, n, steps, mode) >= 2  # autoresets were part of the comparison


def test_disabled_autoreset_with_resets_by_mask_and_new_seeds() -> None:
    config = {"off_path_lengths": 1.0, "off_path_grace_s": 0.0}  # random actions leave the path: short episodes
    reseed = lambda scene, step: 7 * step + scene if scene % 2 else None  # noqa: E731 - odd scenes get new seeds
    assert _compare_rollouts("eadrl/SeaImazu-v0", config, 4, 160, AutoresetMode.DISABLED, reseed) >= 2


def test_a_finished_scene_idles_until_it_is_reset() -> None:
    env = BatchedSeaEnv(2, "eadrl/SeaEncounter-v0", autoreset_mode=AutoresetMode.DISABLED)
    env.reset(seed=3)
    actions = np.zeros((2, 2), dtype=np.float32)
    actions[0] = 1.0  # a hard turn: scene 0 leaves its path and ends first
    for _ in range(400):
        obs, rewards, terminated, truncated, _ = env.step(actions)
        if terminated[0] or truncated[0]:
            break
    final = obs[0].copy()
    for _ in range(3):
        obs, rewards, terminated, truncated, infos = env.step(actions)
        assert np.array_equal(obs[0], final) and rewards[0] == 0.0 and not terminated[0] and not truncated[0]
        assert not infos["_reward_terms"][0] and infos["_reward_terms"][1]
    obs, _ = env.reset(seed=[5, None], options={"reset_mask": np.array([True, False])})
    assert np.array_equal(obs[0], gym.make("eadrl/SeaEncounter-v0").reset(seed=5)[0])


def test_vector_env_declarations_and_gymnasium_checks() -> None:
    env = BatchedSeaEnv(3, "eadrl/SeaMultiVessel-v0", autoreset_mode="SameStep")
    single = SeaMultiVesselEnv()
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert BatchedSeaEnv(1).metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP  # gymnasium's default
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    assert env.observation_space == batch_space(single.observation_space, 3)
    assert env.classic_manoeuvres is None and env.behaviour_partition is not None
    obs, infos = env.reset(seed=11)
    assert env.observation_space.contains(obs) and list(infos["agents"][0]) == list(single.task.agent_names)
    assert data_equivalence(env.reset(seed=11), (obs, infos))  # the same seed, the same scenes
    listed = DictInfoToList(env)  # every info key has a mask of the right length
    listed.reset(seed=1)
    for _ in range(3):
        *_, list_infos = listed.step(env.action_space.sample())
        assert len(list_infos) == 3 and all("reward_terms" in info for info in list_infos)
    check_returned_data_not_reused(BatchedSeaEnv(1, "eadrl/SeaEncounter-v0"))  # type: ignore[arg-type]


def test_bad_input_gives_clear_errors() -> None:
    env = BatchedSeaEnv(2, "eadrl/SeaEncounter-v0")
    with pytest.raises(RuntimeError, match=r"scene\(s\) \[0, 1\] never reset"):
        env.step(np.zeros((2, 2)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 2\)"):
        env.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"finite, got NaN or inf for scene\(s\) \[1\]"):
        env.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match="expected 2 seeds"):
        env.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    with pytest.raises(ValueError, match="env_id must be one of"):
        BatchedSeaEnv(2, "eadrl/SeaAISReplay-v0")
    with pytest.raises(ValueError, match="num_envs"):
        BatchedSeaEnv(0)
    tidal = {"drift": {"current_table": [[0.0, 1.0, 0.0], [3600.0, 1.0, 180.0]]}}
    assert not batches("eadrl/SeaEncounter-v0", tidal) and not batches("eadrl/SeaAISReplay-v0")
    with pytest.raises(ValueError, match="drift must be constant"):
        BatchedSeaEnv(2, config=tidal)
    island = LandMap([Polygon([(1500.0, -200.0), (1500.0, 200.0), (1800.0, 200.0), (1800.0, -200.0)])])
    path = np.array([[0.0, 0.0], [4000.0, 0.0]])
    with_land = Scenario("island", (VesselSpec("own", path, 7.0),), duration_s=900.0, land=island)
    with pytest.raises(ValueError, match="does not fit the batch"):
        env.reset(options={"scenario": with_land})


def test_max_vessels_follow_the_config() -> None:
    assert max_vessels_of(MaritimeConfig()) == 5
    assert max_vessels_of(MaritimeConfig(encounter_kinds="head_on,crossing_port")) == 2
    assert max_vessels_of(MaritimeConfig(n_vessels=7)) == 7
    assert max_vessels_of(MaritimeConfig(scenario="imazu")) == 4


def test_sb3_adapter_behaves_as_dummy_vec_env_over_single_envs() -> None:
    n = 3
    reference = DummyVecEnv([lambda: gym.make("eadrl/SeaEncounter-v0", disable_env_checker=True) for _ in range(n)])
    adapter = VectorEnvAdapter(BatchedSeaEnv(n, "eadrl/SeaEncounter-v0", autoreset_mode=AutoresetMode.SAME_STEP))
    reference.seed(21)
    adapter.seed(21)
    assert np.array_equal(np.asarray(reference.reset()), np.asarray(adapter.reset()))
    rng = np.random.default_rng(2)
    ends = 0
    for _ in range(260):
        actions = _actions(rng, (n, 2))
        reference.step_async(actions)
        adapter.step_async(actions)
        obs, rewards, dones, infos = reference.step_wait()
        b_obs, b_rewards, b_dones, b_infos = adapter.step_wait()
        assert np.array_equal(np.asarray(obs), np.asarray(b_obs)) and np.array_equal(rewards, b_rewards)
        assert np.array_equal(dones, b_dones)
        assert b_rewards.dtype == np.float32 and b_dones.dtype == np.bool_
        for i in np.flatnonzero(dones).tolist():
            ends += 1
            assert np.array_equal(infos[i]["terminal_observation"], b_infos[i]["terminal_observation"])
            assert infos[i]["TimeLimit.truncated"] == b_infos[i]["TimeLimit.truncated"]
            assert same(infos[i]["episode_metrics"], b_infos[i]["episode_metrics"])
    assert ends >= 1
    assert adapter.get_attr("observation_layout", [0, 2]) == [adapter.env.observation_layout] * 2  # type: ignore[attr-defined]
    assert adapter.env_is_wrapped(DummyVecEnv) == [False] * n
    with pytest.raises(ValueError, match="same step"):
        VectorEnvAdapter(BatchedSeaEnv(1))


def test_td3_learns_on_the_adapter() -> None:
    env = VectorEnvAdapter(BatchedSeaEnv(2, "eadrl/SeaEncounter-v0", autoreset_mode=AutoresetMode.SAME_STEP))
    model = TD3("MlpPolicy", env, learning_starts=20, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    model.learn(60)
    assert model.num_timesteps >= 60 and model.replay_buffer is not None and model.replay_buffer.size() >= 30


# ---------------------------------------------------------------------- the stacked parts


def _fleet(n: int, rng: np.random.Generator) -> FleetDynamics:
    models = [SUPPLY_VESSEL] * n
    fleet = FleetDynamics(models, 1.0, autopilot=HeadingSpeedAutopilot(models, [SUPPLY_VESSEL_GAINS] * n))
    state = np.zeros((n, 6))
    state[:, :2], state[:, 2], state[:, 3] = rng.uniform(-3000, 3000, (n, 2)), rng.uniform(-3, 3, n), rng.uniform(3, 8, n)
    fleet.reset(state)
    return fleet


@pytest.mark.parametrize("n_agents", [1, 3, 5, 7, 8, 12])
def test_joint_rewards_add_the_active_agents_as_numpy_adds_them(n_agents: int) -> None:
    """The joint reward of every scene is ``rewards[active].sum()`` of its row bit for bit, -0.0 and magnitudes far
    apart included, on both sides of numpy's pairwise summation (8 terms)."""
    rng = np.random.default_rng(n_agents)
    rewards = rng.normal(size=(4000, n_agents)) * 10.0 ** rng.integers(-8, 9, size=(4000, n_agents))
    rewards[rng.random(rewards.shape) < 0.1] = -0.0
    active = rng.random(rewards.shape) < 0.7
    expected = np.array([row[mask].sum() for row, mask in zip(rewards, active, strict=True)])
    np.testing.assert_array_equal(bits(_sum_of_active(rewards, active)), bits(expected))


def test_stacked_fleet_advances_each_scene_exactly_as_its_own_fleet() -> None:
    rng = np.random.default_rng(4)
    counts = [3, 5, 2, 5, 4, 2, 5]
    fleets = [_fleet(n, rng) for n in counts]
    stack = StackedFleetDynamics(len(counts), 5, SUPPLY_VESSEL, SUPPLY_VESSEL_GAINS)
    for scene, fleet in enumerate(fleets):
        stack.load(scene, fleet)
    for step in range(40):
        heading, speed = rng.uniform(-3, 3, (7, 5)), rng.uniform(0, 8, (7, 5))
        moving = rng.random((7, 5)) > 0.15
        stack.advance(heading, speed, 5.0, moving)
        for scene, fleet in enumerate(fleets):
            n = fleet.n_vessels
            fleet.advance(heading[scene, :n], speed[scene, :n], 5.0, active=moving[scene, :n])
        if step == 20:  # a scene changes its vessel count
            fleets[2] = _fleet(4, rng)
            stack.load(2, fleets[2])
    for scene, fleet in enumerate(fleets):
        n = fleet.n_vessels
        for stacked, own in (
            (stack.state, fleet.state),
            (stack.velocity_ned_m_s, fleet.velocity_ned_m_s),
            (stack.speed_m_s, fleet.speed_m_s),
            (stack.rudder_rad, fleet.rudder_rad),
            (stack.thrust_n, fleet.thrust_n),
        ):
            assert np.array_equal(bits(stacked[scene, :n]), bits(own))
    with pytest.raises(ValueError, match="at most 5 vessels"):
        stack.load(0, _fleet(6, rng))
    with pytest.raises(ValueError, match="finite"):
        stack.advance(np.full((7, 5), np.nan), np.ones((7, 5)), 5.0, np.ones((7, 5), dtype=bool))


def test_stacked_paths_switch_and_measure_as_each_scene_s_paths() -> None:
    rng = np.random.default_rng(5)
    scenes = [
        WaypointPaths([np.cumsum(rng.uniform(-900, 900, (rng.integers(2, 6), 2)), axis=0) for _ in range(n)], 200.0, 150.0)
        for n in (2, 4, 3)
    ]
    stack = StackedPaths(3, 4)
    for scene, paths in enumerate(scenes):
        stack.load(scene, paths)
    position = np.zeros((3, 4, 2))
    for _ in range(30):
        for scene, paths in enumerate(scenes):
            n = paths.n_vessels
            start = np.array([path[0] for path in paths.paths])
            position[scene, :n] = start + rng.uniform(-500, 2500, (n, 2))
        errors = stack.update(position)
        for scene, paths in enumerate(scenes):
            n = paths.n_vessels
            own = paths.update(position[scene, :n])
            for stacked, single in zip(errors, own, strict=True):
                assert np.array_equal(stacked[scene, :n], single)


def test_risk_and_encounters_of_stacked_scenes_are_each_scene_s_own() -> None:
    rng = np.random.default_rng(6)
    position, velocity = rng.uniform(-2000, 2000, (4, 5, 2)), rng.uniform(-8, 8, (4, 5, 2))
    heading = rng.uniform(-np.pi, np.pi, (4, 5))
    bow, ahead, astern = domain_coefficients(np.full(5, 80.0), np.full(5, 15.0))
    stacked_operands = np.stack((position, velocity)).view(np.complex128)[..., 0]
    risk = pairwise_risk_of(stacked_operands, heading, (bow, ahead[:, None], astern[:, None]), 3704.0)
    encounters = classify_encounters_of(stacked_operands, heading, risk)
    for scene in range(4):
        operands = vessel_arrays(position[scene], velocity[scene])
        own = pairwise_risk_of(operands, heading[scene], (bow, ahead, astern), 3704.0)
        for stacked, single in zip(risk, own, strict=True):
            assert np.array_equal(stacked[scene], single)
        assert np.array_equal(encounters[scene], classify_encounters_of(operands, heading[scene], own))
    assert encounters.any()


def test_stacked_monitor_loads_and_stores_a_scene_unchanged() -> None:
    env = SeaEncounterEnv()
    env.reset(seed=8)
    for _ in range(60):
        env.step(np.zeros(2, dtype=np.float32))
    monitor = env.task.colregs
    stack = StackedColregsMonitor(3, 5)
    stack.load(1, monitor)
    copy = ColregsMonitor(monitor.n_vessels)
    copy.reset(np.zeros(monitor.n_vessels), np.zeros(monitor.n_vessels))
    copy.update(
        np.zeros((monitor.n_vessels,) * 2, dtype=np.int64), env.task.risk, np.zeros(monitor.n_vessels),
        np.zeros(monitor.n_vessels), 0.0, np.zeros(monitor.n_vessels),
    )  # fmt: skip
    stack.store(1, copy)
    assert same(copy.summary(), monitor.summary()) and np.array_equal(copy.latched, monitor.latched)
    with pytest.raises(TypeError, match="store the scene"):
        stack.summary()
