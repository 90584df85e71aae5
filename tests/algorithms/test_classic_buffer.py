"""Classic-behaviour pool: every visit kept, de-duplication by sampling weights, classic views, inactive slots."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from gymnasium import spaces

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer
from eadrl.algorithms.common.classifier import UNKNOWN

OBS = spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float32)
ACT = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
#: classic state of id k is (10 + k, 0), classic action of id k is 0.1 k: distinguishable from raw rows
CLASSIC_STATES = np.array([[10.0 + k, 0.0] for k in range(10)], dtype=np.float32)
CLASSIC_ACTIONS = np.array([[0.1 * k] for k in range(5)], dtype=np.float32)


def pool(n_envs: int = 1, size: int = 100, **kwargs: Any) -> ClassicBehaviourReplayBuffer:
    buffer = ClassicBehaviourReplayBuffer(size, OBS, ACT, device="cpu", n_envs=n_envs, **kwargs)
    buffer.set_classic_tables(CLASSIC_STATES, CLASSIC_ACTIONS)
    return buffer


def add(
    buffer: ClassicBehaviourReplayBuffer,
    s: list[int],
    a: list[int],
    r: list[float],
    s2: list[int],
    done: list[bool],
    infos: list[dict[str, Any]] | None = None,
) -> None:
    """One step of raw transitions: raw observation x = -state id, raw action = -0.05 action id."""
    buffer.add_behaviours(
        np.array([[-x, 0.0] for x in s], dtype=np.float32),
        np.array([[-x, 0.0] for x in s2], dtype=np.float32),
        np.array([[-0.05 * x] for x in a], dtype=np.float32),
        np.array(r, dtype=np.float32),
        np.array(done, dtype=np.float32),
        infos if infos is not None else [{} for _ in s],
        np.array(s),
        np.array(a),
        np.array(s2),
    )


def test_is_an_active_transition_buffer() -> None:
    assert issubclass(ClassicBehaviourReplayBuffer, ActiveTransitionReplayBuffer)


def test_every_visit_keeps_its_own_successor_and_done() -> None:
    # Two collisions (-50, terminal, into state 9) and one ordinary step (+0, into state 4) of the same pair: the
    # pool must never pair a reward with another visit's successor or done flag (it used to make one non-terminal
    # self-loop with the mean reward -33).
    buffer = pool(classic_fraction=1.0)
    add(buffer, [3], [1], [-50.0], [9], [True])
    add(buffer, [3], [1], [0.0], [4], [False])
    add(buffer, [3], [1], [-50.0], [9], [True])
    assert buffer.size() == 3 and buffer.n_classic_entries == 1 and buffer.compression_ratio == 3.0
    samples = buffer.sample(400)
    combos = {
        (float(r), float(d), float(n))
        for r, d, n in zip(samples.rewards[:, 0], samples.dones[:, 0], samples.next_observations[:, 0], strict=True)
    }
    assert combos == {(-50.0, 1.0, 19.0), (0.0, 0.0, 14.0)}  # classic next states of ids 9 and 4
    terminal_share = float(samples.dones.mean())
    assert 0.55 < terminal_share < 0.78  # two of three visits, drawn uniformly within the pair


def test_classic_part_is_uniform_over_pairs_not_over_visits() -> None:
    buffer = pool(classic_fraction=1.0)
    for _ in range(9):
        add(buffer, [1], [0], [1.0], [1], [False])
    add(buffer, [2], [0], [2.0], [2], [False])
    np.random.seed(0)
    rewards = buffer.sample(2000).rewards[:, 0].numpy()
    assert 0.45 < float(np.mean(rewards == 2.0)) < 0.55  # the rare pair is drawn as often as the frequent one
    assert buffer.pair_rows(1, 0) == 9 and buffer.pair_rows(2, 0) == 1 and buffer.pair_rows(5, 0) == 0


def test_classic_views_and_raw_rows_are_mixed() -> None:
    buffer = pool(classic_fraction=0.25)
    with pytest.raises(ValueError, match="empty"):
        buffer.sample(8)
    add(buffer, [7], [2], [1.0], [3], [False])
    samples = buffer.sample(8)
    # classic part first: classic state of 7 (x = 17), classic action of 2 (0.2), classic next state of 3 (13)
    assert samples.observations[:2, 0].tolist() == [17.0, 17.0] and (samples.observations[2:, 0] == -7.0).all()
    np.testing.assert_allclose(samples.actions[:2, 0], 0.2)
    np.testing.assert_allclose(samples.actions[2:, 0], -0.1)
    assert samples.next_observations[:2, 0].tolist() == [13.0, 13.0] and (samples.next_observations[2:, 0] == -3.0).all()
    buffer.classic_fraction = 0.0
    assert (buffer.sample(8).observations[:, 0] == -7.0).all()
    with pytest.raises(ValueError, match=r"classic_fraction must be in \[0, 1\], got 1.5"):
        buffer.classic_fraction = 1.5


@pytest.mark.parametrize("fraction", [0.0, 0.25, 1.0])
def test_a_batch_with_its_classic_states_is_the_same_draw_and_maps_raw_rows_to_their_cells(fraction: float) -> None:
    buffer = pool(classic_fraction=fraction)
    for k in range(6):
        add(buffer, [k], [k % 5], [float(k)], [k + 1], [False])
    buffer.add(np.array([[-9.5, 0.0]]), np.array([[-9.5, 0.0]]), np.array([[0.0]]), np.array([0.0]), np.array([False]), [{}])
    np.random.seed(4)
    plain = buffer.sample(64)
    np.random.seed(4)
    samples, states = buffer.sample_with_classic_states(64)
    for a, b in zip(plain[:5], samples[:5], strict=True):  # the same draws as sample
        np.testing.assert_array_equal(a.numpy(), b.numpy())
    n_classic = round(fraction * 64)
    np.testing.assert_array_equal(states[:n_classic].numpy(), samples.observations[:n_classic].numpy())
    # a raw row of state id k (x = -k) gets the classic state of k (x = 10 + k); the row without ids keeps its own
    raw_x, state_x = samples.observations[n_classic:, 0].numpy(), states[n_classic:, 0].numpy()
    expected = np.where(raw_x == -9.5, -9.5, 10.0 - raw_x)
    np.testing.assert_array_equal(state_x, expected)
    if fraction < 1.0:
        assert (raw_x == -9.5).any() and (raw_x > -9.5).any()


def test_rows_without_ids_never_enter_the_classic_part() -> None:
    buffer = pool(classic_fraction=1.0)
    buffer.add(np.array([[-1.0, 0.0]]), np.array([[-1.0, 0.0]]), np.array([[0.0]]), np.array([0.0]), np.array([False]), [{}])
    assert buffer.n_classic_entries == 0 and buffer.state_ids[0, 0] == UNKNOWN
    assert (buffer.sample(8).observations[:, 0] == -1.0).all()  # no keyed row: all raw


def test_inactive_slots_are_never_counted_or_sampled() -> None:
    buffer = pool(n_envs=2, classic_fraction=1.0)
    add(buffer, [1, 2], [0, 0], [1.0, 9.0], [1, 2], [False, False], [{"active": True}, {"active": False}])
    assert buffer.n_classic_entries == 1 and buffer.pair_rows(2, 0) == 0
    assert (buffer.sample(50).rewards == 1.0).all()


def test_overwritten_rows_leave_their_pair_counts() -> None:
    buffer = pool(size=4)
    for _ in range(4):
        add(buffer, [1], [0], [1.0], [1], [False])
    for _ in range(3):
        add(buffer, [2], [1], [2.0], [2], [False])
    assert buffer.pair_rows(1, 0) == 1 and buffer.pair_rows(2, 1) == 3 and buffer.n_classic_entries == 2


def test_missing_classic_tables_are_a_clear_error() -> None:
    buffer = ClassicBehaviourReplayBuffer(10, OBS, ACT, device="cpu", classic_fraction=1.0)
    add(buffer, [3], [0], [1.0], [3], [False])
    with pytest.raises(ValueError, match="call set_classic_tables"):
        buffer.sample(4)


def test_reset_empties_ring_and_pairs() -> None:
    buffer = pool()
    add(buffer, [1], [0], [1.0], [1], [False])
    buffer.reset()
    assert buffer.n_classic_entries == 0 and buffer.size() == 0 and buffer.compression_ratio == 0.0


def test_rejects_non_flat_observations_and_memory_optimisation() -> None:
    with pytest.raises(ValueError, match="flat Box observation space"):
        ClassicBehaviourReplayBuffer(10, spaces.Box(0, 1, (2, 2)), ACT, device="cpu")
    with pytest.raises(ValueError, match="does not support optimize_memory_usage"):
        ClassicBehaviourReplayBuffer(10, OBS, ACT, device="cpu", optimize_memory_usage=True)
