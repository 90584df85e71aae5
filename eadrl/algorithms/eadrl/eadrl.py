"""EADRL (elastic adaptive deep reinforcement learning) and its DRL baseline, built on SB3's TD3.

Paper: Zhao, Ma, Zhu, Hu & Yan, "Stable training via elastic adaptive deep reinforcement learning for
autonomous navigation of intelligent vehicles", Communications Engineering 3 (2024),
doi 10.1038/s44172-024-00182-8. The original code (Zenodo 10.5281/zenodo.8285875) was not available; every
detail the paper leaves open is marked "our choice" below.

Both classes follow the way SB3's DDPG builds on TD3: the parent constructor runs with
``_init_setup_model=False``, TD3's ``train()``, policies, target networks and save format are reused, and EADRL
only overrides the rollout hooks (``_sample_action``, ``_store_transition``, ``_on_step``), wraps ``train`` and
``dump_logs`` for bookkeeping and makes ``predict`` stage-aware. The private hooks' signatures are pinned by
``tests/algorithms/test_sb3_contract.py``.
"""

from __future__ import annotations

import math
from typing import Any, Literal, TypeVar, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule

from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer
from eadrl.algorithms.common.classifier import ObservedBehaviourClassifier, declared_partition
from eadrl.algorithms.common.policies import TD3Policy
from eadrl.algorithms.drl.drl import DRL, check_finite

SelfEADRL = TypeVar("SelfEADRL", bound="EADRL")

StatePartitionMode = Literal["auto", "declared", "learned"]
_STATE_PARTITION_MODES = ("auto", "declared", "learned")

#: the reason ``EADRL.switch_reason`` gives for each way the function learning stage can end
SWITCH_REASONS = {
    "settled": "the pool stopped gaining entries and the critic loss settled",
    "max_steps": "max_function_learning_steps reached",
    "no_function_learning": "max_function_learning_steps is 0",
}


class _ClassicTransitionSink:
    """Stands in for the replay buffer in TD3's ``_store_transition`` during the function learning stage.

    SB3 hands it the transition after its own terminal-observation and VecNormalize handling; it classifies the
    next observations and folds the classic transitions into the pool's table.
    """

    def __init__(self, model: EADRL) -> None:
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
        classifier, pool = model.classifier, model.pool
        assert classifier is not None and model._state_ids is not None and model._action_ids is not None
        assert model._classic_states is not None
        active = np.array([info.get("active", True) for info in infos], dtype=bool)
        next_ids = classifier.observe_states(next_obs, update=active)
        pool.add_classic(
            state_ids=model._state_ids,
            action_ids=model._action_ids,
            obs=model._classic_states,
            action=action,
            reward=reward,
            next_state_ids=next_ids,
            next_obs=classifier.classic_states(next_ids, next_obs),
            done=done,
            infos=infos,
        )
        model._next_state_ids = next_ids


class EADRL(DRL):
    """Elastic adaptive DRL: a function learning stage on classic behaviours, then TD3 on raw observations.

    **Function learning stage (stage 1).** The observed-behaviour classifier
    (:class:`~eadrl.algorithms.common.classifier.ObservedBehaviourClassifier`) maps each observation to its state sub-space;
    the actor acts on that sub-space's classic state; the action (plus ``function_learning_noise_std`` Gaussian
    noise, our choice: the paper names no exploration here, and without it a deterministic actor would try one
    action per classic state) is replaced by the classic action of its action sub-space, which the env executes.
    (classic state, classic action, reward, next classic state, done) is folded into the classic-behaviour pool
    (:class:`~eadrl.algorithms.common.classic_buffer.ClassicBehaviourReplayBuffer`, one entry per sub-space pair) and TD3
    trains on the pool only. Before ``learning_starts`` the actions are uniform random, snapped likewise. In this
    stage ``predict`` returns the classic action of the observation's classic state (what the agent executes).

    **Elastic switch** (our rule; the paper gives none). Stage 1 is cut into windows of ``switch_window_steps``
    steps. At the end of a window, from ``min_function_learning_steps`` on, the run switches when the pool grew by
    at most ``pool_growth_tolerance`` (relative) during the window and the mean critic loss changed by at most
    ``critic_loss_tolerance`` (relative) from the previous window; at ``max_function_learning_steps`` it switches
    regardless. ``switch_step`` and ``switch_reason`` (a key of :data:`SWITCH_REASONS`) are saved with the model,
    so a loaded model resumes in its stage; the stage never goes back.

    **Optimisation learning stage (stage 2).** Plain TD3 on the same networks: raw observations, Gaussian action
    noise (``action_noise``, default N(0, ``exploration_noise_std``)), ordinary transitions in the pool's ring; the
    classifier no longer acts. ``classic_mix_fraction`` of each batch is still drawn from the classic table.

    **Defaults chosen by measurement** (our choices; rerun with ``python benchmarks/sweep_eadrl_defaults.py --out
    runs/eadrl_defaults.jsonl``, about 50 CPU-minutes, which prints the table these numbers come from; Pendulum-v1,
    20k steps, ``net_arch=[64, 64]``, 5k steps of stage 1, seeds 0-2, evaluation = 10 deterministic episodes at the
    end, mean +- sd over seeds; DRL for reference: -146 +- 21, std of the training-episode returns over steps
    10k-20k 119): ``state_radius`` 0.1 (-149 +- 23, std 170; 0.2 gave only ~60 classic states and -217 +- 49);
    ``function_learning_noise_std`` 0.1 (0: -161 +- 30; 0.3: -315 +- 237); ``classic_mix_fraction`` 0.1 (std 120,
    the lowest, at -164 +- 34; 0: std 170 at -149 +- 23; 0.25: std 256 at -184 +- 48) -- the paper's aim is stage-2
    stability, and the difference in final return is within the seed spread. Three seeds separate 0.25 and 0.3 from
    the rest, not 0 from 0.1. With the switch rule at its defaults (windows of 1000 steps, growth <= 2 %, loss
    change <= 10 %, min 2000) stage 1 ended at 8k, 9k and 11k steps ("settled"; the pool had stopped growing and the
    rising critic loss slowed down) and the runs ended at -209, -563, -396: on Pendulum stage 1 does not pay for its
    steps at a 20k budget, so give ``max_function_learning_steps`` a small share of short budgets (5k was the best
    we measured at 20k).

    Logged (besides TD3's ``train/*``): ``eadrl/stage``, ``eadrl/n_classic_states``, ``eadrl/n_classic_actions``,
    ``eadrl/pool_size``, ``eadrl/pool_growth`` (entries added since the previous dump),
    ``eadrl/compression_ratio`` (raw transitions per entry), ``eadrl/window_pool_growth`` and
    ``eadrl/window_critic_loss_change`` (the switch criteria), ``eadrl/switch_step``, ``eadrl/switch_reason``,
    and losses per stage as ``function_learning/{critic,actor}_loss`` and ``optimisation_learning/...``.

    Continue training with ``learn(..., reset_num_timesteps=False)`` (with ``True`` the step count restarts, the
    stage does not). The pool is not part of the zip: use ``save_replay_buffer``/``load_replay_buffer``.

    DRL parameters as :class:`DRL` (``replay_buffer_class`` must be a
    :class:`~eadrl.algorithms.common.classic_buffer.ClassicBehaviourReplayBuffer`; ``n_steps`` must be 1).

    :param state_partition: ``"auto"`` (the env's declared behaviour partition if it has one, else learned),
        ``"declared"`` (require one) or ``"learned"`` (ignore any)
    :param n_action_bins: classic actions per action dimension (grid points including the bounds)
    :param state_radius: learned sub-spaces: RMS distance per standardised feature that joins a classic state
    :param max_classic_states: learned sub-spaces: most classic states
    :param function_learning_noise_std: std of the Gaussian noise added to the scaled action before snapping
    :param min_function_learning_steps: earliest switch [env steps]
    :param max_function_learning_steps: latest switch [env steps] (0: no function learning stage)
    :param switch_window_steps: length of a switch window [env steps]
    :param pool_growth_tolerance: largest relative pool growth per window that counts as "no new sub-spaces"
    :param critic_loss_tolerance: largest relative change of the window-mean critic loss that counts as settled
    :param classic_mix_fraction: fraction of each stage-2 batch drawn from the classic table
    :param _init_setup_model: whether to build the networks at creation
    """

    classifier: ObservedBehaviourClassifier | None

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
        replay_buffer_class: type[ReplayBuffer] | None = ClassicBehaviourReplayBuffer,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        policy_delay: int = 2,
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        state_partition: StatePartitionMode = "auto",
        n_action_bins: int | tuple[int, ...] = 5,
        state_radius: float = 0.1,
        max_classic_states: int = 512,
        function_learning_noise_std: float = 0.1,
        min_function_learning_steps: int = 2_000,
        max_function_learning_steps: int = 20_000,
        switch_window_steps: int = 1_000,
        pool_growth_tolerance: float = 0.02,
        critic_loss_tolerance: float = 0.1,
        classic_mix_fraction: float = 0.1,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if replay_buffer_class is None or not (
            isinstance(replay_buffer_class, type) and issubclass(replay_buffer_class, ClassicBehaviourReplayBuffer)
        ):
            raise ValueError(
                f"EADRL needs a ClassicBehaviourReplayBuffer (sub)class, got replay_buffer_class={replay_buffer_class}"
            )
        if n_steps != 1:
            raise ValueError(f"EADRL stores one-step classic transitions: n_steps must be 1, got {n_steps}")
        if state_partition not in _STATE_PARTITION_MODES:
            raise ValueError(f"state_partition must be one of {_STATE_PARTITION_MODES}, got {state_partition!r}")
        for name, value in [
            ("min_function_learning_steps", min_function_learning_steps),
            ("max_function_learning_steps", max_function_learning_steps),
            ("switch_window_steps", switch_window_steps),
        ]:
            smallest = 1 if name == "switch_window_steps" else 0
            if not isinstance(value, int | np.integer) or value < smallest:
                raise ValueError(f"{name} must be an int of at least {smallest}, got {value!r}")
        if min_function_learning_steps > max_function_learning_steps:
            raise ValueError(
                f"min_function_learning_steps ({min_function_learning_steps}) must not exceed "
                f"max_function_learning_steps ({max_function_learning_steps})"
            )
        if not (isinstance(state_radius, int | float) and math.isfinite(state_radius) and state_radius > 0):
            raise ValueError(f"state_radius must be a positive finite number, got {state_radius!r}")
        if not isinstance(max_classic_states, int | np.integer) or max_classic_states < 1:
            raise ValueError(f"max_classic_states must be an int of at least 1, got {max_classic_states!r}")
        check_finite("function_learning_noise_std", function_learning_noise_std, 0.0)
        check_finite("pool_growth_tolerance", pool_growth_tolerance, 0.0)
        check_finite("critic_loss_tolerance", critic_loss_tolerance, 0.0)
        check_finite("classic_mix_fraction", classic_mix_fraction, 0.0, 1.0)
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
            optimize_memory_usage=optimize_memory_usage,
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
        self.state_partition: StatePartitionMode = state_partition
        self.n_action_bins = n_action_bins
        self.state_radius = float(state_radius)
        self.max_classic_states = int(max_classic_states)
        self.function_learning_noise_std = float(function_learning_noise_std)
        self.min_function_learning_steps = int(min_function_learning_steps)
        self.max_function_learning_steps = int(max_function_learning_steps)
        self.switch_window_steps = int(switch_window_steps)
        self.pool_growth_tolerance = float(pool_growth_tolerance)
        self.critic_loss_tolerance = float(critic_loss_tolerance)
        self.classic_mix_fraction = float(classic_mix_fraction)
        self.classifier = None
        #: env step at which the optimisation stage began (None: still in the function learning stage)
        self.switch_step: int | None = None
        #: key of SWITCH_REASONS (None before the switch)
        self.switch_reason: str | None = None
        self.window_pool_growth = math.inf
        self.window_critic_loss_change = math.inf
        self._reset_switch_window()
        self._pool_size_at_dump = 0
        # Per-step caches (not saved): sub-spaces of the current observations and of the executed actions.
        self._state_ids: np.ndarray | None = None
        self._state_ids_of: np.ndarray | None = None
        self._classic_states: np.ndarray | None = None
        self._action_ids: np.ndarray | None = None
        self._next_state_ids: np.ndarray | None = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ set-up and state

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.classifier is None:  # a loaded model keeps its classifier
            self.classifier = self._build_classifier()
        if self.switch_step is None and self.max_function_learning_steps == 0:
            self._switch("no_function_learning")

    def _build_classifier(self) -> ObservedBehaviourClassifier:
        partition = None if self.state_partition == "learned" else declared_partition(self.env)
        if self.state_partition == "declared" and partition is None:
            raise ValueError("state_partition='declared' but the env declares no behaviour_partition")
        assert isinstance(self.observation_space, spaces.Box)
        return ObservedBehaviourClassifier(
            self.observation_space,
            get_action_dim(self.action_space),
            partition=partition,
            n_action_bins=self.n_action_bins,
            state_radius=self.state_radius,
            max_classic_states=self.max_classic_states,
        )

    @property
    def stage(self) -> int:
        """1 (function learning) or 2 (optimisation learning)."""
        return 1 if self.switch_step is None else 2

    @property
    def pool(self) -> ClassicBehaviourReplayBuffer:
        """The classic-behaviour pool (the replay buffer)."""
        if not isinstance(self.replay_buffer, ClassicBehaviourReplayBuffer):
            kind = type(self.replay_buffer).__name__
            raise ValueError(f"EADRL's replay buffer must be a ClassicBehaviourReplayBuffer, got {kind}")
        return self.replay_buffer

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_state_ids",
            "_state_ids_of",
            "_classic_states",
            "_action_ids",
            "_next_state_ids",
        ]

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """Load the pool saved by :meth:`save_replay_buffer` (table and ring)."""
        super().load_replay_buffer(path, truncate_last_traj)
        _ = self.pool  # raises if it is not a classic pool

    def learn(
        self: SelfEADRL,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "EADRL",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfEADRL:
        if reset_num_timesteps:
            self._reset_switch_window()  # window bookkeeping follows the step count
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    # ------------------------------------------------------------------ acting

    def _classifier_obs(self) -> np.ndarray:
        """Current observations as the env emitted them (before VecNormalize)."""
        obs = self._last_original_obs if self._vec_normalize_env is not None else self._last_obs
        assert isinstance(obs, np.ndarray), "EADRL needs flat Box observations"
        return obs

    def _policy_obs(self, classic_states: np.ndarray) -> np.ndarray:
        """Classic states as the policy sees observations (normalised under VecNormalize)."""
        if self._vec_normalize_env is not None:
            return cast(np.ndarray, self._vec_normalize_env.normalize_obs(classic_states))
        return classic_states

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        if self.stage == 2:
            return super()._sample_action(learning_starts, action_noise, n_envs)
        assert self.classifier is not None
        obs = self._classifier_obs()
        if self._state_ids is None or self._state_ids_of is not self._last_obs:  # first step of a rollout after reset
            self._state_ids = self.classifier.observe_states(obs)
            self._state_ids_of = self._last_obs  # type: ignore[assignment]
        self._classic_states = classic_states = self.classifier.classic_states(self._state_ids, obs)
        if self.num_timesteps < learning_starts:
            scaled = self.policy.scale_action(np.array([self.action_space.sample() for _ in range(n_envs)]))
        else:
            actions, _ = self.policy.predict(self._policy_obs(classic_states), deterministic=True)
            scaled = self.policy.scale_action(actions)
            if self.function_learning_noise_std > 0:
                scaled = np.clip(scaled + np.random.normal(0.0, self.function_learning_noise_std, scaled.shape), -1.0, 1.0)
        self._action_ids = self.classifier.observe_actions(scaled)
        buffer_action = self.classifier.classic_actions(self._action_ids)
        return self.policy.unscale_action(buffer_action), buffer_action

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        if self.stage == 2:
            super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
            return
        assert self.classifier is not None
        sink = cast(ReplayBuffer, _ClassicTransitionSink(self))
        super()._store_transition(sink, buffer_action, new_obs, reward, dones, infos)
        # The next observations become the current ones; envs that ended were reset and start in a new state.
        assert self._next_state_ids is not None
        ids = self._next_state_ids.copy()
        if np.any(dones):
            ids[dones] = self.classifier.observe_states(self._classifier_obs()[dones])
        self._state_ids, self._state_ids_of = ids, self._last_obs  # type: ignore[assignment]

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """TD3's ``predict`` in stage 2; in stage 1 the classic action of the observation's classic state.

        Stage 1 does not change the classifier (an observation in no known sub-space is its own classic state).
        """
        if self.stage == 2 or self.classifier is None:
            return super().predict(observation, state, episode_start, deterministic)
        if isinstance(observation, dict):
            raise ValueError("EADRL predicts from flat Box observations, got a dict")
        obs = np.asarray(observation)
        batch = obs.reshape(-1, obs.shape[-1])
        raw = (
            cast(np.ndarray, self._vec_normalize_env.unnormalize_obs(batch)) if self._vec_normalize_env is not None else batch
        )
        classic_states = self.classifier.classic_states(self.classifier.classify_states(raw), raw)
        actions, _ = self.policy.predict(self._policy_obs(classic_states), deterministic=deterministic)
        snapped = self.classifier.classic_actions(self.classifier.classify_actions(self.policy.scale_action(actions)))
        unscaled = self.policy.unscale_action(snapped)
        return (unscaled if obs.ndim > 1 else unscaled[0]), state

    # ------------------------------------------------------------------ training, switch and logging

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        pool = self.pool
        stage = self.stage
        pool.classic_fraction = 1.0 if stage == 1 else self.classic_mix_fraction
        updates_before = self._n_updates
        super().train(gradient_steps, batch_size)
        prefix = "function_learning" if stage == 1 else "optimisation_learning"
        critic_loss = float(self.logger.name_to_value["train/critic_loss"])
        self.logger.record_mean(f"{prefix}/critic_loss", critic_loss)
        if self._n_updates // self.policy_delay > updates_before // self.policy_delay:  # the actor was updated
            self.logger.record_mean(f"{prefix}/actor_loss", float(self.logger.name_to_value["train/actor_loss"]))
        if stage == 1:
            self._window_loss_sum += critic_loss
            self._window_loss_count += 1

    def _reset_switch_window(self) -> None:
        self._window_start_step = getattr(self, "num_timesteps", 0)
        self._window_start_pool_size = 0
        self._window_loss_sum = 0.0
        self._window_loss_count = 0
        self._previous_window_loss: float | None = None

    def _on_step(self) -> None:
        super()._on_step()
        if self.switch_step is not None:
            return
        if self.num_timesteps - self._window_start_step >= self.switch_window_steps:
            if self._close_switch_window():
                self._switch("settled")
                return
        if self.num_timesteps >= self.max_function_learning_steps:
            self._switch("max_steps")

    def _close_switch_window(self) -> bool:
        """End a switch window: update the criteria and say whether they are met."""
        size = self.pool.n_classic_entries
        self.window_pool_growth = (size - self._window_start_pool_size) / max(self._window_start_pool_size, 1)
        loss = self._window_loss_sum / self._window_loss_count if self._window_loss_count else None
        previous = self._previous_window_loss
        if loss is not None and previous is not None:
            self.window_critic_loss_change = abs(loss - previous) / max(abs(previous), 1e-8)
        else:
            self.window_critic_loss_change = math.inf
        self._window_start_step = self.num_timesteps
        self._window_start_pool_size = size
        self._window_loss_sum, self._window_loss_count = 0.0, 0
        self._previous_window_loss = loss
        return (
            self.num_timesteps >= self.min_function_learning_steps
            and self.window_pool_growth <= self.pool_growth_tolerance
            and self.window_critic_loss_change <= self.critic_loss_tolerance
        )

    def _switch(self, reason: str) -> None:
        """Enter the optimisation learning stage."""
        self.switch_step = self.num_timesteps
        self.switch_reason = reason
        self._state_ids = self._state_ids_of = self._classic_states = self._action_ids = self._next_state_ids = None
        if self.replay_buffer is not None:
            self.pool.classic_fraction = self.classic_mix_fraction
        if getattr(self, "_logger", None) is not None:  # not yet configured when switching in _setup_model
            self.logger.record("eadrl/switch_step", self.switch_step)
            self.logger.record("eadrl/switch_reason", reason)
        if self.verbose >= 1:
            print(f"EADRL: optimisation learning stage from step {self.switch_step} ({SWITCH_REASONS[reason]})")

    def dump_logs(self) -> None:
        """Record the EADRL statistics, then write the logs as TD3 does."""
        assert self.classifier is not None
        pool = self.pool
        size = pool.n_classic_entries
        self.logger.record("eadrl/stage", self.stage)
        self.logger.record("eadrl/n_classic_states", self.classifier.n_classic_states)
        self.logger.record("eadrl/n_classic_actions", self.classifier.n_classic_actions)
        self.logger.record("eadrl/pool_size", size)
        self.logger.record("eadrl/pool_growth", size - self._pool_size_at_dump)
        self.logger.record("eadrl/compression_ratio", pool.compression_ratio)
        if self.stage == 1:
            self.logger.record("eadrl/window_pool_growth", self.window_pool_growth)
            self.logger.record("eadrl/window_critic_loss_change", self.window_critic_loss_change)
        else:
            self.logger.record("eadrl/switch_step", self.switch_step)
        self._pool_size_at_dump = size
        super().dump_logs()
