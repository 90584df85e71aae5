"""The classic-behaviour pool of EADRL as an SB3 replay buffer.

The paper's pool "saves only the states and actions that can represent a series of observed states and actions"
(Zhao et al. 2024, Methods). Here it is a table with one entry per (state sub-space, action sub-space) pair next
to the ordinary ring buffer that the optimisation stage fills, so ``save_replay_buffer``/``load_replay_buffer``
and ``CheckpointCallback(save_replay_buffer=True)`` carry both. Being an
:class:`~eadrl.algorithms.common.buffers.ActiveTransitionReplayBuffer`, it skips transitions flagged ``info["active"] is
False`` (finished vessels of a multi-vessel VecEnv) in the table and in the ring.

How an entry is updated when its pair is visited again (our choice; the paper does not say):

* observation and action: the classic state and classic action of the pair, fixed (the classifier keeps its
  representatives forever, so an entry never goes stale);
* reward: the running mean over all visits -- the entry stands for every raw transition folded into it, and the
  mean is the lowest-variance estimate of the pair's expected reward (the paper's aim is less uncertain
  experiences);
* next observation, done and timeout: those of the latest visit, kept together. The next classic state cannot
  be averaged (a mean of classic states is not a classic state), and the latest visit is a sample of the pair's
  successor under the current policy; done and timeout must belong to the same successor.

Sampling draws ``classic_fraction`` of each batch uniformly over table entries -- every representative
experience counts once, whatever its visit count, which is the de-duplication the paper asks for -- and the
rest from the ring. The algorithm sets the fraction (1 in the function learning stage).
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
from eadrl.algorithms.common.classifier import KeyedRows


class ClassicBehaviourReplayBuffer(ActiveTransitionReplayBuffer):
    """Classic-behaviour pool (a table keyed by sub-space pair) plus the ordinary ring of the optimisation stage.

    :param buffer_size: capacity of the ordinary ring (transitions, all envs together)
    :param observation_space: flat Box observation space
    :param action_space: Box action space
    :param device: torch device of the sampled tensors
    :param n_envs: number of envs of the VecEnv
    :param optimize_memory_usage: SB3's memory-saving layout of the ring
    :param handle_timeout_termination: treat ``TimeLimit.truncated`` ends as non-terminal (ring and table)
    :param classic_fraction: fraction of each batch drawn from the table, in [0, 1]
    """

    classic: KeyedRows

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
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.classic_fraction = classic_fraction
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
        """Empty the ring and the classic table."""
        super().reset()
        obs_shape, action_shape = (self.obs_shape[0],), (self.action_dim,)
        self.classic = KeyedRows(
            {
                "state_id": ((), np.int64),
                "action_id": ((), np.int64),
                "next_state_id": ((), np.int64),
                "observation": (obs_shape, self.observation_space.dtype),
                "action": (action_shape, self._maybe_cast_dtype(self.action_space.dtype)),
                "next_observation": (obs_shape, self.observation_space.dtype),
                "reward_sum": ((), np.float64),
                "reward": ((), np.float32),
                "count": ((), np.int64),
                "done": ((), np.float32),
                "timeout": ((), np.float32),
            },
            capacity=1024,
        )
        #: raw transitions folded into the table
        self.classic_raw_transitions = 0

    @property
    def n_classic_entries(self) -> int:
        """Number of table entries (distinct sub-space pairs)."""
        return len(self.classic)

    @property
    def compression_ratio(self) -> float:
        """Raw transitions per table entry (0 while the table is empty)."""
        return self.classic_raw_transitions / len(self.classic) if len(self.classic) else 0.0

    def add_classic(
        self,
        state_ids: NDArray[np.integer],
        action_ids: NDArray[np.integer],
        obs: NDArray[np.floating],
        action: NDArray[np.floating],
        reward: NDArray[np.floating],
        next_state_ids: NDArray[np.integer],
        next_obs: NDArray[np.floating],
        done: NDArray[np.floating],
        infos: list[dict[str, Any]],
    ) -> int:
        """Fold one step of classic transitions (one per env) into the table.

        :param state_ids: state sub-space of each env (n_envs,)
        :param action_ids: action sub-space of each env (n_envs,)
        :param obs: classic states (n_envs, D)
        :param action: scaled classic actions (n_envs, A)
        :param reward: rewards (n_envs,)
        :param next_state_ids: state sub-space of each next observation (n_envs,)
        :param next_obs: next classic states (n_envs, D)
        :param done: episode ends (n_envs,)
        :param infos: one info per env (``"active"``, ``"TimeLimit.truncated"``)
        :return: number of entries created
        """
        if len(infos) != self.n_envs:
            raise ValueError(f"expected {self.n_envs} infos (one per env), got {len(infos)}")
        flags = [(info.get("active", True), info.get("TimeLimit.truncated", False)) for info in infos]
        active, timeout = np.array(flags, dtype=bool).T
        timeout &= self.handle_timeout_termination
        if not active.all():
            state_ids, action_ids, obs, action = state_ids[active], action_ids[active], obs[active], action[active]
            reward, next_state_ids, next_obs, done, timeout = (
                np.asarray(reward)[active],
                next_state_ids[active],
                next_obs[active],
                np.asarray(done)[active],
                timeout[active],
            )
            if state_ids.size == 0:
                return 0
        table = self.classic
        rows, n_before = table.rows(list(zip(state_ids.tolist(), action_ids.tolist(), strict=True)))
        column = table.arrays
        if len(table) > n_before:
            created = rows >= n_before
            new = rows[created]
            column["state_id"][new] = state_ids[created]
            column["action_id"][new] = action_ids[created]
            column["observation"][new] = obs[created]
            column["action"][new] = action[created]
        count, reward_sum = column["count"], column["reward_sum"]
        if rows.size == 1:
            count[rows] += 1
            reward_sum[rows] += reward
        else:
            np.add.at(count, rows, 1)
            np.add.at(reward_sum, rows, np.asarray(reward, dtype=np.float64))
        column["reward"][rows] = reward_sum[rows] / count[rows]
        column["next_state_id"][rows] = next_state_ids
        column["next_observation"][rows] = next_obs
        column["done"][rows] = done
        column["timeout"][rows] = timeout
        self.classic_raw_transitions += int(rows.size)
        return len(table) - n_before

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        """Draw ``classic_fraction`` of the batch from the table and the rest from the ring.

        When one of the two is empty, the other gives the whole batch.

        :param batch_size: number of transitions
        :param env: VecNormalize to normalise observations/rewards, or None
        :return: the transitions, table part first
        :raise ValueError: both are empty
        """
        n_table, n_ring = len(self.classic), self.size()
        if n_table == 0 and n_ring == 0:
            raise ValueError("cannot sample: the classic pool and the ordinary replay buffer are both empty")
        if n_table == 0:
            n_classic = 0
        elif n_ring == 0:
            n_classic = batch_size
        else:
            n_classic = round(self._classic_fraction * batch_size)
        if n_classic == 0:
            return super().sample(batch_size, env)
        classic = self._classic_samples(n_classic, env)
        if n_classic == batch_size:
            return classic
        ordinary = super().sample(batch_size - n_classic, env)
        return ReplayBufferSamples(*(th.cat((a, b)) for a, b in zip(classic[:5], ordinary[:5], strict=True)))

    def _classic_samples(self, batch_size: int, env: VecNormalize | None) -> ReplayBufferSamples:
        """Uniform draw (with replacement) over table entries."""
        rows = np.random.randint(0, len(self.classic), size=batch_size)
        table = self.classic
        dones = table.column("done")[rows] * (1.0 - table.column("timeout")[rows])
        data = (
            cast(np.ndarray, self._normalize_obs(table.column("observation")[rows], env)),
            table.column("action")[rows],
            cast(np.ndarray, self._normalize_obs(table.column("next_observation")[rows], env)),
            dones.reshape(-1, 1),
            self._normalize_reward(table.column("reward")[rows].reshape(-1, 1), env),
        )
        return ReplayBufferSamples(*(self.to_torch(array) for array in data))
