"""D2RL-style baseline: learn only from critical states, a default controller acts elsewhere.

After the dense-learning idea of Feng et al., "Dense reinforcement learning for safety validation of autonomous
vehicles", Nature 615:620-627 (2023), doi 10.1038/s41586-023-05732-2, as used to train the AV itself in
michigan-traffic-lab/Dense-Learning-for-AV-Training (``envs/gymenv_offline.py``: the default controller drives
through non-critical steps and control returns only at critical ones). It is a reconstruction on this project's
TD3 base, not the authors' code (which is PolyForm Noncommercial and was not copied): label results
"D2RL-style".

Our choices:

* A state is critical when its observation says so. The criticality is the most critical raw value (in the
  features' unit) of named observation features (``criticality_features``, looked up in the env's
  ``observation_layout``): the greatest with ``critical_when="above"`` (critical at or above the threshold: a risk
  index), the least with ``"below"`` (critical at or below it: a time to collision). Read from the observation,
  not from the step info, it is known wherever the policy acts: in training, at reset observations, and in
  :meth:`D2RLStyle.predict`, which the evaluation calls with observations only.
* Sea (the defaults): ``target0_collision_risk``, the collision-risk index (Chun et al. 2021) of the riskiest
  target (the target slots are sorted by it, so it equals ``info["trace"]["max_collision_risk"]`` to float32
  precision), critical at or above 0.92. Road (``hyperparams/d2rl-style.yml``): the least TTC of the lead car and
  of the crossing, oncoming and following conflicts, critical at or below 6.5 s.
* The thresholds are calibrated, not taken from the literature: each marks about 10 % of the steps of the default
  controller as critical on training seeds (``python benchmarks/calibrate_d2rl_threshold.py`` prints the table;
  numbers in :class:`D2RLStyle`). D2RL's premise is that safety-critical states are rare and that learning only
  from them densifies the signal: a small share keeps the default controller in charge of most steps, and 10 % is
  a share the road's TTC criticality reaches (it saturates at 14 %: most road steps have no closing conflict).
  The old threshold, CR 0.2 (Chun et al.'s "safe situation" bound), marked 87 % of LOS steps on the sea as
  critical (95.7 % in issue 11's count): plain DRL.
* At critical states the learner acts (TD3 with Gaussian noise; uniform random before ``learning_starts``); at
  the others ``default_controller`` acts (default: the centre of the action box: on the sea "follow the LOS path
  at cruise speed", on the road in ``action_mode="lane"`` "keep the lane and the speed", i.e. the LOS and
  keep-lane baselines). :meth:`D2RLStyle.predict` is this executed behaviour (without the exploration noise).
* The MDP is edited by removing the non-critical states and reconnecting the critical ones: the transition
  stored for a critical state s_k links it to the next critical state s_k+m (or to the episode's end) with the
  discounted reward sum r_k + ... + gamma^(m-1) r_k+m-1 and bootstrap discount gamma^m, fed to TD3 through
  SB3's n-step ``discounts`` field.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar, cast

import numpy as np
import torch as th
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, ReplayBufferSamples, Schedule
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.algorithms.common.policies import TD3Policy
from eadrl.algorithms.drl.drl import DRL, TransitionSink
from eadrl.envs.common.features import ObservationLayout

SelfD2RLStyle = TypeVar("SelfD2RLStyle", bound="D2RLStyle")

#: maps observations (n_envs, D), as the env emits them, to env actions (n_envs, A)
DefaultController = Callable[[np.ndarray], np.ndarray]
#: values of ``critical_when``
CRITICAL_WHEN = ("above", "below")
#: sea default: the collision-risk index of the riskiest target, critical at or above the calibrated threshold
SEA_CRITICALITY_FEATURES = ("target0_collision_risk",)
SEA_CRITICALITY_THRESHOLD = 0.92


@dataclass(frozen=True)
class ObservedCriticality:
    """The criticality of normalised observations: the most critical raw value of some of their features.

    :param columns: positions of the features in the observation vector
    :param low: raw value of each feature at -1 (the layout's normalisation) [feature unit]
    :param high: raw value of each feature at +1 [feature unit]
    :param below: lower values are more critical (the least value counts), else higher ones (the greatest)
    """

    columns: tuple[int, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    below: bool

    @classmethod
    def of(cls, layout: ObservationLayout, features: Sequence[str], critical_when: str) -> ObservedCriticality:
        """The criticality of ``features`` of ``layout`` (``critical_when`` as :class:`D2RLStyle` takes it).

        :raise ValueError: a feature the layout does not have
        """
        missing = [name for name in features if name not in layout.names]
        if missing:
            raise ValueError(
                f"the env's observation has no feature {missing} for the criticality; its features: "
                f"{', '.join(layout.names)}; set criticality_features to some of them"
            )
        columns = tuple(layout.index(name) for name in features)
        return cls(
            columns,
            tuple(float(layout.low[i]) for i in columns),
            tuple(float(layout.high[i]) for i in columns),
            critical_when == "below",
        )

    def values(self, observations: NDArray[np.floating]) -> NDArray[np.float64]:
        """Criticality of normalised observations (n, D) -> (n,) [feature unit]."""
        low, high = np.asarray(self.low), np.asarray(self.high)
        raw = (np.asarray(observations, dtype=np.float64)[:, list(self.columns)] + 1.0) * (high - low) / 2.0 + low
        return raw.min(axis=1) if self.below else raw.max(axis=1)

    def critical(self, observations: NDArray[np.floating], threshold: float) -> NDArray[np.bool_]:
        """Whether each observation (n, D) is critical: criticality <= ``threshold`` if ``below``, else >=."""
        values = self.values(observations)
        return values <= threshold if self.below else values >= threshold


def observation_layout(env: VecEnv) -> ObservationLayout:
    """The observation layout of ``env``'s first sub-env (``observation_layout``, or its ``task.layout`` for the
    parallel envs).

    :raise ValueError: the env declares none
    """
    for attribute in ("observation_layout", "task"):
        try:
            value = env.get_attr(attribute, indices=[0])[0]
        except AttributeError:
            continue
        layout = value if attribute == "observation_layout" else getattr(value, "layout", None)
        if isinstance(layout, ObservationLayout):
            return layout
    raise ValueError(
        "D2RLStyle reads the criticality from named observation features, but the env declares no "
        "observation_layout (an ObservationLayout)"
    )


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


class _ReconnectingSink(TransitionSink):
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
        starts = model.is_critical(obs) & active
        model.n_critical_steps += int(starts.sum())
        model.n_steps_seen += int(active.sum())
        pending["obs"][starts] = obs[starts]
        pending["action"][starts] = action[starts]
        pending["reward"][starts] = 0.0
        pending["discount"][starts] = 1.0
        pending["open"] |= starts
        open_ = pending["open"] & active
        pending["reward"][open_] += pending["discount"][open_] * reward[open_]
        pending["discount"][open_] *= model.gamma
        done = np.asarray(done, dtype=bool)
        close = open_ & (done | model.is_critical(next_obs))  # next_obs: the final observation where done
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


class D2RLStyle(DRL):
    """D2RL-style dense learning on the DRL (TD3) base: learn only from critical states.

    See the module docstring for the criticality, its calibration, the default controller and the reconnection of
    critical states. No gradient step is taken while the buffer holds no reconnected transition. :meth:`predict` is
    the behaviour executed in training: the learned policy at critical observations, the default controller at the
    others.

    Defaults (``hyperparams/d2rl-style.yml`` sets the road's), calibrated by
    ``python benchmarks/calibrate_d2rl_threshold.py`` (about 70 s on one core) to mark about 10 % of the default
    controller's steps as critical on training seeds:

    * ``eadrl/SeaEncounter-v0``, LOS, seeds 0-49 (7927 steps): ``target0_collision_risk >= 0.92`` marks 9.6 %
      (0.2: 87.3 %, 0.8: 23.8 %, 0.9: 11.7 %, 0.95: 6.7 %);
    * ``eadrl/RoadAdverse-v0`` (``action_mode="lane"``, ``decision_interval_s=0.2``), keep-lane, seeds 0-19 (6758
      steps): the least TTC of lead, crossing, oncoming and following conflicts ``<= 6.5 s`` marks 9.9 % (3 s:
      4.5 %, 9.99 s: 14.0 %; SUMO's own driver: 8.8 % at 6.5 s).

    DRL parameters as :class:`~eadrl.algorithms.drl.drl.DRL` (``replay_buffer_class`` must be a
    :class:`ReconnectedReplayBuffer` (sub)class; ``n_steps`` must be 1 -- the reconnection sets the horizon; the env
    may not be a ``VecNormalize``: the criticality and the default controller read the env's own observations).

    :param criticality_features: name(s) of observation features (the env's ``observation_layout``) whose most
        critical raw value is the criticality
    :param critical_when: ``"above"``: the greatest value counts, critical at or above the threshold (a risk
        index); ``"below"``: the least counts, critical at or below it (a time to collision)
    :param criticality_threshold: the threshold, in the features' raw unit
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
        deployed_actor_tau: float = 0.0,
        replay_buffer_class: type[ReplayBuffer] | None = ReconnectedReplayBuffer,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        n_steps: int = 1,
        policy_delay: int = 2,
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        criticality_features: str | Sequence[str] = SEA_CRITICALITY_FEATURES,
        critical_when: str = "above",
        criticality_threshold: float = SEA_CRITICALITY_THRESHOLD,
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
        features = (criticality_features,) if isinstance(criticality_features, str) else tuple(criticality_features)
        if not features or not all(isinstance(f, str) and f for f in features):
            raise ValueError(
                f"criticality_features must be a non-empty str or a sequence of them, got {criticality_features!r}"
            )
        if critical_when not in CRITICAL_WHEN:
            raise ValueError(f"critical_when must be one of {CRITICAL_WHEN}, got {critical_when!r}")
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
            deployed_actor_tau=deployed_actor_tau,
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
        if self._vec_normalize_env is not None:
            raise ValueError("D2RLStyle reads the criticality from the env's own observations: VecNormalize is not supported")
        self.criticality_features = features
        self.critical_when = critical_when
        self.criticality_threshold = float(criticality_threshold)
        self.default_controller = default_controller
        #: the criticality of the env's observations (set up from the env; saved with the model)
        self.observed_criticality: ObservedCriticality | None = None
        #: steps at which the learner acted / all steps (for the log)
        self.n_critical_steps = 0
        self.n_steps_seen = 0
        # Per-rollout state (not saved): the transitions left open at critical states.
        self._pending: dict[str, np.ndarray] = {}
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.env is not None:  # loaded without an env, the saved criticality stays
            layout = observation_layout(self.env)
            self.observed_criticality = ObservedCriticality.of(layout, self.criticality_features, self.critical_when)

    @property
    def reconnected_buffer(self) -> ReconnectedReplayBuffer:
        if not isinstance(self.replay_buffer, ReconnectedReplayBuffer):
            kind = type(self.replay_buffer).__name__
            raise ValueError(f"D2RLStyle's replay buffer must be a ReconnectedReplayBuffer, got {kind}")
        return self.replay_buffer

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_pending"]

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

    # ------------------------------------------------------------------ criticality, default controller, behaviour

    def _observed(self) -> ObservedCriticality:
        if self.observed_criticality is None:
            raise ValueError("D2RLStyle has no criticality yet: it is set up from the env (create or load it with one)")
        return self.observed_criticality

    def criticality(self, observations: NDArray[np.floating]) -> NDArray[np.float64]:
        """Criticality of observations (n, D) as the env emits them -> (n,) [the features' raw unit]."""
        return self._observed().values(observations)

    def is_critical(self, observations: NDArray[np.floating]) -> NDArray[np.bool_]:
        """Critical flag per observation (n, D) as the env emits them."""
        return self._observed().critical(observations, self.criticality_threshold)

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

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """The behaviour D2RL-style executes: the learned policy at critical observations, the default controller
        at the others (TD3's actor is deterministic; exploration noise is added in training only).

        :param observation: one observation (D,) or a batch (n, D), as the env emits them
        :return: env actions (A,) or (n, A), and the (unused) state
        """
        actions, state = super().predict(observation, state, episode_start, deterministic)
        obs = np.asarray(observation)
        batch = obs.reshape(-1, obs.shape[-1])
        calm = ~self.is_critical(batch)
        if calm.any():
            rows = np.array(actions).reshape(len(batch), -1)
            rows[calm] = self.default_actions(batch)[calm]
            actions = rows.reshape(np.shape(actions))
        return actions, state

    # ------------------------------------------------------------------ rollout hooks

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> Any:
        """SB3's set-up; transitions left open by an earlier rollout are dropped when the env is reset."""
        before = self._last_obs
        result = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)
        if self._last_obs is not before or not self._pending:
            assert isinstance(self.observation_space, spaces.Box)
            n_envs, obs_dim, action_dim = self.n_envs, self.observation_space.shape[0], get_action_dim(self.action_space)
            self._pending = {
                "obs": np.zeros((n_envs, obs_dim), dtype=self.observation_space.dtype),
                "action": np.zeros((n_envs, action_dim), dtype=np.float32),
                "reward": np.zeros(n_envs),
                "discount": np.ones(n_envs),
                "open": np.zeros(n_envs, dtype=bool),
            }
        return result

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        obs = cast(np.ndarray, self._last_obs)
        calm = ~self.is_critical(obs)
        if calm.any():
            default = self.default_actions(obs)
            action[calm] = default[calm]
            buffer_action[calm] = self.policy.scale_action(default)[calm]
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
        self._store_transition_in(_ReconnectingSink(self), buffer_action, new_obs, reward, dones, infos)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if self.reconnected_buffer.size() == 0:
            return  # no critical state reached yet
        super().train(gradient_steps, batch_size)

    def dump_logs(self) -> None:
        """Record the share of critical steps, then write the logs as TD3 does."""
        self.logger.record("d2rl/critical_fraction", self.n_critical_steps / max(self.n_steps_seen, 1))
        self.logger.record("d2rl/buffer_size", self.reconnected_buffer.size())
        super().dump_logs()
