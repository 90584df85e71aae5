"""The classic-behaviour pool of EADRL as an SB3 replay buffer.

The paper's pool "saves only the states and actions that can represent a series of observed states and actions"
(Zhao et al. 2024, Methods). Here it is one ring of raw transitions -- every transition of both stages, nothing
explored is thrown away -- in which each row also records the sub-spaces of its state, its action and its next
state (the observed-behaviour classifier's ids). Our choices, the paper does not say:

* **A consistent transition model.** Each visit keeps its own reward, successor and done flag. (An earlier table
  of one entry per sub-space pair paired the mean reward of all visits with the last visit's successor: two
  terminal collisions and one ordinary step became one non-terminal self-loop.)
* **De-duplication by sampling weights, not by discarding data.** The *classic* part of a batch draws a
  (state sub-space, action sub-space) pair uniformly among the pairs present in the ring, then one of that pair's
  rows uniformly: every representative behaviour counts once, whatever its visit count. It returns the row in its
  **classic view**: the classic state of its state and of its next state, the classic action of its action, the
  row's own reward and done.
* The rest of the batch is drawn uniformly over raw rows, as SB3's ReplayBuffer does.

``classic_fraction`` sets the share of the classic part (the algorithm sets it per stage). The classic view needs
the classifier's classic states and actions: the algorithm hands them over with :meth:`set_classic_tables`
before it samples. The sampling weights are cached and recomputed once ``max(256, 1 %)`` rows have been added
since, so the newest rows enter the classic part with that delay (they are in the raw part at once).

Being an :class:`~eadrl.algorithms.common.buffers.ActiveTransitionReplayBuffer`, it never samples transitions
flagged ``info["active"] is False`` (finished vessels of a multi-vessel VecEnv).
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.algorithms.common.classifier import UNKNOWN, KeyedRows


class ClassicBehaviourReplayBuffer(ActiveTransitionReplayBuffer):
    """Raw transitions with their sub-space ids, sampled as a mix of raw rows and de-duplicated classic views.

    :param buffer_size: capacity of the ring (transitions, all envs together)
    :param observation_space: flat Box observation space
    :param action_space: Box action space
    :param device: torch device of the sampled tensors
    :param n_envs: number of envs of the VecEnv
    :param optimize_memory_usage: not supported (a row's classic view needs its own next observation)
    :param handle_timeout_termination: treat ``TimeLimit.truncated`` ends as non-terminal
    :param classic_fraction: fraction of each batch drawn as classic views, in [0, 1]
    """

    pairs: KeyedRows

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        classic_fraction: float = 0.0,
    ) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(f"the classic pool needs a flat Box observation space, got {observation_space}")
        if optimize_memory_usage:
            raise ValueError("the classic pool does not support optimize_memory_usage=True")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.classic_fraction = classic_fraction
        self.classic_states_table = np.zeros((0, self.obs_shape[0]), dtype=np.float32)
        self.classic_actions_table = np.zeros((0, self.action_dim), dtype=np.float32)
        self.reset()

    @property
    def classic_fraction(self) -> float:
        return self._classic_fraction

    @classic_fraction.setter
    def classic_fraction(self, value: float) -> None:
        if not (0.0 <= value <= 1.0):
            raise ValueError(f"classic_fraction must be in [0, 1], got {value}")
        self._classic_fraction = float(value)

    def reset(self) -> None:
        """Empty the ring and the pair counts."""
        super().reset()
        shape = (self.buffer_size, self.n_envs)
        self.state_ids = np.full(shape, UNKNOWN, dtype=np.int32)
        self.action_ids = np.full(shape, UNKNOWN, dtype=np.int32)
        self.next_state_ids = np.full(shape, UNKNOWN, dtype=np.int32)
        #: pair of each row (index into ``pairs``), UNKNOWN for rows without ids
        self.pair_of_row = np.full(shape, UNKNOWN, dtype=np.int64)
        #: (state id, action id) -> row of the pair table; its ``count`` column is the pair's rows in the ring
        self.pairs = KeyedRows({"count": ((), np.int64)}, capacity=1024)
        self._cdf: NDArray[np.float64] | None = None
        self._cdf_rows = np.zeros(0, dtype=np.int64)
        self._adds_since_cdf = 0

    def set_classic_tables(self, states: NDArray[np.floating], actions: NDArray[np.floating]) -> None:
        """The classifier's classic states (n_states, D) and scaled classic actions (n_actions, A), row = id."""
        self.classic_states_table = np.asarray(states, dtype=np.float32)
        self.classic_actions_table = np.asarray(actions, dtype=np.float32)

    @property
    def n_classic_entries(self) -> int:
        """Distinct (state sub-space, action sub-space) pairs among the rows in the ring."""
        return int(np.count_nonzero(self.pairs.column("count")))

    @property
    def compression_ratio(self) -> float:
        """Rows with sub-space ids per distinct pair (0 while there is none)."""
        entries = self.n_classic_entries
        return float(self.pairs.column("count").sum()) / entries if entries else 0.0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store one row without sub-space ids (it never enters the classic part)."""
        unknown = np.full(self.n_envs, UNKNOWN, dtype=np.intp)
        self.add_behaviours(obs, next_obs, action, reward, done, infos, unknown, unknown, unknown)

    def add_behaviours(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
        state_ids: NDArray[np.integer],
        action_ids: NDArray[np.integer],
        next_state_ids: NDArray[np.integer],
    ) -> None:
        """Store one row (one transition per env) with the sub-space ids of its state, action and next state.

        :param state_ids: state sub-space of each env (n_envs,), UNKNOWN for none
        :param action_ids: action sub-space of each env (n_envs,)
        :param next_state_ids: state sub-space of each next observation (n_envs,)
        """
        pos = self.pos
        counts = self.pairs.arrays["count"]
        old = self.pair_of_row[pos]
        if (old != UNKNOWN).any():  # the ring overwrites these rows
            np.subtract.at(counts, old[old != UNKNOWN], 1)
        active = np.array([bool(info.get("active", True)) for info in infos], dtype=bool)
        keyed = active & (np.asarray(state_ids) != UNKNOWN) & (np.asarray(action_ids) != UNKNOWN)
        pair = np.full(self.n_envs, UNKNOWN, dtype=np.int64)
        if keyed.any():
            keys = list(zip(np.asarray(state_ids)[keyed].tolist(), np.asarray(action_ids)[keyed].tolist(), strict=True))
            rows, _ = self.pairs.rows(keys)
            pair[keyed] = rows
            np.add.at(self.pairs.arrays["count"], rows, 1)
        self.pair_of_row[pos] = pair
        self.state_ids[pos] = state_ids
        self.action_ids[pos] = action_ids
        self.next_state_ids[pos] = next_state_ids
        self._adds_since_cdf += 1
        super().add(obs, next_obs, action, reward, done, infos)

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        """Draw ``classic_fraction`` of the batch as de-duplicated classic views and the rest as raw rows.

        Without any row with sub-space ids, the raw rows give the whole batch.

        :param batch_size: number of transitions
        :param env: VecNormalize to normalise observations/rewards, or None
        :return: the transitions, classic part first
        :raise ValueError: the ring is empty
        """
        return self._sample(batch_size, env)[0]

    def sample_with_classic_states(
        self, batch_size: int, env: VecNormalize | None = None
    ) -> tuple[ReplayBufferSamples, th.Tensor]:
        """:meth:`sample` (the same draws), and the classic state of each row's state, normalised as the
        observations: a classic view's own observation, a raw row's the classic state of its state sub-space (its
        observation where it has none)."""
        samples, n_classic, (batch_inds, env_inds) = self._sample(batch_size, env)
        if batch_inds.size == 0:
            return samples, samples.observations
        ids = self.state_ids[batch_inds, env_inds]
        states = self.observations[batch_inds, env_inds].astype(np.float32)
        known = ids != UNKNOWN
        states[known] = self.classic_states_table[ids[known]]
        raw_states = self.to_torch(np.asarray(self._normalize_obs(states, env), dtype=np.float32))
        return samples, th.cat((samples.observations[:n_classic], raw_states))

    def _sample(
        self, batch_size: int, env: VecNormalize | None
    ) -> tuple[ReplayBufferSamples, int, tuple[np.ndarray, np.ndarray]]:
        """The batch of :meth:`sample`, its number of classic views (first) and the (position, env) of its raw rows."""
        n_classic = round(self._classic_fraction * batch_size)
        if n_classic and self._classic_rows_cdf() is None:
            n_classic = 0
        classic = self._classic_samples(n_classic, env) if n_classic else None
        if classic is not None and n_classic == batch_size:
            return classic, n_classic, (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
        rows = self._draw_valid_pairs(batch_size - n_classic)
        ordinary = self._get_samples(rows[0], env=env, env_indices=rows[1])
        if classic is None:
            return ordinary, 0, rows
        batch = ReplayBufferSamples(*(th.cat((a, b)) for a, b in zip(classic[:5], ordinary[:5], strict=True)))
        return batch, n_classic, rows

    def _classic_rows_cdf(self) -> NDArray[np.float64] | None:
        """Cumulative sampling weights of the keyed rows (weight 1 / rows of the row's pair); None: no keyed row."""
        stale = self._adds_since_cdf >= max(256, self.size() // 100)
        if self._cdf is None or stale:
            pair = self.pair_of_row[: self.size()].reshape(-1)
            valid = self.valid_mask[: self.size()].reshape(-1)
            rows = np.flatnonzero((pair != UNKNOWN) & valid)
            if rows.size:
                self._cdf = np.cumsum(1.0 / self.pairs.arrays["count"][pair[rows]])
                self._cdf_rows = rows
            else:
                self._cdf, self._cdf_rows = None, np.zeros(0, dtype=np.int64)
            self._adds_since_cdf = 0
        return self._cdf

    def _classic_samples(self, batch_size: int, env: VecNormalize | None) -> ReplayBufferSamples:
        """Weighted draw (with replacement) of keyed rows, returned in their classic view."""
        cdf = self._cdf
        assert cdf is not None
        picks = np.searchsorted(cdf, np.random.random(batch_size) * cdf[-1], side="right").clip(0, cdf.size - 1)
        batch_inds, env_inds = np.divmod(self._cdf_rows[picks], self.n_envs)
        states = self.classic_states_table
        state_ids, next_ids = self.state_ids[batch_inds, env_inds], self.next_state_ids[batch_inds, env_inds]
        if states.shape[0] <= max(int(state_ids.max()), int(next_ids.max())):
            raise ValueError(
                f"the classic pool holds state ids up to {max(int(state_ids.max()), int(next_ids.max()))} but was given "
                f"{states.shape[0]} classic states: call set_classic_tables with the classifier's tables first"
            )
        dones = self.dones[batch_inds, env_inds] * (1.0 - self.timeouts[batch_inds, env_inds])
        data = (
            cast(np.ndarray, self._normalize_obs(states[state_ids], env)),
            self.classic_actions_table[self.action_ids[batch_inds, env_inds]],
            cast(np.ndarray, self._normalize_obs(states[next_ids], env)),
            dones.reshape(-1, 1),
            self._normalize_reward(self.rewards[batch_inds, env_inds].reshape(-1, 1), env),
        )
        return ReplayBufferSamples(*(self.to_torch(np.asarray(array, dtype=np.float32)) for array in data))

    def pair_rows(self, state_id: int, action_id: int) -> int:
        """Rows of pair (state_id, action_id) in the ring (0 for a pair never stored)."""
        row = self.pairs.lookup([(state_id, action_id)])[0]
        return 0 if row == UNKNOWN else int(self.pairs.column("count")[row])
