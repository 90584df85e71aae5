"""Classic-behaviour pool: de-duplicated table, entry update rule, inactive slots, batch mixing."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer

OBS = spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float32)
ACT = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def pool(n_envs: int = 1, **kwargs: float) -> ClassicBehaviourReplayBuffer:
    return ClassicBehaviourReplayBuffer(100, OBS, ACT, device="cpu", n_envs=n_envs, **kwargs)  # type: ignore[arg-type]


def add(
    buffer: ClassicBehaviourReplayBuffer,
    s: list[int],
    a: list[int],
    r: list[float],
    s2: list[int],
    done: list[bool],
    infos: list[dict] | None = None,
) -> int:
    n = len(s)
    return buffer.add_classic(
        state_ids=np.array(s),
        action_ids=np.array(a),
        obs=np.array([[x, 0.0] for x in s], dtype=np.float32),
        action=np.array([[0.5 * x] for x in a], dtype=np.float32),
        reward=np.array(r, dtype=np.float32),
        next_state_ids=np.array(s2),
        next_obs=np.array([[x, 0.0] for x in s2], dtype=np.float32),
        done=np.array(done, dtype=np.float32),
        infos=infos if infos is not None else [{} for _ in range(n)],
    )


def test_is_an_active_transition_buffer() -> None:
    assert issubclass(ClassicBehaviourReplayBuffer, ActiveTransitionReplayBuffer)


def test_a_pair_visited_again_updates_its_entry() -> None:
    buffer = pool()
    assert add(buffer, [3], [1], [1.0], [4], [False]) == 1
    assert add(buffer, [3], [1], [2.0], [5], [False]) == 0
    assert add(buffer, [3], [1], [6.0], [6], [True], [{"TimeLimit.truncated": True}]) == 0
    assert buffer.n_classic_entries == 1 and buffer.classic_raw_transitions == 3 and buffer.compression_ratio == 3.0
    table = buffer.classic
    assert table.column("reward")[0] == pytest.approx(3.0)  # running mean of 1, 2, 6
    assert table.column("count")[0] == 3
    assert table.column("next_state_id")[0] == 6 and table.column("next_observation")[0, 0] == 6.0  # latest visit
    assert table.column("done")[0] == 1.0 and table.column("timeout")[0] == 1.0  # latest, with its successor
    samples = buffer.sample(4)
    assert samples.dones.sum() == 0.0  # a time-limit end is not terminal
    np.testing.assert_allclose(samples.rewards.numpy(), 3.0)


def test_distinct_pairs_get_distinct_entries_and_duplicates_in_one_step_fold() -> None:
    buffer = pool(n_envs=3)
    assert add(buffer, [1, 1, 2], [0, 0, 0], [1.0, 3.0, 5.0], [1, 2, 2], [False] * 3) == 2
    assert add(buffer, [1, 1, 2], [1, 0, 0], [0.0, 2.0, 5.0], [1, 1, 1], [False] * 3) == 1
    assert buffer.n_classic_entries == 3 and buffer.classic_raw_transitions == 6
    rows = buffer.classic.lookup([(1, 0), (2, 0), (1, 1)])
    np.testing.assert_allclose(buffer.classic.column("reward")[rows], [2.0, 5.0, 0.0])
    np.testing.assert_array_equal(buffer.classic.column("count")[rows], [3, 2, 1])


def test_inactive_slots_are_skipped() -> None:
    buffer = pool(n_envs=2)
    assert add(buffer, [1, 2], [0, 0], [1.0, 9.0], [1, 2], [False, False], [{"active": True}, {"active": False}]) == 1
    assert buffer.n_classic_entries == 1 and buffer.classic_raw_transitions == 1
    assert add(buffer, [1, 2], [0, 0], [1.0, 9.0], [1, 2], [False, False], [{"active": False}, {"active": False}]) == 0


def test_batches_mix_the_table_and_the_ring() -> None:
    buffer = pool(classic_fraction=0.25)
    with pytest.raises(ValueError, match="both empty"):
        buffer.sample(8)
    add(buffer, [7], [0], [1.0], [7], [False])  # table: observation x = 7
    assert (buffer.sample(8).observations[:, 0] == 7.0).all()  # empty ring: all from the table
    for _ in range(5):  # ring: observation x = -3
        buffer.add(
            np.array([[-3.0, 0.0]]), np.array([[-3.0, 0.0]]), np.array([[0.0]]), np.array([0.0]), np.array([False]), [{}]
        )
    samples = buffer.sample(8)
    assert samples.observations[:2, 0].tolist() == [7.0, 7.0] and (samples.observations[2:, 0] == -3.0).all()
    buffer.classic_fraction = 0.0
    assert (buffer.sample(8).observations[:, 0] == -3.0).all()
    buffer.classic_fraction = 1.0
    assert (buffer.sample(8).observations[:, 0] == 7.0).all()
    with pytest.raises(ValueError, match=r"classic_fraction must be in \[0, 1\], got 1.5"):
        buffer.classic_fraction = 1.5


def test_reset_empties_the_table() -> None:
    buffer = pool()
    add(buffer, [1], [0], [1.0], [1], [False])
    buffer.reset()
    assert buffer.n_classic_entries == 0 and buffer.classic_raw_transitions == 0 and buffer.compression_ratio == 0.0


def test_rejects_non_flat_observations() -> None:
    with pytest.raises(ValueError, match="flat Box observation space"):
        ClassicBehaviourReplayBuffer(10, spaces.Box(0, 1, (2, 2)), ACT, device="cpu")
