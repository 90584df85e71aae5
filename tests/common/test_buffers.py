"""ActiveTransitionReplayBuffer: active-only uniform sampling, ReplayBuffer equivalence, SB3 internals pinned, TD3 run."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import TD3
from stable_baselines3.common.buffers import BaseBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.envs.common.vec_env import SharedPolicyVecEnv
from tests.envs.common.test_vec_env import ToyLineParallelEnv

OBS_SPACE = spaces.Box(-1e3, 1e3, shape=(2,), dtype=np.float32)
ACT_SPACE = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def params(func: Any) -> list[str]:
    return list(inspect.signature(func).parameters)


def test_sb3_internals_relied_on_are_unchanged() -> None:
    assert params(ReplayBuffer.__init__) == [
        "self",
        "buffer_size",
        "observation_space",
        "action_space",
        "device",
        "n_envs",
        "optimize_memory_usage",
        "handle_timeout_termination",
    ]
    assert params(ReplayBuffer.add) == ["self", "obs", "next_obs", "action", "reward", "done", "infos"]
    assert params(ReplayBuffer.sample) == ["self", "batch_size", "env"]
    assert params(BaseBuffer.sample) == ["self", "batch_size", "env"]
    assert params(ReplayBuffer._get_samples) == ["self", "batch_inds", "env"]
    # OffPolicyAlgorithm._store_transition, which calls ``add``, is pinned in tests/algorithms/test_sb3_contract.py.
    # The first five are what _get_samples fills; ``discounts`` (n-step buffers only) stays None as in ReplayBuffer.
    assert ReplayBufferSamples._fields == ("observations", "actions", "next_observations", "dones", "rewards", "discounts")
    assert ReplayBufferSamples._field_defaults == {"discounts": None}
    buffer = ReplayBuffer(12, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=3)
    assert (buffer.buffer_size, buffer.n_envs, buffer.pos, buffer.full) == (4, 3, 0, False)  # rows per env
    for name, shape in [("observations", (4, 3, 2)), ("next_observations", (4, 3, 2)), ("actions", (4, 3, 1))]:
        assert getattr(buffer, name).shape == shape
    for name in ["rewards", "dones", "timeouts"]:
        assert getattr(buffer, name).shape == (4, 3)
    assert buffer.optimize_memory_usage is False and buffer.handle_timeout_termination is True


def fill(buffers: list[ReplayBuffer], n_rows: int, active: np.ndarray | None = None) -> None:
    """Add the same ``n_rows`` rows to every buffer; reward = 10 * row + env identifies the stored pair."""
    n_envs = buffers[0].n_envs
    rng = np.random.default_rng(3)
    for row in range(n_rows):
        obs = rng.normal(size=(n_envs, 2)).astype(np.float32)
        next_obs = rng.normal(size=(n_envs, 2)).astype(np.float32)
        action = rng.uniform(-1, 1, size=(n_envs, 1)).astype(np.float32)
        reward = (10.0 * row + np.arange(n_envs)).astype(np.float32)
        done = rng.random(n_envs) < 0.3
        infos: list[dict[str, Any]] = [{"TimeLimit.truncated": bool(t)} for t in rng.random(n_envs) < 0.3]
        if active is not None:
            for env_idx, info in enumerate(infos):
                info["active"] = bool(active[row, env_idx])
        for buffer in buffers:
            buffer.add(obs, next_obs, action, reward, done, infos)


@pytest.mark.parametrize("optimize_memory_usage", [False, True])
@pytest.mark.parametrize("n_rows", [7, 23])  # partly filled, and wrapped around (buffer of 10 rows)
def test_without_active_infos_it_samples_exactly_like_replay_buffer(optimize_memory_usage: bool, n_rows: int) -> None:
    kwargs: dict[str, Any] = dict(
        device="cpu",
        n_envs=3,
        optimize_memory_usage=optimize_memory_usage,
        handle_timeout_termination=not optimize_memory_usage,
    )
    reference = ReplayBuffer(30, OBS_SPACE, ACT_SPACE, **kwargs)
    buffer = ActiveTransitionReplayBuffer(30, OBS_SPACE, ACT_SPACE, **kwargs)
    fill([reference, buffer], n_rows)
    assert buffer.valid_mask[: buffer.size()].all()
    for seed in range(3):
        np.random.seed(seed)
        expected = reference.sample(64)
        np.random.seed(seed)
        got = buffer.sample(64)
        assert got.discounts is None and expected.discounts is None
        for field in ReplayBufferSamples._fields[:5]:
            assert th.equal(getattr(got, field), getattr(expected, field)), field


def pair_counts(buffer: ActiveTransitionReplayBuffer, n_samples: int) -> dict[tuple[int, int], int]:
    rewards = buffer.sample(n_samples).rewards.numpy().ravel().astype(int)
    rows, envs = np.divmod(rewards, 10)
    pairs, counts = np.unique(np.stack([rows, envs], axis=1), axis=0, return_counts=True)
    return {(int(r), int(e)): int(c) for (r, e), c in zip(pairs, counts, strict=True)}


def test_samples_only_active_pairs_uniformly_over_transitions() -> None:
    buffer = ActiveTransitionReplayBuffer(20, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=2)
    active = np.ones((10, 2), dtype=bool)
    active[5:, 1] = False  # env 1 idle in rows 5..9: 15 valid transitions
    fill([buffer], 10, active)
    np.testing.assert_array_equal(buffer.valid_mask, active)
    np.random.seed(0)
    counts = pair_counts(buffer, 30_000)
    assert set(counts) == {(int(r), int(e)) for r, e in np.argwhere(active)}
    # Uniform over the 15 transitions (2000 each, std ~43), not over positions (which gives rows 5..9 of env 0 3000).
    assert all(abs(c - 2000) < 200 for c in counts.values()), counts


def test_mostly_inactive_buffer_falls_back_to_the_valid_pairs() -> None:
    buffer = ActiveTransitionReplayBuffer(
        300, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=3, optimize_memory_usage=True, handle_timeout_termination=False
    )
    active = np.zeros((100, 3), dtype=bool)
    active[40, 2] = active[99, 0] = True  # row 99 is at pos - 1: its next obs is row 0, still valid
    fill([buffer], 100, active)
    assert buffer.full and buffer.pos == 0
    np.random.seed(1)
    counts = pair_counts(buffer, 4000)
    assert set(counts) == {(40, 2), (99, 0)} and abs(counts[(40, 2)] - 2000) < 200


def test_optimize_memory_usage_never_samples_the_overwritten_row() -> None:
    buffer = ActiveTransitionReplayBuffer(
        10, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=1, optimize_memory_usage=True, handle_timeout_termination=False
    )
    active = np.zeros((13, 1), dtype=bool)
    active[3, 0] = active[11, 0] = True  # stored at row 3 (overwritten) and row 1
    fill([buffer], 13, active)
    assert buffer.pos == 3 and buffer.valid_mask[3, 0]
    buffer.valid_mask[2, 0] = True  # row 2 = 12th add, pos - 1: valid
    np.random.seed(2)
    assert set(pair_counts(buffer, 500)) == {(11, 0), (12, 0)}  # reward rows are the add index, not the buffer row


def test_no_valid_transition_and_bad_infos_raise() -> None:
    buffer = ActiveTransitionReplayBuffer(10, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=2)
    with pytest.raises(ValueError, match="empty"):
        buffer.sample(4)
    fill([buffer], 3, np.zeros((3, 2), dtype=bool))
    with pytest.raises(ValueError, match="no active transition"):
        buffer.sample(4)
    with pytest.raises(ValueError, match="expected 2 infos"):
        buffer.add(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 1)), np.zeros(2), np.zeros(2), [{}])


def test_get_samples_without_env_indices_picks_a_valid_env_of_each_position() -> None:
    buffer = ActiveTransitionReplayBuffer(30, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=3)
    active = np.array([[False, True, False], [True, False, True], [False, False, False]])
    fill([buffer], 3, active)
    np.random.seed(0)
    rewards = buffer._get_samples(np.array([0, 1] * 200)).rewards.numpy().ravel()
    assert set(rewards[0::2]) == {1.0} and set(rewards[1::2]) == {10.0, 12.0}
    with pytest.raises(ValueError, match=r"positions \[2\]"):
        buffer._get_samples(np.array([0, 2]))


def test_timeouts_are_not_terminal_when_handled() -> None:
    buffer = ActiveTransitionReplayBuffer(4, OBS_SPACE, ACT_SPACE, device="cpu", n_envs=2)
    infos = [{"active": True, "TimeLimit.truncated": True}, {"active": True, "TimeLimit.truncated": False}]
    buffer.add(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 1)), np.array([0.5, 1.5]), np.array([True, True]), infos)
    samples = buffer.sample(50)
    truncated = samples.rewards.numpy().ravel() == 0.5
    assert truncated.any() and not truncated.all()
    np.testing.assert_array_equal(samples.dones.numpy().ravel(), np.where(truncated, 0.0, 1.0))


class RecordingBuffer(ActiveTransitionReplayBuffer):
    """Keeps every (position, env) pair it was asked to gather."""

    gathered: list[tuple[np.ndarray, np.ndarray]]

    def _get_samples(
        self, batch_inds: np.ndarray, env: Any = None, env_indices: np.ndarray | None = None
    ) -> ReplayBufferSamples:
        assert env_indices is not None
        self.__dict__.setdefault("gathered", []).append((batch_inds.copy(), env_indices.copy()))
        samples = super()._get_samples(batch_inds, env=env, env_indices=env_indices)
        # Real toy rewards are never 0; the VecEnv writes 0 only into inactive slots.
        assert not th.any(samples.rewards == 0.0)
        return samples


def test_td3_learns_on_all_agents_from_active_transitions_only(tmp_path: Path) -> None:
    vec_env = SharedPolicyVecEnv(ToyLineParallelEnv(max_steps=6))
    model = TD3(
        "MlpPolicy",
        vec_env,
        replay_buffer_class=RecordingBuffer,
        learning_starts=60,
        batch_size=32,
        policy_kwargs={"net_arch": [16, 16]},
        device="cpu",
        seed=0,
    )
    model.learn(total_timesteps=900)  # 300 steps of the 3 slots
    buffer = model.replay_buffer
    assert isinstance(buffer, RecordingBuffer)
    assert buffer.pos == 300 and buffer.gathered
    rows = slice(0, buffer.pos)
    inactive = ~buffer.valid_mask[rows]
    assert inactive[:, 0].sum() > 50 and not inactive[:, 2].any()  # a0 idles each episode, a2 always runs to the end
    np.testing.assert_array_equal(buffer.rewards[rows][inactive], 0.0)
    for batch_inds, env_indices in buffer.gathered:
        assert buffer.valid_mask[batch_inds, env_indices].all()
    timeouts = buffer.timeouts[rows].astype(bool)
    assert timeouts[:, 2].any() and not timeouts[:, :2].any() and buffer.dones[rows][timeouts].all()
    assert model._episode_num == 3 * 50  # every episode lasts 6 steps (a2 truncated): 50 episodes of 3 agents
    assert (
        model.ep_info_buffer is not None and len(model.ep_info_buffer) == 100
    )  # SB3's stats window, fed from infos[i]["episode"]
    assert all(set(info) == {"r", "l", "t"} and 1 <= info["l"] <= 6 for info in model.ep_info_buffer)

    path = tmp_path / "replay_buffer.pkl"
    model.save_replay_buffer(path)
    fresh_env = SharedPolicyVecEnv(ToyLineParallelEnv(max_steps=6))
    fresh = TD3("MlpPolicy", fresh_env, replay_buffer_class=ActiveTransitionReplayBuffer, learning_starts=0, device="cpu")
    fresh.load_replay_buffer(path)
    loaded = fresh.replay_buffer
    assert isinstance(loaded, RecordingBuffer)  # pickled with its class and its mask
    np.testing.assert_array_equal(loaded.valid_mask, buffer.valid_mask)
    assert (loaded.pos, loaded.full) == (buffer.pos, buffer.full)
    n_batches = len(buffer.gathered)
    fresh.learn(total_timesteps=30)  # trains on the loaded buffer (a RecordingBuffer: it checks its samples)
    assert len(loaded.gathered) > n_batches
