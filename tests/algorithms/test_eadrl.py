"""EADRL: stage 1 acts and stores classic behaviours, the elastic switch, save/load, continuation, VecEnvs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from eadrl.algorithms import DRL, EADRL
from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer
from eadrl.envs.common.vec_env import SharedPolicyVecEnv
from tests.algorithms.envs import ActionRecorder, PartitionedEnv
from tests.envs.common.test_vec_env import ToyLineParallelEnv

TINY: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [16, 16]},
    "learning_starts": 20,
    "batch_size": 16,
    "buffer_size": 2_000,
    "device": "cpu",
    "seed": 0,
    "min_function_learning_steps": 0,
}
GRID = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])  # classic actions of PartitionedEnv's [-2, 2] action box, 5 bins


def tiny_eadrl(env: Any, **kwargs: Any) -> EADRL:
    return EADRL("MlpPolicy", env, **{**TINY, **kwargs})


class CaptureOutput(KVWriter):
    """Keeps every dumped log row."""

    def __init__(self) -> None:
        self.rows: list[dict[str, Any]] = []

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0) -> None:
        self.rows.append(dict(key_values))

    def close(self) -> None:
        pass


def capture_logs(model: EADRL) -> CaptureOutput:
    output = CaptureOutput()
    model.set_logger(Logger(folder=None, output_formats=[output]))
    return output


def test_stage_one_executes_classic_actions_and_stores_classic_states() -> None:
    recorder = ActionRecorder(PartitionedEnv())
    model = tiny_eadrl(recorder, max_function_learning_steps=10_000)
    model.learn(300)
    assert model.stage == 1 and model.classifier is not None and model.classifier.declared
    classifier, table = model.classifier, model.pool.classic
    executed = np.array([a for _, a in recorder.records])
    assert len(executed) == 300 and np.isin(executed, GRID).all()  # warm-up and policy actions alike
    # every stored observation is the classic state of its sub-space, every stored action a classic action
    state_ids, next_ids = table.column("state_id"), table.column("next_state_id")
    for ids, column in [(state_ids, "observation"), (next_ids, "next_observation")]:
        stored = table.column(column)
        np.testing.assert_array_equal(stored, classifier.classic_states(ids, np.full_like(stored, np.nan)))
        np.testing.assert_array_equal(classifier.classify_states(stored), ids)
    np.testing.assert_array_equal(table.column("action"), classifier.classic_actions(table.column("action_id")))
    # every executed transition was folded into the entry of its (state, action) sub-space pair
    obs = np.array([o for o, _ in recorder.records], dtype=np.float32)
    keys = zip(classifier.classify_states(obs).tolist(), classifier.classify_actions(executed / 2.0).tolist(), strict=True)
    assert (table.lookup(keys) >= 0).all()
    assert table.column("count").sum() == model.pool.classic_raw_transitions == 300
    assert model.pool.n_classic_entries <= 6 * 5 and model.pool.size() == 0  # nothing in the ordinary ring


def test_switch_when_pool_and_critic_loss_settle_is_logged() -> None:
    model = tiny_eadrl(
        PartitionedEnv(),
        n_action_bins=3,
        min_function_learning_steps=200,
        max_function_learning_steps=5_000,
        switch_window_steps=100,
        pool_growth_tolerance=0.05,
        critic_loss_tolerance=1e9,  # the loss criterion always holds: the pool decides
    )
    output = capture_logs(model)
    model.learn(1_000, log_interval=1)
    assert model.stage == 2 and model.switch_reason == "settled"
    assert model.switch_step is not None and 200 <= model.switch_step < 1_000 and model.switch_step % 100 == 0
    assert model.window_pool_growth <= 0.05
    stages = [row["eadrl/stage"] for row in output.rows]
    assert stages[0] == 1 and stages[-1] == 2 and sorted(stages) == stages
    [switch_row] = [row for row in output.rows if "eadrl/switch_reason" in row]
    assert switch_row["eadrl/switch_reason"] == "settled" and switch_row["eadrl/switch_step"] == model.switch_step
    stage_one = [row for row in output.rows if row["eadrl/stage"] == 1 and "function_learning/critic_loss" in row]
    stage_two = [row for row in output.rows if "optimisation_learning/critic_loss" in row]
    assert stage_one and stage_two
    for key in (
        "eadrl/n_classic_states",
        "eadrl/n_classic_actions",
        "eadrl/pool_size",
        "eadrl/pool_growth",
        "eadrl/compression_ratio",
    ):
        assert key in output.rows[-1]
    assert output.rows[-1]["eadrl/n_classic_actions"] <= 3
    # stage 2 stores ordinary transitions in the ring; the table stops growing
    assert model.pool.size() == 1_000 - model.switch_step
    assert model.pool.classic_raw_transitions == model.switch_step


def test_switch_at_max_steps_and_without_function_learning() -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=150)
    model.learn(200)
    assert (model.switch_step, model.switch_reason) == (150, "max_steps")
    recorder = ActionRecorder(PartitionedEnv())
    direct = tiny_eadrl(recorder, max_function_learning_steps=0)
    assert (direct.stage, direct.switch_step, direct.switch_reason) == (2, 0, "no_function_learning")
    direct.learn(60)
    executed = np.array([a for _, a in recorder.records])
    assert not np.isin(executed, GRID).all() and direct.pool.n_classic_entries == 0


@pytest.mark.parametrize("stage", [1, 2])
def test_save_load_round_trip(tmp_path: Path, stage: int) -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=100 if stage == 2 else 10_000)
    model.learn(200)
    assert model.stage == stage
    obs = np.random.default_rng(0).uniform(-1, 1, size=(16, 3)).astype(np.float32)
    before, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model")
    model.save_replay_buffer(tmp_path / "pool")
    loaded = EADRL.load(tmp_path / "model", env=PartitionedEnv(), device="cpu")
    loaded.load_replay_buffer(tmp_path / "pool")
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    assert (loaded.stage, loaded.switch_step, loaded.switch_reason) == (model.stage, model.switch_step, model.switch_reason)
    assert loaded.classifier is not None and model.classifier is not None
    assert loaded.classifier.n_classic_states == model.classifier.n_classic_states
    if stage == 1:
        assert np.isin(after, GRID).all()  # stage 1 predicts classic actions
    assert isinstance(loaded.replay_buffer, ClassicBehaviourReplayBuffer)
    assert loaded.pool.classic.row_of == model.pool.classic.row_of and loaded.pool.size() == model.pool.size()
    np.testing.assert_array_equal(loaded.pool.classic.column("reward"), model.pool.classic.column("reward"))
    single, _ = loaded.predict(obs[0], deterministic=True)
    np.testing.assert_array_equal(single, after[0])
    # Without an env (deployment, ``eadrl replay``) the model loads and predicts the same.
    bare = EADRL.load(tmp_path / "model", device="cpu")
    np.testing.assert_array_equal(bare.predict(obs, deterministic=True)[0], after)


def test_continue_training_resumes_the_stage(tmp_path: Path) -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=300, switch_window_steps=10_000)
    model.learn(100)
    model.learn(100, reset_num_timesteps=False)
    assert model.num_timesteps == 200 and model.stage == 1
    model.save(tmp_path / "model")
    model.save_replay_buffer(tmp_path / "pool")
    loaded = EADRL.load(tmp_path / "model", env=PartitionedEnv(), device="cpu")
    loaded.load_replay_buffer(tmp_path / "pool")
    raw_before = loaded.pool.classic_raw_transitions
    loaded.learn(200, reset_num_timesteps=False)
    assert loaded.num_timesteps == 400 and (loaded.switch_step, loaded.switch_reason) == (300, "max_steps")
    assert loaded.pool.classic_raw_transitions == raw_before + 100 and loaded.pool.size() == 100
    loaded.learn(50)  # a fresh step count does not bring stage 1 back
    assert loaded.stage == 2 and loaded.num_timesteps == 50


def test_vec_env_with_two_envs() -> None:
    env = make_vec_env(PartitionedEnv, n_envs=2, seed=0)
    model = tiny_eadrl(env, max_function_learning_steps=121, switch_window_steps=10_000)
    model.learn(200)
    assert model.switch_step == 122  # num_timesteps moves by 2; the first count >= 121
    assert model.pool.classic_raw_transitions == 122 and model.pool.size() * 2 == 200 - 122


def test_inactive_vessel_slots_never_enter_the_pool() -> None:
    class CountActive(BaseCallback):
        active = 0

        def _on_step(self) -> bool:
            self.active += sum(bool(info["active"]) for info in self.locals["infos"])
            return True

    counter = CountActive()
    model = tiny_eadrl(SharedPolicyVecEnv(ToyLineParallelEnv(max_steps=4)), max_function_learning_steps=10_000)
    model.learn(120, callback=counter)
    assert 0 < counter.active < model.num_timesteps  # some slots were inactive
    assert model.pool.classic_raw_transitions == counter.active


def test_eval_callback_and_tensorboard_across_the_switch(tmp_path: Path) -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=100, tensorboard_log=str(tmp_path / "tb"))
    eval_callback = EvalCallback(Monitor(PartitionedEnv()), eval_freq=60, n_eval_episodes=2, log_path=str(tmp_path / "eval"))
    model.learn(200, callback=eval_callback)
    evaluations = np.load(tmp_path / "eval" / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [60, 120, 180]
    assert any((tmp_path / "tb").glob("EADRL_1/events.out.tfevents.*"))


def test_vec_normalize_stores_raw_classic_states() -> None:
    env = VecNormalize(DummyVecEnv([PartitionedEnv]), norm_reward=False)
    model = tiny_eadrl(env, max_function_learning_steps=10_000)
    model.learn(120)
    assert model.classifier is not None
    stored = model.pool.classic.column("observation")
    np.testing.assert_array_equal(
        stored, model.classifier.classic_states(model.pool.classic.column("state_id"), stored * np.nan)
    )
    assert np.abs(stored).max() <= 1.0  # the env's own coordinates, not normalised ones


def test_seeded_runs_are_identical() -> None:
    runs = [tiny_eadrl(PartitionedEnv(), seed=3, max_function_learning_steps=80).learn(150) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].pool.classic.column("reward"), runs[1].pool.classic.column("reward"))
    for a, b in zip(runs[0].policy.parameters(), runs[1].policy.parameters(), strict=True):
        assert th.equal(a, b)


def test_predict_before_any_observation_gives_classic_actions() -> None:
    model = tiny_eadrl(PartitionedEnv(), state_partition="learned")
    action, _ = model.predict(np.zeros(3, dtype=np.float32), deterministic=True)
    assert action.shape == (1,) and np.isin(action, GRID).all()


def test_pendulum_tiny_run() -> None:
    model = EADRL("MlpPolicy", "Pendulum-v1", **TINY, max_function_learning_steps=200)
    model.learn(300)
    assert model.classifier is not None and not model.classifier.declared
    assert model.stage == 2 and 1 < model.classifier.n_classic_states <= 512
    assert model.pool.n_classic_entries <= model.classifier.n_classic_states * 5
    assert model.pool.compression_ratio > 1.0 and model.pool.size() == 100


def test_drl_baseline_is_td3_with_the_same_networks_and_gaussian_noise() -> None:
    drl = DRL("MlpPolicy", PartitionedEnv(), **{k: v for k, v in TINY.items() if k != "min_function_learning_steps"})
    eadrl = tiny_eadrl(PartitionedEnv())
    assert type(drl.policy) is type(eadrl.policy)
    assert [p.shape for p in drl.policy.parameters()] == [p.shape for p in eadrl.policy.parameters()]
    assert repr(drl.action_noise) == repr(eadrl.action_noise) == "NormalActionNoise(mu=[0.], sigma=[0.1])"
    drl.learn(40)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"state_partition": "grid"}, "state_partition must be one of"),
        (
            {"min_function_learning_steps": 500, "max_function_learning_steps": 100},
            r"must not exceed max_function_learning_steps \(100\)",
        ),
        ({"min_function_learning_steps": -1}, "min_function_learning_steps must be an int of at least 0"),
        ({"switch_window_steps": 0}, "switch_window_steps must be an int of at least 1"),
        ({"classic_mix_fraction": 1.5}, r"classic_mix_fraction must be a finite number in \[0.0, 1.0\], got 1.5"),
        ({"function_learning_noise_std": -0.1}, "function_learning_noise_std must be a finite number"),
        ({"critic_loss_tolerance": float("nan")}, "critic_loss_tolerance must be a finite number"),
        ({"exploration_noise_std": -1.0}, "exploration_noise_std must be a finite number"),
        ({"n_steps": 3}, "n_steps must be 1"),
        ({"replay_buffer_class": None}, "needs a ClassicBehaviourReplayBuffer"),
        ({"n_action_bins": 1}, "n_action_bins must be at least 2"),
        ({"state_radius": -1.0}, "state_radius must be a positive"),
        ({"max_classic_states": 0}, "max_classic_states must be an int of at least 1"),
    ],
)
def test_bad_arguments_give_clear_errors(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        tiny_eadrl(PartitionedEnv(), **kwargs)


def test_declared_partition_required_but_missing() -> None:
    with pytest.raises(ValueError, match="state_partition='declared' but the env declares no behaviour_partition"):
        tiny_eadrl("Pendulum-v1", state_partition="declared")
    with pytest.raises(ValueError, match="needs a flat Box observation space"):
        tiny_eadrl(_ImageEnv())


class _ImageEnv(gym.Env[np.ndarray, np.ndarray]):
    observation_space = gym.spaces.Box(0, 255, shape=(8, 8, 1), dtype=np.uint8)
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
