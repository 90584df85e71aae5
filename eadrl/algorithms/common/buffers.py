"""Replay buffer that learns only from real transitions of a :class:`~eadrl.envs.common.vec_env.SharedPolicyVecEnv`.

Relies on these SB3 2.x ``ReplayBuffer`` internals (pinned by ``tests/common/test_buffers.py``): the attributes
``pos``, ``full``, ``buffer_size`` (rows per env), ``n_envs``, ``optimize_memory_usage``, the arrays
``observations``/``next_observations``/``actions``/``rewards``/``dones``/``timeouts`` of shape
(buffer_size, n_envs, ...), ``add(obs, next_obs, action, reward, done, infos)``, ``sample(batch_size, env)`` and
``_get_samples(batch_inds, env)``.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

# Below this fraction of valid pairs among the proposals, rejection sampling would need over 32 proposals per sample:
# pick among the listed valid pairs instead (an O(buffer) scan).
_MIN_ACCEPT_RATE = 1.0 / 32.0


class ActiveTransitionReplayBuffer(ReplayBuffer):
    """:class:`ReplayBuffer` that samples only transitions flagged active (``infos[i].get("active", True)``).

    ``valid_mask[pos, env]`` records the flag of each stored row. :meth:`sample` draws uniformly over the valid
    (position, env) pairs, i.e. over real transitions, not over positions. Without any ``"active"`` info every row
    is valid and sampling is exactly ReplayBuffer's: same distribution and, for the same numpy seed, the same batch.
    ``optimize_memory_usage`` keeps its SB3 meaning (the row at ``pos`` is never sampled once full); the next
    observation of an inactive slot is its frozen last observation, so the shared observation array stays coherent.

    Parameters as :class:`ReplayBuffer`.
    """

    valid_mask: np.ndarray

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
    ) -> None:
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.valid_mask = np.zeros((self.buffer_size, self.n_envs), dtype=bool)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store one row (one transition per env) and its validity flags.

        :param infos: one info per env; ``"active": False`` marks a transition that must never be sampled
        """
        if len(infos) != self.n_envs:
            raise ValueError(f"expected {self.n_envs} infos (one per env), got {len(infos)}")
        self.valid_mask[self.pos] = [bool(info.get("active", True)) for info in infos]
        super().add(obs, next_obs, action, reward, done, infos)

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        """Draw ``batch_size`` valid transitions uniformly (with replacement).

        :param batch_size: number of transitions
        :param env: VecNormalize to normalise observations/rewards, or None
        :return: the transitions
        :raise ValueError: if the buffer holds no valid transition
        """
        batch_inds, env_indices = self._draw_valid_pairs(batch_size)
        return self._get_samples(batch_inds, env=env, env_indices=env_indices)

    def _draw_valid_pairs(self, batch_size: int) -> tuple[np.ndarray, np.ndarray]:
        """``batch_size`` valid (position, env) pairs drawn uniformly (with replacement), as :meth:`sample` uses."""
        if self.size() == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        batch_inds, env_indices = self._draw_pairs(batch_size)
        missing = np.flatnonzero(~self.valid_mask[batch_inds, env_indices])
        accept_rate = 1.0 - missing.size / batch_size
        while missing.size:  # rejection sampling: each slot takes the next valid proposal, uniform over valid pairs
            if accept_rate < _MIN_ACCEPT_RATE:
                valid_pairs = np.flatnonzero(self._valid_candidates())
                if valid_pairs.size == 0:
                    raise ValueError("the replay buffer holds no active transition to sample")
                picked = valid_pairs[np.random.randint(0, valid_pairs.size, size=missing.size)]
                batch_inds[missing], env_indices[missing] = np.divmod(picked, self.n_envs)
                break
            proposed_inds, proposed_envs = self._draw_pairs(int(1.2 * missing.size / accept_rate) + 16)
            accepted = np.flatnonzero(self.valid_mask[proposed_inds, proposed_envs])
            accept_rate = accepted.size / proposed_inds.size
            accepted = accepted[: missing.size]
            batch_inds[missing[: accepted.size]] = proposed_inds[accepted]
            env_indices[missing[: accepted.size]] = proposed_envs[accepted]
            missing = missing[accepted.size :]
        return batch_inds, env_indices

    def _draw_pairs(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """Draw (position, env) pairs with the same numpy calls, in the same order, as ReplayBuffer.sample/_get_samples.

        :param count: number of pairs
        :return: positions (count,), env indices (count,)
        """
        if self.optimize_memory_usage and self.full:
            batch_inds = (np.random.randint(1, self.buffer_size, size=count) + self.pos) % self.buffer_size
        else:
            batch_inds = np.random.randint(0, self.buffer_size if self.full else self.pos, size=count)
        return batch_inds, np.random.randint(0, high=self.n_envs, size=(count,))

    def _valid_candidates(self) -> np.ndarray:
        """(stored rows, n_envs) mask of the pairs :meth:`sample` may return."""
        candidates = self.valid_mask[: self.size()].copy()
        if self.optimize_memory_usage and self.full:
            candidates[self.pos] = False  # its next observation was overwritten
        return candidates

    def _get_samples(
        self, batch_inds: np.ndarray, env: VecNormalize | None = None, env_indices: np.ndarray | None = None
    ) -> ReplayBufferSamples:
        """Gather transitions as ReplayBuffer._get_samples does, at the given env indices.

        :param batch_inds: positions (batch,)
        :param env: VecNormalize to normalise observations/rewards, or None
        :param env_indices: env index of each position (batch,); None: a valid env of each position, uniformly
        :return: the transitions
        """
        if env_indices is None:
            valid = self.valid_mask[batch_inds]
            if not valid.any(axis=1).all():
                raise ValueError(f"positions {np.asarray(batch_inds)[~valid.any(axis=1)]} hold no active transition")
            env_indices = np.where(valid, np.random.random(valid.shape), -1.0).argmax(axis=1)
        if self.optimize_memory_usage:
            next_obs = self._normalize_obs(self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :], env)
        else:
            next_obs = self._normalize_obs(self.next_observations[batch_inds, env_indices, :], env)
        data = (
            self._normalize_obs(self.observations[batch_inds, env_indices, :], env),
            self.actions[batch_inds, env_indices, :],
            next_obs,
            # Only dones that are not due to timeouts (timeouts stay 0 without handle_timeout_termination).
            (self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])).reshape(-1, 1),
            self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env),
        )
        return ReplayBufferSamples(*(self.to_torch(cast(np.ndarray, array)) for array in data))  # arrays: a Box space
