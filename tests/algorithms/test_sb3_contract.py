"""The SB3 internals EADRL and D2RL-style override or rely on: an SB3 upgrade that changes them fails here."""

from __future__ import annotations

import inspect
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
from stable_baselines3.td3 import policies as td3_policies

from eadrl.algorithms import DRL, EADRL, D2RLStyle


def params(func: Any) -> list[str]:
    return list(inspect.signature(func).parameters)


def test_overridden_hooks_keep_their_signatures() -> None:
    assert params(OffPolicyAlgorithm._sample_action) == ["self", "learning_starts", "action_noise", "n_envs"]
    assert params(OffPolicyAlgorithm._store_transition) == [
        "self",
        "replay_buffer",
        "buffer_action",
        "new_obs",
        "reward",
        "dones",
        "infos",
    ]
    assert params(OffPolicyAlgorithm._on_step) == ["self"]
    assert params(BaseAlgorithm._update_info_buffer) == ["self", "infos", "dones"]  # EADRL's deployment gate
    # EADRL's deployment gate leaves the rollouts ungated because SB3's rollouts act through predict
    assert "self.predict(" in inspect.getsource(OffPolicyAlgorithm._sample_action)
    assert params(OffPolicyAlgorithm._setup_learn) == [
        "self",
        "total_timesteps",
        "callback",
        "reset_num_timesteps",
        "tb_log_name",
        "progress_bar",
    ]
    assert params(BaseAlgorithm.save) == ["self", "path", "exclude", "include"]
    assert params(OffPolicyAlgorithm.dump_logs) == ["self"]
    assert params(OffPolicyAlgorithm.load_replay_buffer) == ["self", "path", "truncate_last_traj"]
    assert params(TD3._setup_model) == ["self"]
    assert params(TD3._excluded_save_params) == ["self"]
    assert params(TD3.train) == ["self", "gradient_steps", "batch_size"]
    assert params(TD3.learn) == [
        "self",
        "total_timesteps",
        "callback",
        "log_interval",
        "tb_log_name",
        "reset_num_timesteps",
        "progress_bar",
    ]
    assert params(BaseAlgorithm.predict) == ["self", "observation", "state", "episode_start", "deterministic"]
    assert params(td3_policies.TD3Policy._predict) == ["self", "observation", "deterministic"]  # the deployed actor
    assert params(td3_policies.TD3Policy.make_actor) == ["self", "features_extractor"]
    # our overrides take the same parameters
    for cls in (EADRL, D2RLStyle):
        for name in ("_sample_action", "_store_transition", "train", "learn", "load_replay_buffer"):
            assert params(getattr(cls, name)) == params(getattr(TD3, name)), (cls.__name__, name)
    assert params(EADRL.predict) == params(BaseAlgorithm.predict)
    assert params(EADRL._update_info_buffer) == params(BaseAlgorithm._update_info_buffer)
    assert params(EADRL._setup_learn) == params(OffPolicyAlgorithm._setup_learn)
    assert params(EADRL.save) == params(BaseAlgorithm.save)
    assert params(EADRL.load) == params(DRL.load) == params(BaseAlgorithm.load)


def test_td3_constructor_takes_every_keyword_drl_passes() -> None:
    td3 = set(params(TD3.__init__))
    own = {"exploration_noise_std", "deployed_actor_tau", "temporal_smoothness", "spatial_smoothness", "smoothness_noise_std"}
    drl = set(params(DRL.__init__)) - own
    assert drl <= td3, drl - td3
    assert "_init_setup_model" in td3


def test_relied_on_data_structures() -> None:
    # D2RL-style passes its per-transition discount through the n-step field (SB3 >= 2.7)
    assert ReplayBufferSamples._fields == ("observations", "actions", "next_observations", "dones", "rewards", "discounts")
    # EADRL reads the critic/actor losses TD3.train records, from the logger's current values
    assert "name_to_value" in vars(Logger(folder=None, output_formats=[]))
    # EADRL copies VecNormalize's observation statistics into a saved model
    vec_normalize = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    assert {"obs_rms", "clip_obs", "epsilon", "norm_obs"} <= set(vars(vec_normalize))


def test_td3_train_records_the_losses_eadrl_reads() -> None:
    model = TD3(
        "MlpPolicy", "Pendulum-v1", learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, device="cpu", seed=0
    )
    model.learn(12)
    model.train(gradient_steps=2, batch_size=8)
    values = model.logger.name_to_value
    assert np.isfinite(values["train/critic_loss"]) and np.isfinite(values["train/actor_loss"])


def test_store_transition_hands_one_add_call_to_the_buffer() -> None:
    """EADRL and D2RL-style pass a stand-in buffer to TD3's _store_transition and rely on exactly this call."""
    calls: list[tuple[Any, ...]] = []

    class Sink:
        def add(self, *args: Any) -> None:
            calls.append(args)

    model = TD3("MlpPolicy", "Pendulum-v1", policy_kwargs={"net_arch": [8]}, device="cpu", seed=0)
    model._setup_learn(10)
    assert model._last_obs is not None
    obs = model._last_obs.copy()
    terminal = np.full((1, 3), 7.0, dtype=np.float32)
    new_obs = np.zeros((1, 3), dtype=np.float32)
    infos = [{"terminal_observation": terminal[0]}]
    model._store_transition(Sink(), np.zeros((1, 1)), new_obs, np.array([1.5]), np.array([True]), infos)  # type: ignore[arg-type]
    [(stored_obs, next_obs, _action, reward, done, stored_infos)] = calls
    np.testing.assert_array_equal(stored_obs, obs)
    np.testing.assert_array_equal(next_obs, terminal)  # terminal observation swapped in
    assert reward.tolist() == [1.5] and done.tolist() == [True] and stored_infos is infos
    assert model._last_obs is new_obs
