"""D2RL-style baseline: learn only from critical states, a default controller acts elsewhere.

After the dense-learning idea of Feng et al., "Dense reinforcement learning for safety validation of autonomous
vehicles", Nature 615:620-627 (2023), doi 10.1038/s41586-023-05732-2, as used to train the AV itself in
michigan-traffic-lab/Dense-Learning-for-AV-Training (``envs/gymenv_offline.py``: the default controller drives
through non-critical steps and control returns only at critical ones). It is a reconstruction on this project's
TD3 base, not the authors' code (which is PolyForm Noncommercial and was not copied): label results
"D2RL-style".

Our choices:

* A state is critical when ``info[criticality_key] >= criticality_threshold`` in the info returned with it
  (the maritime envs report ``info["trace"]["max_collision_risk"]``; CR <= 0.2 for every target is a "safe
  situation" after Chun et al. 2021, hence the default threshold 0.2). A reset observation is critical only if
  its reset info carries the key.
* At critical states the learner acts (TD3 with Gaussian noise; uniform random before ``learning_starts``); at
  the others ``default_controller`` acts (default: the centre of the action box, for the maritime envs "follow
  the LOS path at cruise speed").
* The MDP is edited by removing the non-critical states and reconnecting the critical ones: the transition
  stored for a critical state s_k links it to the next critical state s_k+m (or to the episode's end) with the
  discounted reward sum r_k + ... + gamma^(m-1) r_k+m-1 and bootstrap discount gamma^m, fed to TD3 through
  SB3's n-step ``discounts`` field.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, TypeVar, cast

import numpy as np
import torch as th
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, ReplayBufferSamples, Schedule
from stable_baselines3.common.vec_env import VecNormalize

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.algorithms.common.policies import TD3Policy
from eadrl.algorithms.drl.drl import DRL

SelfD2RLStyle = TypeVar("SelfD2RLStyle", bound="D2RLStyle")

#: maps observations (n_envs, D), as the env emits them, to env actions (n_envs, A)
DefaultController = Callable[[np.ndarray], np.ndarray]


class ReconnectedReplayBuffer(ActiveTransitionReplayBuffer):
    """Replay buffer of reconnected transitions (critical state -> next critical state), each with its discount.

    Envs reach critical states at different steps, so transitions are stored one per row in a single column
    whatever ``n_envs`` is; ``add`` is not used (the algorithm calls :meth:`add_reconnected`).

    Parameters as :class:`~eadrl.algorithms.common.buffers.ActiveTransitionReplayBuffer` (``n_envs`` is accepted and ignored;
    ``optimize_memory_usage`` is not supported: the next observation of a row is not the next row's).
    """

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
        if optimize_memory_usage:
            raise ValueError("ReconnectedReplayBuffer does not support optimize_memory_usage=True")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=1,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.discounts = np.ones((self.buffer_size, 1), dtype=np.float32)

    def add_reconnected(
        self,
        obs: NDArray[np.floating],
        next_obs: NDArray[np.floating],
        action: NDArray[np.floating],
        reward: NDArray[np.floating],
        done: NDArray[np.bool_],
        timeout: NDArray[np.bool_],
        discount: NDArray[np.floating],
    ) -> None:
        """Store k reconnected transitions (one per row).

        :param obs: critical states (k, D)
        :param next_obs: next critical states or final observations (k, D)
        :param action: scaled actions taken at the critical states (k, A)
        :param reward: discounted reward sums up to the next critical state (k,)
        :param done: whether the episode ended before the next critical state (k,)
        :param timeout: whether that end was a time limit (k,)
        :param discount: gamma ** (steps to the next critical state) (k,)
        """
        k = obs.shape[0]
        rows = (self.pos + np.arange(k)) % self.buffer_size
        self.observations[rows, 0] = obs
        self.next_observations[rows, 0] = next_obs
        self.actions[rows, 0] = action
        self.rewards[rows, 0] = reward
        self.dones[rows, 0] = done
        self.timeouts[rows, 0] = timeout & self.handle_timeout_termination
        self.discounts[rows, 0] = discount
        self.valid_mask[rows, 0] = True
        if self.pos + k >= self.buffer_size:
            self.full = True
        self.pos = int((self.pos + k) % self.buffer_size)

    def _get_samples(
        self, batch_inds: np.ndarray, env: VecNormalize | None = None, env_indices: np.ndarray | None = None
    ) -> ReplayBufferSamples:
        samples = super()._get_samples(batch_inds, env, env_indices)
        columns = np.zeros_like(batch_inds) if env_indices is None else env_indices
        return samples._replace(discounts=self.to_torch(self.discounts[batch_inds, columns].reshape(-1, 1)))


class _ReconnectingSink:
    """Stands in for the replay buffer in TD3's ``_store_transition``: accumulates steps between critical states."""

    def __init__(self, model: D2RLStyle) -> None:
        self.model = model

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        model = self.model
        pending = model._pending
        active = np.array([bool(info.get("active", True)) for info in infos])
        starts = model._critical & active
        pending["obs"][starts] = obs[starts]
        pending["action"][starts] = action[starts]
        pending["reward"][starts] = 0.0
        pending["discount"][starts] = 1.0
        pending["open"] |= starts
        open_ = pending["open"] & active
        pending["reward"][open_] += pending["discount"][open_] * reward[open_]
        pending["discount"][open_] *= model.gamma
        done = np.asarray(done, dtype=bool)
        next_critical = model.is_critical(infos, active)
        close = open_ & (done | next_critical)
        if close.any():
            timeout = np.array([bool(info.get("TimeLimit.truncated", False)) for info in infos])
            model.reconnected_buffer.add_reconnected(
                pending["obs"][close],
                next_obs[close],
                pending["action"][close],
                pending["reward"][close],
                done[close],
                timeout[close],
                pending["discount"][close],
            )
            pending["open"] &= ~close
        model._next_critical = next_critical


class D2RLStyle(DRL):
    """D2RL-style dense learning on the DRL (TD3) base: learn only from critical states.

    See the module docstring for the criticality, the default controller and the reconnection of critical states.
    No gradient step is taken while the buffer holds no reconnected transition. ``predict`` is the learned policy;
    :meth:`predict_hybrid` gives the executed behaviour (learner where critical, default controller elsewhere).

    DRL parameters as :class:`~eadrl.algorithms.drl.drl.DRL` (``replay_buffer_class`` must be a
    :class:`ReconnectedReplayBuffer` (sub)class; ``n_steps`` must be 1 -- the reconnection sets the horizon).

    :param criticality_key: info key of the per-step criticality, or a path of keys into nested dicts
    :param criticality_threshold: a state is critical when its criticality is at least this
    :param default_controller: observations (n_envs, D) -> env actions (n_envs, A) at non-critical states;
        None: the centre of the action box
    :param _init_setup_model: whether to build the networks at creation
    """

    def __init__(
        self,
        policy: str | type[TD3Policy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 256,
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        exploration_noise_std: float = 0.1,
        replay_buffer_class: type[ReplayBuffer] | None = ReconnectedReplayBuffer,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        n_steps: int = 1,
        policy_delay: int = 2,
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        criticality_key: str | Sequence[str] = ("trace", "max_collision_risk"),
        criticality_threshold: float = 0.2,
        default_controller: DefaultController | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if replay_buffer_class is None or not (
            isinstance(replay_buffer_class, type) and issubclass(replay_buffer_class, ReconnectedReplayBuffer)
        ):
            raise ValueError(
                f"D2RLStyle needs a ReconnectedReplayBuffer (sub)class, got replay_buffer_class={replay_buffer_class}"
            )
        if n_steps != 1:
            raise ValueError(f"D2RLStyle sets the horizon by reconnecting critical states: n_steps must be 1, got {n_steps}")
        key_path = (criticality_key,) if isinstance(criticality_key, str) else tuple(criticality_key)
        if not key_path or not all(isinstance(k, str) and k for k in key_path):
            raise ValueError(f"criticality_key must be a non-empty str or a sequence of them, got {criticality_key!r}")
        if not (isinstance(criticality_threshold, int | float) and math.isfinite(criticality_threshold)):
            raise ValueError(f"criticality_threshold must be a finite number, got {criticality_threshold!r}")
        if default_controller is not None and not callable(default_controller):
            raise ValueError(f"default_controller must be callable (observations -> actions), got {default_controller!r}")
        super().__init__(
            policy=policy,
            env=env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            exploration_noise_std=exploration_noise_std,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            n_steps=n_steps,
            policy_delay=policy_delay,
            target_policy_noise=target_policy_noise,
            target_noise_clip=target_noise_clip,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.criticality_key = key_path
        self.criticality_threshold = float(criticality_threshold)
        self.default_controller = default_controller
        #: steps at which the learner acted / all steps (for the log)
        self.n_critical_steps = 0
        self.n_steps_seen = 0
        # Per-rollout state (not saved): criticality of the current observations and the open transitions.
        self._critical = np.zeros(0, dtype=bool)
        self._critical_of: np.ndarray | None = None
        self._next_critical = np.zeros(0, dtype=bool)
        self._pending: dict[str, np.ndarray] = {}
        if _init_setup_model:
            self._setup_model()

    @property
    def reconnected_buffer(self) -> ReconnectedReplayBuffer:
        if not isinstance(self.replay_buffer, ReconnectedReplayBuffer):
            kind = type(self.replay_buffer).__name__
            raise ValueError(f"D2RLStyle's replay buffer must be a ReconnectedReplayBuffer, got {kind}")
        return self.replay_buffer

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_critical", "_critical_of", "_next_critical", "_pending"]

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """Load a buffer saved by :meth:`save_replay_buffer`."""
        super().load_replay_buffer(path, truncate_last_traj)
        _ = self.reconnected_buffer  # raises if it is not a reconnected buffer

    def learn(
        self: SelfD2RLStyle,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "D2RL-style",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfD2RLStyle:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    # ------------------------------------------------------------------ criticality and the default controller

    def criticality(self, info: dict[str, Any]) -> float | None:
        """The criticality in one info dict, None if the key path is missing."""
        value: Any = info
        for key in self.criticality_key:
            if not isinstance(value, dict) or key not in value:
                return None
            value = value[key]
        return float(value)

    def is_critical(self, infos: Sequence[dict[str, Any]], active: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
        """Critical flag per env from step infos.

        :param infos: one info per env
        :param active: envs whose info must carry the criticality (default all); others count as non-critical
        :raise ValueError: an active env's info lacks the criticality key
        """
        flags = np.zeros(len(infos), dtype=bool)
        for i, info in enumerate(infos):
            if active is not None and not active[i]:
                continue
            value = self.criticality(info)
            if value is None:
                raise ValueError(
                    f"step info of env {i} has no criticality at {list(self.criticality_key)} (keys: {sorted(info)}); "
                    "set criticality_key to where the env reports it"
                )
            flags[i] = value >= self.criticality_threshold
        return flags

    def _reset_critical(self, info: dict[str, Any]) -> bool:
        """Whether a reset observation is critical: only if its reset info carries a criticality above threshold."""
        value = self.criticality(info)
        return value is not None and value >= self.criticality_threshold

    def default_actions(self, obs: np.ndarray) -> np.ndarray:
        """Env actions of the default controller for observations (n_envs, D), clipped to the action box."""
        assert isinstance(self.action_space, spaces.Box)
        low, high = self.action_space.low, self.action_space.high
        if self.default_controller is None:
            return np.repeat(((low + high) / 2.0)[None], obs.shape[0], axis=0).astype(self.action_space.dtype)
        actions = np.asarray(self.default_controller(obs), dtype=self.action_space.dtype)
        expected = (obs.shape[0], *self.action_space.shape)
        if actions.shape != expected:
            raise ValueError(f"default_controller returned actions of shape {actions.shape}, expected {expected}")
        return np.clip(actions, low, high)

    def predict_hybrid(self, observation: np.ndarray, critical: NDArray[np.bool_], deterministic: bool = True) -> np.ndarray:
        """The behaviour D2RL-style executes: the learned policy where ``critical``, the default controller elsewhere.

        :param observation: observations (n, D) as :meth:`predict` takes them (the default controller gets them too)
        :param critical: critical flag per observation (n,), e.g. from :meth:`is_critical` on the step infos
        :param deterministic: no exploration noise in the learned policy
        :return: env actions (n, A)
        """
        obs = np.asarray(observation)
        actions, _ = self.predict(obs, deterministic=deterministic)
        default = self.default_actions(obs)
        return np.where(np.asarray(critical, dtype=bool)[:, None], actions, default)

    # ------------------------------------------------------------------ rollout hooks

    def _env_obs(self) -> np.ndarray:
        obs = self._last_original_obs if self._vec_normalize_env is not None else self._last_obs
        assert isinstance(obs, np.ndarray), "D2RLStyle needs flat Box observations"
        return obs

    def _start_rollout_state(self, n_envs: int) -> None:
        """Criticality of fresh (reset) observations; drop transitions left open by an earlier rollout."""
        assert self.env is not None and isinstance(self.observation_space, spaces.Box)
        self._critical = np.array([self._reset_critical(info) for info in self.env.unwrapped.reset_infos], dtype=bool)
        self._critical_of = self._last_obs  # type: ignore[assignment]
        obs_dim, action_dim = self.observation_space.shape[0], get_action_dim(self.action_space)
        self._pending = {
            "obs": np.zeros((n_envs, obs_dim), dtype=self.observation_space.dtype),
            "action": np.zeros((n_envs, action_dim), dtype=np.float32),
            "reward": np.zeros(n_envs),
            "discount": np.ones(n_envs),
            "open": np.zeros(n_envs, dtype=bool),
        }

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        if self._critical_of is not self._last_obs or self._critical.shape != (n_envs,):
            self._start_rollout_state(n_envs)
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        calm = ~self._critical
        if calm.any():
            default = self.default_actions(self._env_obs())
            action[calm] = default[calm]
            buffer_action[calm] = self.policy.scale_action(default)[calm]
        self.n_critical_steps += int(self._critical.sum())
        self.n_steps_seen += n_envs
        return action, buffer_action

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        super()._store_transition(cast(ReplayBuffer, _ReconnectingSink(self)), buffer_action, new_obs, reward, dones, infos)
        critical = self._next_critical.copy()
        assert self.env is not None
        for i in np.flatnonzero(dones):  # reset observations
            critical[i] = self._reset_critical(self.env.unwrapped.reset_infos[i])
        self._critical, self._critical_of = critical, self._last_obs  # type: ignore[assignment]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if self.reconnected_buffer.size() == 0:
            return  # no critical state reached yet
        super().train(gradient_steps, batch_size)

    def dump_logs(self) -> None:
        """Record the share of critical steps, then write the logs as TD3 does."""
        self.logger.record("d2rl/critical_fraction", self.n_critical_steps / max(self.n_steps_seen, 1))
        self.logger.record("d2rl/buffer_size", self.reconnected_buffer.size())
        super().dump_logs()
