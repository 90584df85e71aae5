"""General DRL, the paper's baseline: TD3 with Gaussian exploration noise and the project's replay buffer."""

from __future__ import annotations

import io
import math
import pathlib
from abc import ABC, abstractmethod
from typing import Any, ClassVar, TypeVar, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise, NormalActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, ReplayBufferSamples, Schedule
from stable_baselines3.common.utils import get_parameters_by_name, polyak_update
from stable_baselines3.td3.td3 import TD3
from torch.nn import functional as F

from eadrl.algorithms.common.buffers import ActiveTransitionReplayBuffer
from eadrl.algorithms.common.legacy import register_legacy_modules
from eadrl.algorithms.common.policies import MlpPolicy, TD3Policy

SelfDRL = TypeVar("SelfDRL", bound="DRL")


class TransitionSink(ABC):
    """Takes the replay buffer's place in TD3's ``_store_transition`` (:meth:`DRL._store_transition_in`).

    SB3 hands it each step's transitions after its own terminal-observation and VecNormalize handling, with
    ReplayBuffer.add's arguments; EADRL and D2RL-style store them their own way.
    """

    @abstractmethod
    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Take one step's transitions (one per env)."""


def check_finite(name: str, value: float, low: float, high: float = math.inf) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite number in [low, high]."""
    if not (isinstance(value, int | float) and math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name} must be a finite number in [{low}, {high}], got {value!r}")


class DRL(TD3):
    """General DRL, the paper's baseline: TD3 with Gaussian exploration noise, the networks and settings of EADRL.

    It differs from SB3's TD3 only by its defaults: exploration noise N(0, ``exploration_noise_std``) on the
    scaled action when ``action_noise`` is None (TD3's default is no noise at all; 0.1 is rl-zoo3's TD3 setting
    for Pendulum and the continuous-control envs) and :class:`~eadrl.algorithms.common.buffers.ActiveTransitionReplayBuffer`
    (identical to ReplayBuffer without ``info["active"]``) so finished vessels of a multi-vessel VecEnv are skipped,
    and by two options, both off by default: a deployed actor (``deployed_actor_tau``) and CAPS's smoothness terms in
    the actor's loss (``temporal_smoothness``, ``spatial_smoothness``).

    TD3 parameters as :class:`stable_baselines3.TD3`: policy, env, learning_rate, buffer_size, learning_starts,
    batch_size, tau, gamma, train_freq, gradient_steps, action_noise, replay_buffer_class, replay_buffer_kwargs,
    optimize_memory_usage, n_steps, policy_delay, target_policy_noise, target_noise_clip, stats_window_size,
    tensorboard_log, policy_kwargs, verbose, seed, device.

    :param exploration_noise_std: std of the Gaussian exploration noise on scaled actions, used when
        ``action_noise`` is None (0 disables it)
    :param deployed_actor_tau: Polyak coefficient per gradient step of the deployed actor, a running average of the
        actor's weights (Nikishin et al. 2018, "Improving stability in deep reinforcement learning with weight
        averaging") that ``predict``, and so the rollouts and every evaluation, act with; 1 / tau gradient steps is
        its time constant. 0, the default, acts with the actor itself, as TD3 does
    :param temporal_smoothness: weight of CAPS's temporal term (Mysore et al. 2021, "Regularizing action policies
        for smooth control with reinforcement learning") in the actor's loss: the batch mean of the squared distance
        between the actor's scaled actions at a transition's observation and at its successor (terminal
        transitions left out). 0, the default, adds nothing
    :param spatial_smoothness: weight of CAPS's spatial term: the batch mean of the squared distance between the
        actor's scaled actions at the observation and at the observation plus Gaussian noise of
        ``smoothness_noise_std`` (0, the default, adds nothing). With either weight above 0 the critic's term of the
        actor's loss is divided by the batch's mean absolute value of Q (as TD3+BC does, Fujimoto & Gu 2021), so
        that the weights do not depend on the reward's scale
    :param smoothness_noise_std: std of that noise, in the policy's input units
    :param _init_setup_model: whether to build the networks at creation
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    policy: TD3Policy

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
        temporal_smoothness: float = 0.0,
        spatial_smoothness: float = 0.0,
        smoothness_noise_std: float = 0.05,
        replay_buffer_class: type[ReplayBuffer] | None = ActiveTransitionReplayBuffer,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        policy_delay: int = 2,
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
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
        check_finite("exploration_noise_std", exploration_noise_std, 0.0)
        check_finite("deployed_actor_tau", deployed_actor_tau, 0.0, 1.0)
        check_finite("temporal_smoothness", temporal_smoothness, 0.0)
        check_finite("spatial_smoothness", spatial_smoothness, 0.0)
        check_finite("smoothness_noise_std", smoothness_noise_std, 0.0)
        self.exploration_noise_std = float(exploration_noise_std)
        self.deployed_actor_tau = float(deployed_actor_tau)
        self.temporal_smoothness = float(temporal_smoothness)
        self.spatial_smoothness = float(spatial_smoothness)
        self.smoothness_noise_std = float(smoothness_noise_std)
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        # Here rather than in __init__: ``load`` builds the model without an env and sets the spaces afterwards.
        if not isinstance(self.observation_space, spaces.Box) or len(self.observation_space.shape) != 1:
            raise ValueError(f"{type(self).__name__} needs a flat Box observation space, got {self.observation_space}")
        if self.action_noise is None and self.exploration_noise_std > 0:
            action_dim = get_action_dim(self.action_space)
            self.action_noise = NormalActionNoise(np.zeros(action_dim), np.full(action_dim, self.exploration_noise_std))
        super()._setup_model()
        if self.deployed_actor_tau > 0:
            self._check_project_policy("deployed_actor_tau")
            deployed = self.policy.add_deployed_actor()
            self._deployed_batch_norm_stats = get_parameters_by_name(deployed, ["running_"])

    def _check_project_policy(self, setting: str) -> None:
        """Raise ``ValueError`` unless the policy is the project's (SB3's own has no deployed or explorer actor)."""
        if not isinstance(self.policy, TD3Policy):
            raise ValueError(
                f"{setting} needs a policy of eadrl.algorithms.common.policies, got {type(self.policy).__name__} "
                f"from {type(self.policy).__module__}"
            )

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_deployed_batch_norm_stats"]  # rebuilt by _setup_model

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """TD3's update (:meth:`_train_networks`), then the deployed actor's average over its gradient steps."""
        self._train_networks(gradient_steps, batch_size)
        deployed = getattr(self.policy, "deployed_actor", None)  # SB3's own policy (models saved before) has none
        if deployed is not None:
            weight = 1.0 - (1.0 - self.deployed_actor_tau) ** gradient_steps
            polyak_update(self.actor.parameters(), deployed.parameters(), weight)
            polyak_update(self.actor_batch_norm_stats, self._deployed_batch_norm_stats, 1.0)

    def _train_networks(self, gradient_steps: int, batch_size: int) -> None:
        """The networks' update of one ``train`` call: TD3's, with the smoothness terms when they are on."""
        if self.smoothing:
            self._train_smoothed(gradient_steps, batch_size)
        else:
            super().train(gradient_steps, batch_size)

    @property
    def smoothing(self) -> bool:
        """Whether the actor's loss has CAPS's smoothness terms (``temporal_smoothness`` or ``spatial_smoothness``)."""
        return self.temporal_smoothness > 0.0 or self.spatial_smoothness > 0.0

    def smoothness_loss(
        self, observations: th.Tensor, next_observations: th.Tensor, dones: th.Tensor, actions: th.Tensor
    ) -> th.Tensor:
        """CAPS's weighted temporal and spatial terms for a batch whose actor actions are ``actions``."""
        loss = actions.new_zeros(())
        if self.temporal_smoothness > 0.0:
            gap = (self.actor(next_observations) - actions).square().sum(dim=1, keepdim=True)
            loss = loss + self.temporal_smoothness * ((1.0 - dones) * gap).mean()
        if self.spatial_smoothness > 0.0:
            noisy = observations + th.randn_like(observations).mul_(self.smoothness_noise_std)
            loss = loss + self.spatial_smoothness * (self.actor(noisy) - actions).square().sum(dim=1).mean()
        return loss

    def _critic_step(self, data: ReplayBufferSamples, next_actions: th.Tensor) -> float:
        """One gradient step of the twin critics toward TD3's clipped double-Q target, the successors acting
        ``next_actions``; returns the critic loss."""
        with th.no_grad():
            next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1).min(dim=1, keepdim=True)[0]
            discounts = data.discounts if data.discounts is not None else self.gamma
            target_q = data.rewards + (1 - data.dones) * discounts * next_q
        critic_loss = sum(F.mse_loss(q, target_q) for q in self.critic(data.observations, data.actions))
        assert isinstance(critic_loss, th.Tensor)
        self.critic.optimizer.zero_grad()
        critic_loss.backward()
        self.critic.optimizer.step()
        return critic_loss.item()

    def _update_targets(self) -> None:
        """TD3's Polyak step of the target critic and actor (batch-norm statistics copied)."""
        polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
        polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
        polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
        polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)

    def _train_smoothed(self, gradient_steps: int, batch_size: int) -> None:
        """SB3's TD3 update with the actor's loss -Q / mean |Q| plus :meth:`smoothness_loss`."""
        assert self.replay_buffer is not None
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses, critic_losses = [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            with th.no_grad():
                noise = th.randn_like(data.actions).mul_(self.target_policy_noise)
                noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)
                next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1.0, 1.0)
            critic_losses.append(self._critic_step(data, next_actions))
            if self._n_updates % self.policy_delay == 0:
                actions = self.actor(data.observations)
                q_policy = self.critic.q1_forward(data.observations, actions)
                actor_loss = -(q_policy / q_policy.abs().mean().detach().clamp_min(1e-6)).mean()
                actor_loss = actor_loss + self.smoothness_loss(data.observations, data.next_observations, data.dones, actions)
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                self._update_targets()
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))
        self.logger.record("train/critic_loss", np.mean(critic_losses))

    @classmethod
    def load(
        cls: type[SelfDRL],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfDRL:
        """SB3's ``load``; models saved before the helpers moved to ``eadrl.algorithms.common`` load too."""
        register_legacy_modules()
        return super().load(
            path, env, device, custom_objects, print_system_info=print_system_info, force_reset=force_reset, **kwargs
        )

    def learn(
        self: SelfDRL,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "DRL",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfDRL:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _store_transition_in(
        self,
        sink: TransitionSink,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """TD3's ``_store_transition`` (terminal observations, VecNormalize, the last observations) into ``sink``."""
        super()._store_transition(cast(ReplayBuffer, sink), buffer_action, new_obs, reward, dones, infos)
