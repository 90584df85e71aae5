"""EADRL: stage 1 acts on classic behaviours and keeps every transition, the elastic switch and hand-off,
save/load, continuation, VecEnvs."""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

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
from eadrl.evaluation.callback import DeploymentGateCallback, evaluate_episodes
from tests.algorithms.envs import ActionRecorder, ManoeuvreBanditEnv, ManoeuvringEnv, PartitionedEnv, RiskCountEnv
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


def test_stage_one_executes_classic_actions_and_keeps_every_raw_transition() -> None:
    recorder = ActionRecorder(PartitionedEnv())
    model = tiny_eadrl(recorder, state_partition="declared", max_function_learning_steps=10_000)
    model.learn(300)
    assert model.stage == 1 and model.classifier is not None and model.classifier.declared
    classifier, pool = model.classifier, model.pool
    executed = np.array([a for _, a in recorder.records])
    assert len(executed) == 300 and np.isin(executed, GRID).all()  # warm-up and policy actions alike
    # every raw transition is in the ring (the earlier pool kept none of them: stage 2 started cold)
    assert pool.size() == 300
    obs = np.array([o for o, _ in recorder.records], dtype=np.float32)
    np.testing.assert_array_equal(pool.observations[:300, 0], obs)
    np.testing.assert_array_equal(pool.actions[:300, 0], executed / 2.0)  # scaled
    # with its sub-space ids: the stored state and next state fall in their ids' sub-spaces
    np.testing.assert_array_equal(classifier.classify_states(pool.observations[:300, 0]), pool.state_ids[:300, 0])
    np.testing.assert_array_equal(classifier.classify_states(pool.next_observations[:300, 0]), pool.next_state_ids[:300, 0])
    np.testing.assert_array_equal(classifier.classify_actions(pool.actions[:300, 0]), pool.action_ids[:300, 0])
    assert pool.pairs.column("count").sum() == 300 and pool.n_classic_entries <= 6 * 5


def _snapped_actor_actions(model: EADRL, inputs: np.ndarray) -> np.ndarray:
    """The classic actions nearest to the actor's actions on ``inputs`` (env units)."""
    assert model.classifier is not None
    with th.no_grad():
        scaled = model.actor(th.as_tensor(inputs)).numpy()
    return model.policy.unscale_action(model.classifier.classic_actions(model.classifier.classify_actions(scaled)))


@pytest.mark.parametrize("acts_on", ["classic_state", "observation"])
def test_stage_one_acts_on_the_classic_state_or_the_observation(acts_on: str) -> None:
    recorder = ActionRecorder(PartitionedEnv())
    model = tiny_eadrl(
        recorder, state_partition="learned", state_radius=0.5, function_learning_noise_std=0.0,
        max_function_learning_steps=10_000, function_learning_acts_on=acts_on,
    )  # fmt: skip
    model.learn(300)
    model.gradient_steps = 0  # the actor stays as it is while the next steps are recorded
    model.learn(100, reset_num_timesteps=False)
    assert model.stage == 1 and model.classifier is not None
    obs = np.array([o for o, _ in recorder.records[300:]], dtype=np.float32)
    executed = np.array([a for _, a in recorder.records[300:]])
    by_input = {
        "observation": _snapped_actor_actions(model, obs),
        "classic_state": _snapped_actor_actions(model, model.classifier.classic_states(model.pool.state_ids[300:400, 0], obs)),
    }
    assert (by_input["observation"] != by_input["classic_state"]).any()  # the two inputs give other actions here
    np.testing.assert_array_equal(executed, by_input[acts_on])
    # predict is what the agent executes (without the noise)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], by_input[acts_on])


def test_stage_one_batches_mix_classic_views_and_raw_rows() -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=10_000, batch_size=64)
    model.learn(200)
    assert model.pool.classic_fraction == 0.5  # the documented stage-1 mix
    batch = model.pool.sample(64)
    assert model.classifier is not None
    classic_states = model.classifier.states.states
    in_classic = [bool((np.abs(classic_states - row).max(axis=1) == 0).any()) for row in batch.observations[:32].numpy()]
    assert all(in_classic)  # the classic part is made of classic states


def test_switch_when_pool_and_critic_loss_settle_is_logged() -> None:
    model = tiny_eadrl(
        PartitionedEnv(),
        state_partition="declared",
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
    # one ring for both stages: nothing explored in stage 1 is thrown away at the switch
    assert model.pool.size() == 1_000
    assert output.rows[-1]["eadrl/classic_share"] == pytest.approx(0.1)


def test_switch_at_max_steps_and_without_function_learning() -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=150)
    model.learn(200)
    assert (model.switch_step, model.switch_reason) == (150, "max_steps")
    recorder = ActionRecorder(PartitionedEnv())
    direct = tiny_eadrl(recorder, max_function_learning_steps=0)
    assert (direct.stage, direct.switch_step, direct.switch_reason) == (2, 0, "no_function_learning")
    direct.learn(60)
    executed = np.array([a for _, a in recorder.records])
    assert not np.isin(executed, GRID).all() and direct.pool.size() == 60
    assert direct.pool.n_classic_entries > 0  # stage-2 transitions are classified too (the classic share)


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
    assert loaded.pool.pairs.row_of == model.pool.pairs.row_of and loaded.pool.size() == model.pool.size()
    np.testing.assert_array_equal(loaded.pool.state_ids, model.pool.state_ids)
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
    loaded.learn(200, reset_num_timesteps=False)
    assert loaded.num_timesteps == 400 and (loaded.switch_step, loaded.switch_reason) == (300, "max_steps")
    assert loaded.pool.size() == 400
    loaded.learn(50)  # a fresh step count does not bring stage 1 back
    assert loaded.stage == 2 and loaded.num_timesteps == 50


def test_vec_env_with_two_envs() -> None:
    env = make_vec_env(PartitionedEnv, n_envs=2, seed=0)
    model = tiny_eadrl(env, max_function_learning_steps=121, switch_window_steps=10_000)
    model.learn(200)
    assert model.switch_step == 122  # num_timesteps moves by 2; the first count >= 121
    assert model.pool.size() * 2 == 200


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
    assert model.pool.pairs.column("count").sum() == model.pool.valid_mask.sum() == counter.active


def test_eval_callback_and_tensorboard_across_the_switch(tmp_path: Path) -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=100, tensorboard_log=str(tmp_path / "tb"))
    eval_callback = EvalCallback(Monitor(PartitionedEnv()), eval_freq=60, n_eval_episodes=2, log_path=str(tmp_path / "eval"))
    model.learn(200, callback=eval_callback)
    evaluations = np.load(tmp_path / "eval" / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [60, 120, 180]
    assert any((tmp_path / "tb").glob("EADRL_1/events.out.tfevents.*"))


def test_vec_normalize_classifies_raw_observations() -> None:
    env = VecNormalize(DummyVecEnv([PartitionedEnv]), norm_reward=False)
    model = tiny_eadrl(env, state_partition="declared", max_function_learning_steps=10_000)
    model.learn(120)
    assert model.classifier is not None
    states = model.classifier.states.states
    assert np.abs(states).max() <= 1.0 and np.abs(states).max() > 0.5  # the env's own coordinates, not normalised ones
    np.testing.assert_array_equal(
        model.classifier.classify_states(model.pool.observations[:120, 0]), model.pool.state_ids[:120, 0]
    )


def test_stage_one_model_loaded_without_its_vec_normalize_acts_the_same(tmp_path: Path) -> None:
    env = VecNormalize(DummyVecEnv([PartitionedEnv]), norm_reward=False)
    model = tiny_eadrl(env, max_function_learning_steps=10_000)
    model.learn(150)
    assert model.stage == 1
    raw = np.random.default_rng(1).uniform(-1, 1, size=(32, 3)).astype(np.float32)
    normalised = env.normalize_obs(raw)  # what a deployment feeds after its own saved VecNormalize
    before, _ = model.predict(normalised, deterministic=True)
    model.save(tmp_path / "model")
    bare = EADRL.load(tmp_path / "model", device="cpu")
    np.testing.assert_array_equal(bare.predict(normalised, deterministic=True)[0], before)


def test_seeded_runs_are_identical() -> None:
    runs = [tiny_eadrl(PartitionedEnv(), seed=3, max_function_learning_steps=80).learn(150) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].pool.rewards, runs[1].pool.rewards)
    np.testing.assert_array_equal(runs[0].pool.state_ids, runs[1].pool.state_ids)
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
    assert model.pool.compression_ratio > 1.0 and model.pool.size() == 300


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
        ({"classic_actions": "lattice"}, "classic_actions must be one of"),
        ({"function_learning_share": 1.2}, r"function_learning_share must be a finite number in \[0.0, 1.0\]"),
        ({"function_learning_classic_fraction": -0.5}, "function_learning_classic_fraction must be a finite number"),
        ({"handoff_steps": -1}, "handoff_steps must be an int of at least 0"),
        ({"actor_release_steps": -5}, "actor_release_steps must be an int of at least 0"),
        ({"final_regression_weight": 1.0}, "final_regression_weight must be below 1"),
        ({"final_regression_weight": -0.1}, r"final_regression_weight must be a finite number in \[0.0, 1.0\]"),
        (
            {"final_regression_weight": 0.3, "function_learning_update": "td3"},
            "final_regression_weight needs function_learning_update='classic'",
        ),
        ({"function_learning_update": "sarsa"}, "function_learning_update must be one of"),
        ({"function_learning_acts_on": "leader"}, "function_learning_acts_on must be one of"),
        ({"regression_target_state": "cell"}, "regression_target_state must be one of"),
        (
            {"regression_target_state": "classic_state", "function_learning_update": "td3"},
            "regression_target_state='classic_state' needs function_learning_update='classic'",
        ),
        ({"max_function_learning_steps": 2.5}, "max_function_learning_steps must be an int"),
        ({"max_classic_states": 0}, "max_classic_states must be an int of at least 1"),
        ({"critic_arbitration": "yes"}, "critic_arbitration must be True or False"),
        ({"deployment_gate_episodes": -1}, "deployment_gate_episodes must be an int of at least 0"),
        ({"deployment_gate_episodes": 2.5}, "deployment_gate_episodes must be an int of at least 0"),
        ({"deployment_gate_episodes": True}, "deployment_gate_episodes must be an int of at least 0"),
        ({"deployment_gate_validation": 1}, "deployment_gate_validation must be True or False"),
        ({"deployment_gate_validation": True}, "deployment_gate_validation needs deployment_gate_episodes > 0"),
    ],
)
def test_bad_arguments_give_clear_errors(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        tiny_eadrl(PartitionedEnv(), **kwargs)


def test_declared_partition_required_but_missing() -> None:
    with pytest.raises(ValueError, match="state_partition='declared' but the env declares no behaviour_partition"):
        tiny_eadrl("Pendulum-v1", state_partition="declared")
    with pytest.raises(ValueError, match="classic_actions='declared' but the env declares no classic_manoeuvres"):
        tiny_eadrl(PartitionedEnv(), classic_actions="declared")
    with pytest.raises(ValueError, match="needs a flat Box observation space"):
        tiny_eadrl(_ImageEnv())


class _ImageEnv(gym.Env[np.ndarray, np.ndarray]):
    observation_space = gym.spaces.Box(0, 255, shape=(8, 8, 1), dtype=np.uint8)
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def test_a_second_learn_restarting_the_count_switches_where_a_fresh_run_does() -> None:
    # The switch windows used to be reset before SB3 reset its step count, so they stayed anchored at the old count.
    settings: dict[str, Any] = {"max_function_learning_steps": 10_000, "pool_growth_tolerance": 1e9}
    fresh = tiny_eadrl(PartitionedEnv(), switch_window_steps=200, critic_loss_tolerance=1e9, **settings)
    fresh.learn(450)
    assert fresh.switch_step == 400  # the second window is the first with a loss change to compare
    again = tiny_eadrl(PartitionedEnv(), switch_window_steps=10_000, critic_loss_tolerance=1e9, **settings)
    again.learn(300)
    assert again.stage == 1
    again.switch_window_steps = 200
    again.learn(450)  # reset_num_timesteps=True: windows close at 200 and 400 as in a fresh run
    assert again.switch_step == 400


def test_default_stage_one_cap_is_a_share_of_the_budget() -> None:
    # The cap used to be 20,000 steps whatever the budget: a default run of 20k steps or fewer never left stage 1.
    model = tiny_eadrl(PartitionedEnv(), switch_window_steps=10_000, min_function_learning_steps=2_000)
    model.learn(400)
    assert (model.switch_step, model.switch_reason) == (100, "max_steps")  # a quarter of 400
    longer = tiny_eadrl(PartitionedEnv(), switch_window_steps=10_000, function_learning_share=0.5)
    longer.learn(300)
    assert longer.switch_step == 150


def test_declared_manoeuvres_are_the_classic_actions() -> None:
    recorder = ActionRecorder(ManoeuvringEnv())
    model = tiny_eadrl(recorder, max_function_learning_steps=10_000)
    model.learn(150)
    assert model.classifier is not None and model.classifier.declared_actions
    executed = np.array([a for _, a in recorder.records])
    assert np.isclose(executed, np.array([-1.5, 0.0, 0.6])).any(axis=1).all() and len(np.unique(executed)) > 1
    grid = ActionRecorder(ManoeuvringEnv())
    tiny_eadrl(grid, classic_actions="grid", max_function_learning_steps=10_000).learn(150)
    assert np.isin(np.array([a for _, a in grid.records]), GRID).all()


def test_gradual_handoff_hands_the_actions_over_to_td3() -> None:
    recorder = ActionRecorder(PartitionedEnv())
    model = tiny_eadrl(recorder, max_function_learning_steps=100, handoff_steps=400)
    output = capture_logs(model)
    model.learn(700, log_interval=1)
    executed = np.array([a for _, a in recorder.records])
    on_grid = np.isin(executed, GRID)
    assert on_grid[:100].all()  # stage 1
    early, late = on_grid[100:200].mean(), on_grid[400:500].mean()
    assert early > 0.6 and late < 0.4 and on_grid[520:].mean() < 0.1  # probability 1 - t/400 after the switch
    shares = [row["eadrl/classic_share"] for row in output.rows]
    assert shares[0] == 0.5 and shares[-1] == pytest.approx(0.1) and any(0.1 < x < 0.5 for x in shares)


def record_target_actions(model: EADRL) -> list[np.ndarray]:
    """The (scaled) actions the target critic is evaluated at, one array per update."""
    actions: list[np.ndarray] = []
    model.critic_target.register_forward_pre_hook(lambda _, args: actions.append(args[1].numpy().ravel()))
    return actions


@pytest.mark.parametrize(("update", "on_classic"), [("classic", True), ("td3", False)])
def test_stage_one_bootstraps_on_classic_actions_only(update: str, on_classic: bool) -> None:
    points = np.array([-1.5, 0.0, 0.6]) / 2.0  # ManoeuvringEnv's manoeuvres in the scaled box [-1, 1]
    model = tiny_eadrl(ManoeuvringEnv(), max_function_learning_steps=10_000, function_learning_update=update)
    bootstrapped = record_target_actions(model)
    model.learn(200)
    actions = np.concatenate(bootstrapped)
    assert len(actions) == (200 - 20) * 16  # one target batch per update after learning_starts
    assert np.isclose(actions[:, None], points[None, :], atol=1e-6).any(axis=1).all() == on_classic


def test_stage_one_actor_learns_the_best_classic_action() -> None:
    """Where the best manoeuvre (0) is not the best continuous action (0.3), stage 1's actor learns the manoeuvre
    (TD3's update leaves it at 0.09 with this seed)."""
    model = tiny_eadrl(ManoeuvreBanditEnv(), max_function_learning_steps=10_000)
    model.learn(600)
    assert float(model.actor(th.zeros(1, 1)).item()) == pytest.approx(0.0, abs=0.02)
    assert model.predict(np.zeros(1, dtype=np.float32), deterministic=True)[0][0] == pytest.approx(0.0)


@pytest.mark.parametrize("target_state", ["observation", "classic_state"])
def test_the_regression_targets_are_taken_at_the_rows_observation_or_classic_state(target_state: str) -> None:
    model = tiny_eadrl(
        PartitionedEnv(), state_partition="learned", state_radius=0.5, max_function_learning_steps=10_000,
        regression_target_state=target_state,
    )  # fmt: skip
    model.learn(200)
    assert model.classifier is not None
    asked: list[th.Tensor] = []
    q1_forward = model.critic.q1_forward

    def spy(obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        if len(obs) == model.batch_size * model.classifier.n_classic_actions:  # the best-manoeuvre query
            asked.append(obs.clone())
        return q1_forward(obs, actions)

    model.critic.q1_forward = spy  # type: ignore[method-assign]
    model.learn(20, reset_num_timesteps=False)
    assert asked
    states, table = th.cat(asked), th.as_tensor(model.classifier.states.states)  # leaders only ever join
    is_classic_state = (states[:, None, :] == table[None, :, :]).all(dim=2).any(dim=1).all().item()
    assert is_classic_state == (target_state == "classic_state")


@pytest.mark.parametrize(("switch", "release_steps"), [(200, 400), (300, None)])  # None: as long as stage 1
def test_actor_release_blends_the_actor_loss_from_the_classic_regression_to_td3(
    switch: int, release_steps: int | None
) -> None:
    """Rewards +1 (Q > 0): the regression loss is >= 0, the normalised TD3 term -Q/mean|Q| is -1, TD3's -Q < -1.
    After the switch the critic bootstraps on unsnapped actions."""
    model = tiny_eadrl(RiskCountEnv(), max_function_learning_steps=switch, actor_release_steps=release_steps, policy_delay=1)
    bootstrapped = record_target_actions(model)
    output = capture_logs(model)
    model.learn(900, log_interval=1)
    grid = np.linspace(-1.0, 1.0, 5)
    after_switch = np.concatenate(bootstrapped[switch - 20 :])
    assert not np.isclose(after_switch[:, None], grid[None, :], atol=1e-6).any(axis=1).all()
    steps = release_steps or switch
    losses = [(row["time/total_timesteps"], row["train/actor_loss"]) for row in output.rows if "train/actor_loss" in row]
    stage_one = [loss for step, loss in losses if step <= switch]
    release = [(step, loss) for step, loss in losses if switch + 10 <= step <= switch + steps]
    after = [loss for step, loss in losses if step > switch + steps + 10]
    assert stage_one and min(stage_one) >= 0.0
    for step, loss in release:  # (1 - p) * regression - p * mean(Q) / mean|Q| >= -p, p = (step - switch) / steps
        assert loss >= -(step - switch) / steps - 1e-6, (step, loss)
    assert max(loss for step, loss in release if step >= switch + steps - 20) < -0.8  # p near 1: the TD3 term's -1
    assert after and max(after) < -1.0


def test_final_regression_weight_keeps_the_regression_after_the_release() -> None:
    """Rewards +1 (Q > 0): with w = 0.5 the loss after the release is 0.5 * regression - 0.5 (>= -0.5), where
    TD3's own loss (w = 0, the test above) is below -1."""
    switch, release_steps, weight = 200, 200, 0.5
    model = tiny_eadrl(
        RiskCountEnv(),
        max_function_learning_steps=switch,
        actor_release_steps=release_steps,
        final_regression_weight=weight,
        policy_delay=1,
    )
    output = capture_logs(model)
    model.learn(900, log_interval=1)
    losses = [(row["time/total_timesteps"], row["train/actor_loss"]) for row in output.rows if "train/actor_loss" in row]
    release = [(step, loss) for step, loss in losses if switch + 10 <= step <= switch + release_steps]
    after = [loss for step, loss in losses if step > switch + release_steps + 10]
    for step, loss in release:  # the blend as without the weight until it reaches 1 - w
        assert loss >= -min((step - switch) / release_steps, 1.0 - weight) - 1e-6, (step, loss)
    assert after and min(after) >= -(1.0 - weight) - 1e-6


@pytest.mark.parametrize("arbitration", [False, True])
def test_critic_arbitration_acts_with_the_critics_pick_among_the_actor_and_the_classic_actions(arbitration: bool) -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=100, critic_arbitration=arbitration)
    model.learn(300)
    assert model.stage == 2 and model.classifier is not None
    obs = np.random.default_rng(1).uniform(-1, 1, size=(64, 3)).astype(np.float32)
    actor = model.policy.unscale_action(model.actor(th.as_tensor(obs)).detach().numpy())
    candidates = np.concatenate([actor[:, None, :], np.broadcast_to(GRID[:, None], (64, 5, 1))], axis=1)  # (64, 6, 1)
    scaled = th.as_tensor(model.policy.scale_action(candidates.reshape(-1, 1)), dtype=th.float32)
    with th.no_grad():
        q = th.cat(model.critic(th.as_tensor(obs).repeat_interleave(6, dim=0), scaled), dim=1).min(dim=1)[0]
    best = candidates[np.arange(64), q.view(64, 6).argmax(dim=1).numpy()]
    predicted, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(predicted, best if arbitration else actor, rtol=1e-6, atol=1e-6)
    picks_classic = np.isin(best, GRID).ravel()
    assert 0 < picks_classic.sum() < 64  # the critic picks the actor in some states and a manoeuvre in others
    single, _ = model.predict(obs[0], deterministic=True)
    np.testing.assert_allclose(single, predicted[0], rtol=1e-6, atol=1e-6)


def test_critic_arbitration_picks_the_actions_that_stage_two_executes(tmp_path: Path) -> None:
    recorder = ActionRecorder(PartitionedEnv())
    model = tiny_eadrl(recorder, max_function_learning_steps=100, critic_arbitration=True, exploration_noise_std=0.0)
    model.learn(300)
    model.save(tmp_path / "model")
    loaded = EADRL.load(tmp_path / "model", device="cpu")  # the option is saved with the model
    obs = np.random.default_rng(2).uniform(-1, 1, size=(32, 3)).astype(np.float32)
    assert loaded.critic_arbitration
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    model.gradient_steps = 0  # frozen networks: the executed actions can be compared with predict afterwards
    start = len(recorder.records)
    model.learn(40, reset_num_timesteps=False)
    obs = np.array([o for o, _ in recorder.records[start:]], dtype=np.float32)
    executed = np.array([a for _, a in recorder.records[start:]])
    np.testing.assert_allclose(executed, model.predict(obs, deterministic=True)[0], rtol=1e-6, atol=1e-6)
    assert np.isin(executed, GRID).any()  # some are the critic's manoeuvres


class PredictAtStep(BaseCallback):
    """Keeps ``model.predict(observations)`` at one env step, before the model's own end-of-step work (the switch)."""

    def __init__(self, step: int, observations: np.ndarray) -> None:
        super().__init__()
        self.step, self.observations = step, observations
        self.predicted: np.ndarray | None = None

    def _on_step(self) -> bool:
        if self.num_timesteps == self.step:
            self.predicted = self.model.predict(self.observations, deterministic=True)[0]
        return True


def _episode_ends(returns: list[float]) -> tuple[list[dict[str, Any]], np.ndarray]:
    return [{"episode": {"r": r, "l": 20, "t": 0.0}} for r in returns], np.ones(len(returns), dtype=bool)


def test_deployment_gate_deploys_stage_one_until_stage_two_does_as_well_in_training(tmp_path: Path) -> None:
    obs = np.random.default_rng(3).uniform(-1, 1, size=(32, 3)).astype(np.float32)
    at_switch = PredictAtStep(100, obs)
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=100, deployment_gate_episodes=3)
    model.learn(100, callback=at_switch)  # five 20-step episodes, the last ending at the switch step
    assert model.stage == 2 and not model.gate_open and at_switch.predicted is not None
    stage_one = at_switch.predicted
    assert np.isin(stage_one, GRID).all()  # stage 1's policy: classic actions
    stage_one_returns = [float(e["r"]) for e in model.ep_info_buffer]
    assert model.gate_reference_return == pytest.approx(np.mean(stage_one_returns[-3:]))
    model.learn(40, reset_num_timesteps=False)  # two more episodes end, the window needs three
    assert not model.gate_open
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], stage_one)  # frozen, not the actor
    actor = model.policy.unscale_action(model.actor(th.as_tensor(obs)).detach().numpy())
    assert not np.allclose(actor, stage_one)
    model.save(tmp_path / "model")
    loaded = EADRL.load(tmp_path / "model", device="cpu")
    assert not loaded.gate_open and list(loaded.gate_returns) == list(model.gate_returns)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], stage_one)

    reference = cast(float, model.gate_reference_return)
    model._update_info_buffer(*_episode_ends([reference - 1.0] * 3))  # a full window below stage 1's mean
    assert not model.gate_open
    model._update_info_buffer(*_episode_ends([reference + 5.0] * 3))
    assert model.gate_open
    np.testing.assert_allclose(model.predict(obs, deterministic=True)[0], actor, rtol=1e-6, atol=1e-6)
    model._update_info_buffer(*_episode_ends([reference - 20.0]))  # the window's mean falls below: closed again
    assert not model.gate_open
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], stage_one)


def test_deployment_gate_leaves_the_rollouts_to_stage_two() -> None:
    recorder = ActionRecorder(PartitionedEnv())
    model = tiny_eadrl(recorder, max_function_learning_steps=100, deployment_gate_episodes=3, exploration_noise_std=0.0)
    model.learn(100)
    model.gradient_steps = 0  # frozen networks: the executed actions can be compared with the actor afterwards
    start = len(recorder.records)
    model.learn(30, reset_num_timesteps=False)
    assert not model.gate_open
    obs = np.array([o for o, _ in recorder.records[start:]], dtype=np.float32)
    executed = np.array([a for _, a in recorder.records[start:]])
    actor = model.policy.unscale_action(model.actor(th.as_tensor(obs)).detach().numpy())
    np.testing.assert_allclose(executed, actor, rtol=1e-6, atol=1e-6)
    assert not np.isin(executed, GRID).all()


def test_deployment_gate_is_open_from_the_switch_without_stage_one_episodes() -> None:
    model = tiny_eadrl(PartitionedEnv(), max_function_learning_steps=10, deployment_gate_episodes=3)
    model.learn(15)  # the switch at 10 steps, before the first 20-step episode ends
    assert model.stage == 2 and model.gate_reference_return is None and model.gate_open


def test_deployment_gate_needs_the_episode_returns() -> None:
    model = tiny_eadrl(DummyVecEnv([PartitionedEnv]), deployment_gate_episodes=3)
    with pytest.raises(ValueError, match="wrap the env in stable_baselines3's Monitor"):
        model.learn(30)


def test_deployment_gate_judged_on_validation_episodes_of_both_policies() -> None:
    model = tiny_eadrl(
        PartitionedEnv(), max_function_learning_steps=100, deployment_gate_episodes=2, deployment_gate_validation=True
    )
    gate = DeploymentGateCallback(PartitionedEnv, [3_000_000, 3_000_001], every=50)
    model.learn(160, callback=gate)  # judged at steps 101 (the first in stage 2) and 150
    assert model.stage == 2 and gate._next_step == 200
    model._update_info_buffer(*_episode_ends([1e9] * 2))  # training returns do not move a validation gate
    expected = model.gate_open
    model.gate_open = False
    stage_one = np.mean([row["return"] for row in evaluate_episodes(model, PartitionedEnv(), gate.seeds)])
    model.gate_open = True
    stage_two = np.mean([row["return"] for row in evaluate_episodes(model, PartitionedEnv(), gate.seeds)])
    assert expected == (stage_two >= stage_one)
    assert stage_one != stage_two  # the two policies differ on these episodes
    gate.env = PartitionedEnv()
    assert gate.judge() == expected == model.gate_open  # the same networks: the same judgement


def test_deployment_gate_callback_needs_a_validation_gate() -> None:
    model = tiny_eadrl(PartitionedEnv(), deployment_gate_episodes=2)
    with pytest.raises(ValueError, match="needs an EADRL model with deployment_gate_validation=True"):
        model.learn(10, callback=DeploymentGateCallback(PartitionedEnv, [3_000_000], every=50))
