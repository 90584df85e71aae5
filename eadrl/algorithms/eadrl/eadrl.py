"""EADRL (elastic adaptive deep reinforcement learning), built on SB3's TD3.

Paper: Zhao, Ma, Zhu, Hu & Yan, "Stable training via elastic adaptive deep reinforcement learning for
autonomous navigation of intelligent vehicles", Communications Engineering 3 (2024),
doi 10.1038/s44172-024-00182-8. The original code (Zenodo 10.5281/zenodo.8285875) was not available; every
detail the paper leaves open is marked "our choice" below.

The class follows the way SB3's DDPG builds on TD3: the parent constructor runs with ``_init_setup_model=False``,
TD3's policies, target networks, save format and ``train()`` (stage 2) are reused; EADRL overrides the rollout
hooks (``_sample_action``, ``_store_transition``, ``_on_step``, ``_setup_learn``), gives stage 1 its own update on
the classic actions, wraps ``train`` and ``dump_logs`` for bookkeeping and makes ``predict`` stage-aware. The
private hooks' signatures are pinned by ``tests/algorithms/test_sb3_contract.py``.
"""

from __future__ import annotations

import base64
import io
import json
import math
import pathlib
import warnings
import zipfile
from collections import deque
from typing import Any, Literal, TypeVar, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from torch.nn import functional as F

from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer
from eadrl.algorithms.common.classifier import ObservedBehaviourClassifier, declared_manoeuvres, declared_partition
from eadrl.algorithms.common.policies import TD3Policy
from eadrl.algorithms.drl.drl import DRL, TransitionSink, check_finite

SelfEADRL = TypeVar("SelfEADRL", bound="EADRL")

StatePartitionMode = Literal["auto", "declared", "refined", "learned"]
_STATE_PARTITION_MODES = ("auto", "declared", "refined", "learned")
ClassicActionMode = Literal["auto", "declared", "grid"]
_CLASSIC_ACTION_MODES = ("auto", "declared", "grid")
FunctionLearningUpdate = Literal["classic", "td3"]
_FUNCTION_LEARNING_UPDATES = ("classic", "td3")
FunctionLearningInput = Literal["classic_state", "observation"]
_FUNCTION_LEARNING_INPUTS = ("classic_state", "observation")
RegressionTargetState = Literal["observation", "classic_state"]
_REGRESSION_TARGET_STATES = ("observation", "classic_state")

#: the reason ``EADRL.switch_reason`` gives for each way the function learning stage can end
SWITCH_REASONS = {
    "settled": "the pool stopped gaining entries and the critic loss settled",
    "max_steps": "the function learning stage's cap reached",
    "no_function_learning": "max_function_learning_steps is 0",
}


def _has_legacy_classifier(path: str | pathlib.Path | io.BufferedIOBase) -> bool:
    """Whether the model zip at ``path`` pickles its classifier from the old module ``eadrl.common.classifier``."""
    if not isinstance(path, str | pathlib.Path) or not zipfile.is_zipfile(path):
        return False
    with zipfile.ZipFile(path) as archive:
        if "data" not in archive.namelist():
            return False
        entry = json.loads(archive.read("data")).get("classifier")
    if not isinstance(entry, dict) or ":serialized:" not in entry:
        return False
    return b"eadrl.common.classifier" in base64.b64decode(entry[":serialized:"])


def _check_deployment_settings(critic_arbitration: bool, gate_validation: bool, gate_episodes: int) -> None:
    """Raise ``ValueError`` for a non-bool flag, or a validation gate without episodes."""
    for name, flag in (("critic_arbitration", critic_arbitration), ("deployment_gate_validation", gate_validation)):
        if not isinstance(flag, bool):
            raise ValueError(f"{name} must be True or False, got {flag!r}")
    if gate_validation and gate_episodes == 0:
        raise ValueError("deployment_gate_validation needs deployment_gate_episodes > 0 (episodes per judgement)")


def _check_update_settings(function_learning_update: str, final_regression_weight: float, release_explorer: bool) -> None:
    """Raise ``ValueError`` for a bad stage-1 update or release setting (see :class:`EADRL`)."""
    if function_learning_update not in _FUNCTION_LEARNING_UPDATES:
        raise ValueError(
            f"function_learning_update must be one of {_FUNCTION_LEARNING_UPDATES}, got {function_learning_update!r}"
        )
    check_finite("final_regression_weight", final_regression_weight, 0.0, 1.0)
    if final_regression_weight >= 1.0:
        raise ValueError(
            f"final_regression_weight must be below 1 (1 never releases the actor), got {final_regression_weight}"
        )
    if not isinstance(release_explorer, bool):
        raise ValueError(f"release_explorer must be True or False, got {release_explorer!r}")
    for name, used in [("final_regression_weight", final_regression_weight > 0.0), ("release_explorer", release_explorer)]:
        if used and function_learning_update != "classic":
            raise ValueError(
                f"{name} needs function_learning_update='classic' (the 'td3' update has no regression or release), "
                f"got {function_learning_update!r}"
            )


class _BehaviourSink(TransitionSink):
    """Stores each raw transition in the pool with the sub-space ids of its state, action and next state."""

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
        assert model.classifier is not None and model._state_ids is not None and model._action_ids is not None
        active = np.array([info.get("active", True) for info in infos], dtype=bool)
        next_ids = model.classifier.observe_states(next_obs, update=active)
        model.pool.add_behaviours(
            obs, next_obs, action, reward, done, infos, model._state_ids, model._action_ids, next_ids
        )  # fmt: skip
        model._next_state_ids = next_ids


class EADRL(DRL):
    """Elastic adaptive DRL: a function learning stage on classic behaviours, then TD3 on raw observations.

    **Observed-behaviour classifier** (:class:`~eadrl.algorithms.common.classifier.ObservedBehaviourClassifier`).
    It maps every observation to its state sub-space and classic state, and every action to its classic action:
    the env's declared classic manoeuvres (``env.classic_manoeuvres``) or, for an env that declares none, a grid of
    ``n_action_bins`` per dimension. It classifies every transition of both stages.

    **Function learning stage (stage 1).** The actor acts on the observation's classic state (or, with
    ``function_learning_acts_on="observation"``, on the observation itself, the input it acts on after the switch);
    its action (plus ``function_learning_noise_std`` Gaussian noise, our choice: the paper names no exploration
    here, and without it a deterministic actor would try one action per classic state) is replaced by the nearest
    classic action, which the env executes. Before ``learning_starts`` the actions are uniform random, snapped
    likewise. Every raw transition is kept in the pool
    (:class:`~eadrl.algorithms.common.classic_buffer.ClassicBehaviourReplayBuffer`) with its sub-space ids; TD3
    trains on batches of which ``function_learning_classic_fraction`` are classic views (classic states and actions,
    one per (state, action) sub-space pair by sampling weights) and the rest raw rows, so the networks know raw
    observations at the switch. ``predict`` returns the classic action the agent executes (without the noise).

    **Stage-1 update** (our choice; ``function_learning_update="classic"``). Stage 1's data hold the classic
    actions only, so TD3's own update bootstraps on, and climbs the critic towards, actions the critic never saw
    (extrapolation error; on the sea one stage-1 run's critic loss rose to ~290, RESULTS.md "Training
    stability"). Instead the critic bootstraps on the target actor's noisy action snapped to the nearest
    classic action (the action stage 1 would execute), with TD3's twin-critic minimum, and the actor regresses onto
    the classic action its first critic values most in each batch state; ``"td3"`` keeps TD3's update (the study's
    first runs). Over the ``actor_release_steps`` after the switch the critic takes TD3's targets (stage 2 executes
    continuous actions) and the actor's loss moves linearly from that regression to TD3's (normalised by the batch's
    mean |Q|, as in TD3+BC, Fujimoto & Gu 2021), so that the actor leaves the manoeuvres only as fast as the critic
    learns the actions around them; then TD3's update takes over. (With ``actor_release_steps=0`` the evaluated sea
    policy of seed 0 fell from ~100 to ~15 within 3,000 steps of the switch, RESULTS.md.) With
    ``final_regression_weight`` w > 0 the release stops at a loss of w times the regression plus (1 - w) times TD3's
    normalised loss and stays there, a permanent pull towards the critic's best manoeuvre in the manner of
    TD3+BC's behaviour-cloning term (its alpha = 2.5 is w = 1 / 3.5 = 0.29). With ``release_explorer`` the rollouts
    of the release act with a second actor, the explorer: a copy of the actor at the switch trained on TD3's loss
    alone, so that the critic sees where the actor will go once it is free before the actor (which ``predict`` and
    every evaluation use) gets there; after the release the actor acts again.

    **Elastic switch** (our rule; the paper gives none). Stage 1 is cut into windows of ``switch_window_steps``
    steps. At the end of a window, from ``min_function_learning_steps`` on, the run switches when the pool's number
    of distinct pairs grew by at most ``pool_growth_tolerance`` (relative) during the window and the mean critic
    loss changed by at most ``critic_loss_tolerance`` (relative) from the previous window; at the cap it switches
    regardless. The cap is ``max_function_learning_steps``, or, when that is None, ``function_learning_share`` of
    the ``total_timesteps`` of ``learn`` (the earliest switch is then at most the cap). ``switch_step`` and
    ``switch_reason`` (a key of :data:`SWITCH_REASONS`) are saved with the model; the stage never goes back.

    **Hand-off.** With ``handoff_steps`` = 0 the switch is hard. Otherwise, over the ``handoff_steps`` steps after
    the switch, each env step executes the classic behaviour with a probability falling linearly from 1 to 0 (TD3's
    noisy action otherwise), and the classic share of the batches falls linearly from
    ``function_learning_classic_fraction`` to ``classic_mix_fraction``.

    **Optimisation learning stage (stage 2).** Plain TD3 on the same networks and the same pool: raw observations,
    Gaussian action noise (``action_noise``, default N(0, ``exploration_noise_std``)); ``classic_mix_fraction`` of
    each batch are still classic views. With ``critic_arbitration`` (our choice, off by default) the policy that acts
    and ``predict`` is the critics' pick among the actor's action and the classic actions (the higher of their twin
    critics' minimum Q at the observation; the actor's on a tie), so that a classic manoeuvre stays in use wherever
    the critic values it above the actor's action, as the Q-filter of Nair et al. (2018) keeps a demonstration; the
    exploration noise is added to the pick.

    **Deployment gate** (our choice, off by default). With ``deployment_gate_episodes`` = K > 0, ``predict`` keeps
    deploying stage 1's policy after the switch (a frozen copy of the network that acted in stage 1, on the classic
    states, its actions snapped) until stage 2's policy has done as well in training: the gate is open while the
    mean return of the last K training episodes that ended after the switch is at least that of the last K that
    ended before it (with fewer than K ended since the switch, it is closed; with none ended before it, open from
    the switch on). It is checked at every episode end, so it can close again. The rollouts always act with stage
    2's policy, so that its training episodes measure it; only ``predict`` (evaluation, deployment) is gated. This
    is safe policy improvement's rule -- deploy a new policy only once it is not worse than the one it replaces --
    judged on training returns (the env's ``Monitor`` statistics), never on evaluation episodes. Training returns
    carry the exploration noise, which costs stage 2's continuous actions more than stage 1's snapped ones; with
    ``deployment_gate_validation`` the gate is instead judged on K validation episodes of both deterministic policies
    on the same starts by :class:`~eadrl.evaluation.callback.DeploymentGateCallback` (which ``eadrl compare`` adds;
    without it the gate stays closed), closed from the switch until its first judgement.

    **Defaults** (our choices). ``state_radius`` 0.1, ``function_learning_noise_std`` 0.1 and
    ``classic_mix_fraction`` 0.1 were chosen on Pendulum-v1 with the earlier pool (one table entry per sub-space
    pair, no raw stage-1 data; the sweep, ``benchmarks/sweep_eadrl_defaults.py``, went with it and is in the git
    history); ``function_learning_classic_fraction`` 0.5 is an even mix, unmeasured; the partition mode, by
    ``benchmarks/classic_states.py``; ``actor_release_steps`` None (as long as stage 1) from training runs on the
    sea's seed 0 with the protocol's validation episodes (never a suite's). The study of RESULTS.md ("Training
    stability") ablates the stage-1 update, the stage-2 classic share, stage 1 itself and the hand-off.

    **Observation normalisation.** The classifier works on the observations the env emits; under ``VecNormalize``
    stage 1 un-normalises the policy's inputs with the env's statistics, and a saved model keeps a copy of them so
    that a stage-1 model loaded without its VecNormalize acts the same on the same normalised inputs.

    Logged (besides TD3's ``train/*``): ``eadrl/stage``, ``eadrl/n_classic_states``, ``eadrl/n_classic_actions``,
    ``eadrl/pool_size`` (distinct pairs in the pool), ``eadrl/pool_growth`` (since the previous dump),
    ``eadrl/compression_ratio`` (rows per pair), ``eadrl/window_pool_growth`` and
    ``eadrl/window_critic_loss_change`` (the switch criteria), ``eadrl/switch_step``, ``eadrl/switch_reason``,
    ``eadrl/classic_share``, with the deployment gate ``eadrl/gate_open``, ``eadrl/gate_window_return`` and
    ``eadrl/gate_reference_return``, and losses per stage as ``function_learning/{critic,actor}_loss`` and
    ``optimisation_learning/...``.

    Continue training with ``learn(..., reset_num_timesteps=False)`` (with ``True`` the step count and the switch
    windows restart, the stage does not). The pool is not part of the zip: use
    ``save_replay_buffer``/``load_replay_buffer``.

    CAPS's smoothness terms (``temporal_smoothness``, ``spatial_smoothness``, as in DRL) join the actor's loss in both
    stages when they are on: added to the regression in stage 1 and during the release, to TD3's loss after it.

    DRL parameters as :class:`~eadrl.algorithms.drl.drl.DRL` (``replay_buffer_class`` must be a
    :class:`~eadrl.algorithms.common.classic_buffer.ClassicBehaviourReplayBuffer`; ``n_steps`` must be 1).

    :param state_partition: ``"declared"`` (one classic state per cell of the env's behaviour partition),
        ``"refined"`` (the cells refined by leaders over the whole observation), ``"learned"`` (leaders only, any
        declared partition ignored) or ``"auto"`` (refined if the env declares a partition, else learned)
    :param classic_actions: ``"declared"`` (the env's classic manoeuvres, required), ``"grid"`` or ``"auto"``
        (declared if the env has them, else the grid)
    :param n_action_bins: grid classic actions per action dimension (points including the bounds)
    :param state_radius: leaders: RMS distance per standardised feature that joins a classic state
    :param max_classic_states: most classic states
    :param function_learning_noise_std: std of the Gaussian noise added to the scaled action before snapping
    :param min_function_learning_steps: earliest switch [env steps]
    :param max_function_learning_steps: latest switch [env steps] (0: no function learning stage; None:
        ``function_learning_share`` of each ``learn`` call's total steps)
    :param function_learning_share: the cap as a share of ``total_timesteps`` when ``max_function_learning_steps``
        is None
    :param switch_window_steps: length of a switch window [env steps]
    :param pool_growth_tolerance: largest relative pool growth per window that counts as "no new sub-spaces"
    :param critic_loss_tolerance: largest relative change of the window-mean critic loss that counts as settled
    :param function_learning_classic_fraction: share of classic views in the stage-1 batches
    :param classic_mix_fraction: share of classic views in the stage-2 batches
    :param handoff_steps: length of the gradual hand-off after the switch [env steps] (0: a hard switch)
    :param actor_release_steps: steps after the switch over which the actor's loss moves from the best classic
        action to TD3's [env steps] (0: TD3's at once; None: as many as stage 1 lasted)
    :param final_regression_weight: weight in [0, 1) of the regression onto the best classic action that the
        actor's loss keeps after the release (0: TD3's loss alone); needs ``function_learning_update="classic"``
    :param release_explorer: act with the explorer during the release (see above); needs
        ``function_learning_update="classic"``
    :param function_learning_update: stage 1's update, ``"classic"`` (targets and actor on the classic actions) or
        ``"td3"`` (TD3's)
    :param regression_target_state: where the actor's regression target (the critic's best classic action) is
        taken for a raw batch row: at its observation (``"observation"``) or at its classic state (``"classic_state"``)
    :param function_learning_acts_on: what the actor acts on in stage 1 (and ``predict`` then), ``"classic_state"``
        (the observation's classic state, the paper's) or ``"observation"`` (the observation, so that the switch
        changes the deployed policy only by no longer snapping its action)
    :param critic_arbitration: in stage 2, act (and ``predict``) with whichever of the actor's action and the
        classic actions the twin critics' minimum values most at the observation, instead of the actor's action
    :param deployment_gate_episodes: training episodes K over which the deployment gate compares stage 2's returns
        with stage 1's (0: no gate, ``predict`` deploys stage 2's policy from the switch on), or validation episodes
        per judgement with ``deployment_gate_validation``
    :param deployment_gate_validation: judge the deployment gate on validation episodes (the callback), not on
        training returns; needs ``deployment_gate_episodes`` > 0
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
        deployed_actor_tau: float = 0.0,
        temporal_smoothness: float = 0.0,
        spatial_smoothness: float = 0.0,
        smoothness_noise_std: float = 0.05,
        replay_buffer_class: type[ReplayBuffer] | None = ClassicBehaviourReplayBuffer,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        policy_delay: int = 2,
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        state_partition: StatePartitionMode = "auto",
        classic_actions: ClassicActionMode = "auto",
        n_action_bins: int | tuple[int, ...] = 5,
        state_radius: float = 0.1,
        max_classic_states: int = 512,
        function_learning_noise_std: float = 0.1,
        min_function_learning_steps: int = 2_000,
        max_function_learning_steps: int | None = None,
        function_learning_share: float = 0.25,
        switch_window_steps: int = 1_000,
        pool_growth_tolerance: float = 0.02,
        critic_loss_tolerance: float = 0.1,
        function_learning_classic_fraction: float = 0.5,
        classic_mix_fraction: float = 0.1,
        handoff_steps: int = 0,
        actor_release_steps: int | None = None,
        final_regression_weight: float = 0.0,
        release_explorer: bool = False,
        function_learning_update: FunctionLearningUpdate = "classic",
        function_learning_acts_on: FunctionLearningInput = "classic_state",
        regression_target_state: RegressionTargetState = "observation",
        critic_arbitration: bool = False,
        deployment_gate_episodes: int = 0,
        deployment_gate_validation: bool = False,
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
            raise ValueError(f"EADRL stores one-step transitions with their sub-spaces: n_steps must be 1, got {n_steps}")
        if state_partition not in _STATE_PARTITION_MODES:
            raise ValueError(f"state_partition must be one of {_STATE_PARTITION_MODES}, got {state_partition!r}")
        if classic_actions not in _CLASSIC_ACTION_MODES:
            raise ValueError(f"classic_actions must be one of {_CLASSIC_ACTION_MODES}, got {classic_actions!r}")
        if regression_target_state not in _REGRESSION_TARGET_STATES:
            raise ValueError(
                f"regression_target_state must be one of {_REGRESSION_TARGET_STATES}, got {regression_target_state!r}"
            )
        if regression_target_state == "classic_state" and function_learning_update != "classic":
            raise ValueError(
                "regression_target_state='classic_state' needs function_learning_update='classic' (the 'td3' update "
                f"has no regression), got {function_learning_update!r}"
            )
        _check_deployment_settings(critic_arbitration, deployment_gate_validation, deployment_gate_episodes)
        if function_learning_acts_on not in _FUNCTION_LEARNING_INPUTS:
            raise ValueError(
                f"function_learning_acts_on must be one of {_FUNCTION_LEARNING_INPUTS}, got {function_learning_acts_on!r}"
            )
        for name, value in [
            ("min_function_learning_steps", min_function_learning_steps),
            ("max_function_learning_steps", max_function_learning_steps),
            ("switch_window_steps", switch_window_steps),
            ("handoff_steps", handoff_steps),
            ("actor_release_steps", actor_release_steps),
            ("max_classic_states", max_classic_states),
            ("deployment_gate_episodes", deployment_gate_episodes),
        ]:
            if value is None and name in ("max_function_learning_steps", "actor_release_steps"):
                continue
            smallest = 1 if name in ("switch_window_steps", "max_classic_states") else 0
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < smallest:
                raise ValueError(f"{name} must be an int of at least {smallest}, got {value!r}")
        if max_function_learning_steps is not None and min_function_learning_steps > max_function_learning_steps:
            raise ValueError(
                f"min_function_learning_steps ({min_function_learning_steps}) must not exceed "
                f"max_function_learning_steps ({max_function_learning_steps})"
            )
        if not (isinstance(state_radius, int | float) and state_radius > 0 and not math.isnan(state_radius)):
            raise ValueError(f"state_radius must be a positive number, got {state_radius!r}")
        check_finite("function_learning_noise_std", function_learning_noise_std, 0.0)
        check_finite("function_learning_share", function_learning_share, 0.0, 1.0)
        check_finite("pool_growth_tolerance", pool_growth_tolerance, 0.0)
        check_finite("critic_loss_tolerance", critic_loss_tolerance, 0.0)
        check_finite("function_learning_classic_fraction", function_learning_classic_fraction, 0.0, 1.0)
        check_finite("classic_mix_fraction", classic_mix_fraction, 0.0, 1.0)
        _check_update_settings(function_learning_update, final_regression_weight, release_explorer)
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
            temporal_smoothness=temporal_smoothness,
            spatial_smoothness=spatial_smoothness,
            smoothness_noise_std=smoothness_noise_std,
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
        self.classic_actions_mode: ClassicActionMode = classic_actions
        self.n_action_bins = n_action_bins
        self.state_radius = float(state_radius)
        self.max_classic_states = int(max_classic_states)
        self.function_learning_noise_std = float(function_learning_noise_std)
        self.min_function_learning_steps = int(min_function_learning_steps)
        self.max_function_learning_steps = None if max_function_learning_steps is None else int(max_function_learning_steps)
        self.function_learning_share = float(function_learning_share)
        self.switch_window_steps = int(switch_window_steps)
        self.pool_growth_tolerance = float(pool_growth_tolerance)
        self.critic_loss_tolerance = float(critic_loss_tolerance)
        self.function_learning_classic_fraction = float(function_learning_classic_fraction)
        self.classic_mix_fraction = float(classic_mix_fraction)
        self.handoff_steps = int(handoff_steps)
        self.actor_release_steps = None if actor_release_steps is None else int(actor_release_steps)
        self.final_regression_weight = float(final_regression_weight)
        self.release_explorer = release_explorer
        self.function_learning_update: FunctionLearningUpdate = function_learning_update
        self.function_learning_acts_on: FunctionLearningInput = function_learning_acts_on
        self.regression_target_state: RegressionTargetState = regression_target_state
        self.critic_arbitration = critic_arbitration
        self.deployment_gate_episodes = int(deployment_gate_episodes)
        self.deployment_gate_validation = deployment_gate_validation
        #: mean return of the last ``deployment_gate_episodes`` training episodes of stage 1 (None: the gate is off,
        #: or no episode ended before the switch)
        self.gate_reference_return: float | None = None
        #: whether ``predict`` deploys stage 2's policy (the deployment gate open, or no gate)
        self.gate_open = self.deployment_gate_episodes == 0
        #: returns of the last training episodes of the current stage (the deployment gate's window)
        self.gate_returns: deque[float] = deque(maxlen=self.deployment_gate_episodes)
        self._episode_info_seen = False
        self._acting_in_rollout = False
        self.classifier = None
        #: env step at which the optimisation stage began (None: still in the function learning stage)
        self.switch_step: int | None = None
        #: key of SWITCH_REASONS (None before the switch)
        self.switch_reason: str | None = None
        #: VecNormalize observation statistics (mean, var, clip, epsilon) at the last save, for a bare stage-1 model
        self.observation_normalisation: tuple[np.ndarray, np.ndarray, float, float] | None = None
        self.window_pool_growth = math.inf
        self.window_critic_loss_change = math.inf
        self._function_learning_cap = self.max_function_learning_steps or 0
        self._reset_switch_window()
        self._pool_size_at_dump = 0
        # Per-step caches (not saved): sub-spaces of the current observations and of the executed actions.
        self._state_ids: np.ndarray | None = None
        self._state_ids_of: np.ndarray | None = None
        self._action_ids: np.ndarray | None = None
        self._next_state_ids: np.ndarray | None = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ set-up and state

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.release_explorer:
            self._check_project_policy("release_explorer")
            self.policy.add_explorer_actor()  # replaced by a copy of the actor at the switch
        if self.deployment_gate_episodes > 0:
            self._check_project_policy("deployment_gate_episodes")
            self.policy.add_stage_one_actor()  # replaced at the switch; a loaded model's comes with its parameters
        if self.classifier is None:  # a loaded model keeps its classifier
            self.classifier = self._build_classifier()
        if self.switch_step is None and self.max_function_learning_steps == 0:
            self._switch("no_function_learning")

    def _build_classifier(self) -> ObservedBehaviourClassifier:
        partition = None if self.state_partition == "learned" else declared_partition(self.env)
        if self.state_partition in ("declared", "refined") and partition is None:
            raise ValueError(f"state_partition={self.state_partition!r} but the env declares no behaviour_partition")
        radius = math.inf if self.state_partition == "declared" else self.state_radius
        manoeuvres = None if self.classic_actions_mode == "grid" else declared_manoeuvres(self.env)
        if self.classic_actions_mode == "declared" and manoeuvres is None:
            raise ValueError("classic_actions='declared' but the env declares no classic_manoeuvres")
        assert isinstance(self.observation_space, spaces.Box) and isinstance(self.action_space, spaces.Box)
        declared_actions = None
        if manoeuvres is not None:
            manoeuvres.check(self.action_space)
            declared_actions = (self.policy.scale_action(np.asarray(manoeuvres.actions)), manoeuvres.names)
        return ObservedBehaviourClassifier(
            self.observation_space,
            get_action_dim(self.action_space),
            partition=partition,
            state_radius=radius,
            max_classic_states=self.max_classic_states,
            manoeuvres=declared_actions,
            n_action_bins=self.n_action_bins,
        )

    @property
    def stage(self) -> int:
        """1 (function learning) or 2 (optimisation learning, the hand-off included)."""
        return 1 if self.switch_step is None else 2

    @property
    def pool(self) -> ClassicBehaviourReplayBuffer:
        """The classic-behaviour pool (the replay buffer)."""
        if not isinstance(self.replay_buffer, ClassicBehaviourReplayBuffer):
            kind = type(self.replay_buffer).__name__
            raise ValueError(f"EADRL's replay buffer must be a ClassicBehaviourReplayBuffer, got {kind}")
        return self.replay_buffer

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_state_ids", "_state_ids_of", "_action_ids", "_next_state_ids"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        if self.release_explorer:
            state_dicts.append("policy.explorer_actor.optimizer")
        return state_dicts, variables

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        """SB3's ``save``, keeping a copy of the VecNormalize observation statistics (see the class docstring)."""
        vec_normalize = self._vec_normalize_env
        if vec_normalize is not None and vec_normalize.norm_obs:
            rms = vec_normalize.obs_rms
            assert not isinstance(rms, dict), "EADRL needs flat Box observations"
            self.observation_normalisation = (
                rms.mean.copy(), rms.var.copy(), float(vec_normalize.clip_obs), float(vec_normalize.epsilon)
            )  # fmt: skip
        super().save(path, exclude, include)

    @classmethod
    def load(
        cls: type[SelfEADRL],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfEADRL:
        """DRL's ``load``. The classifier of a model saved before the classic pool kept raw transitions (module
        ``eadrl.common.classifier``) has another layout: it is rebuilt empty, which changes nothing in stage 2 and
        is warned about in stage 1."""
        custom = dict(custom_objects or {})
        legacy = "classifier" not in custom and _has_legacy_classifier(path)
        if legacy:
            custom["classifier"] = None
        model = super().load(path, env, device, custom, print_system_info=print_system_info, force_reset=force_reset, **kwargs)
        if legacy and model.stage == 1:
            warnings.warn(
                f"{path}: a stage-1 EADRL model saved before the classifier's current layout; its classifier was "
                "rebuilt empty, so its classic states are lost and its actions differ from the saved model's",
                stacklevel=2,
            )
        return model

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """Load the pool saved by :meth:`save_replay_buffer`."""
        super().load_replay_buffer(path, truncate_last_traj)
        _ = self.pool  # raises if it is not a classic pool

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        total, callback_ = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)
        if reset_num_timesteps:
            self._reset_switch_window()  # after SB3 restarted the step count
        if self.max_function_learning_steps is None:
            self._function_learning_cap = round(self.function_learning_share * total)
        else:
            self._function_learning_cap = self.max_function_learning_steps
        return total, callback_

    def learn(
        self: SelfEADRL,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "EADRL",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfEADRL:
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

    def _normalise(self, obs: np.ndarray, inverse: bool = False) -> np.ndarray:
        """Env observations as the policy sees them (or back): VecNormalize's, or the copy saved with the model."""
        if self._vec_normalize_env is not None:
            vec = self._vec_normalize_env
            return cast(np.ndarray, vec.unnormalize_obs(obs) if inverse else vec.normalize_obs(obs))
        if self.observation_normalisation is None:
            return obs
        mean, var, clip, epsilon = self.observation_normalisation
        if inverse:
            return (obs * np.sqrt(var + epsilon) + mean).astype(np.float32)
        return np.clip((obs - mean) / np.sqrt(var + epsilon), -clip, clip).astype(np.float32)

    def _handoff_progress(self) -> float:
        """0 at the switch, 1 once the hand-off is over (1 at once for a hard switch; 0 before the switch)."""
        if self.switch_step is None:
            return 0.0
        if self.handoff_steps == 0:
            return 1.0
        return min(1.0, (self.num_timesteps - self.switch_step) / self.handoff_steps)

    def _classic_behaviour(self, learning_starts: int, n_envs: int) -> np.ndarray:
        """Scaled classic actions of the actor on the stage-1 inputs (stage 1's behaviour)."""
        assert self.classifier is not None and self._state_ids is not None
        if self.num_timesteps < learning_starts:
            scaled = self.policy.scale_action(np.array([self.action_space.sample() for _ in range(n_envs)]))
        else:
            if self.function_learning_acts_on == "observation":
                inputs = self._last_obs  # as the policy sees them
            else:
                inputs = self._normalise(self.classifier.classic_states(self._state_ids, self._classifier_obs()))
            actions, _ = self.policy.predict(inputs, deterministic=True)  # type: ignore[arg-type]
            scaled = self.policy.scale_action(actions)
            if self.function_learning_noise_std > 0:
                scaled = np.clip(scaled + np.random.normal(0.0, self.function_learning_noise_std, scaled.shape), -1.0, 1.0)
        return self.classifier.classic_actions(self.classifier.classify_actions(scaled))

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        assert self.classifier is not None
        if self._state_ids is None or self._state_ids_of is not self._last_obs:  # first step of a rollout after reset
            self._state_ids = self.classifier.observe_states(self._classifier_obs())
            self._state_ids_of = self._last_obs  # type: ignore[assignment]
        progress = self._handoff_progress()
        self._acting_in_rollout = True  # SB3's _sample_action acts through predict: not the deployment gate's
        try:
            if progress >= 1.0 and self._explorer_acts() and self.num_timesteps >= learning_starts:
                action, buffer_action = self._explorer_action(action_noise)
            elif progress >= 1.0:
                action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
            else:
                buffer_action = self._classic_behaviour(learning_starts, n_envs)
                if progress > 0.0:  # the hand-off: TD3's action with probability ``progress``
                    td3 = np.random.random(n_envs) < progress
                    if td3.any():
                        _, td3_action = super()._sample_action(learning_starts, action_noise, n_envs)
                        buffer_action[td3] = td3_action[td3]
                action = self.policy.unscale_action(buffer_action)
        finally:
            self._acting_in_rollout = False
        self._action_ids = self.classifier.observe_actions(buffer_action)
        return action, buffer_action

    def _explorer_acts(self) -> bool:
        """Whether the rollouts act with the explorer now: during the release, with ``release_explorer``."""
        return self.release_explorer and self.stage == 2 and self._release() < 1.0

    def _explorer_action(self, action_noise: ActionNoise | None) -> tuple[np.ndarray, np.ndarray]:
        """The explorer's action on the current observations, with the exploration noise: (env action, scaled)."""
        explorer = self.policy.explorer_actor
        assert explorer is not None and self._last_obs is not None
        obs, _ = self.policy.obs_to_tensor(self._last_obs)
        with th.no_grad():
            scaled = explorer(obs).cpu().numpy()
        if action_noise is not None:
            scaled = np.clip(scaled + action_noise(), -1.0, 1.0)
        return self.policy.unscale_action(scaled), scaled

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        assert self.classifier is not None
        self._store_transition_in(_BehaviourSink(self), buffer_action, new_obs, reward, dones, infos)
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
        """TD3's ``predict`` in stage 2; in stage 1 the classic action nearest to the actor's on the stage-1 inputs
        (the observation's classic state, or the observation: ``function_learning_acts_on``); in stage 2 with the
        deployment gate closed, stage 1's, from the frozen copy of its network.

        Stage 1 does not change the classifier (an observation in no known sub-space is its own classic state).
        """
        gated = self.stage == 2 and not self.gate_open and not self._acting_in_rollout
        if (self.stage == 2 and not gated) or self.classifier is None:
            actions, state = super().predict(observation, state, episode_start, deterministic)
            if self.critic_arbitration and self.classifier is not None:  # SB3's predict has refused dicts (Box space)
                actions = self._critics_pick(np.asarray(observation), actions)
            return actions, state
        if isinstance(observation, dict):
            raise ValueError("EADRL predicts from flat Box observations, got a dict")
        obs = np.asarray(observation)
        inputs = obs.reshape(-1, obs.shape[-1])
        if self.function_learning_acts_on == "classic_state":
            raw = self._normalise(inputs, inverse=True)
            inputs = self._normalise(self.classifier.classic_states(self.classifier.classify_states(raw), raw))
        if gated:
            frozen = self.policy.stage_one_actor
            assert frozen is not None  # added with the gate
            obs_tensor, _ = self.policy.obs_to_tensor(inputs)
            with th.no_grad():  # as policy.predict does with its own actor
                actions = self.policy.unscale_action(frozen(obs_tensor).cpu().numpy().reshape(len(inputs), -1))
        else:
            actions, _ = self.policy.predict(inputs, deterministic=deterministic)
        snapped = self.classifier.classic_actions(self.classifier.classify_actions(self.policy.scale_action(actions)))
        unscaled = self.policy.unscale_action(snapped)
        return (unscaled if obs.ndim > 1 else unscaled[0]), state

    def _critics_pick(self, observation: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Per observation, the one of the actor's action (``actions``, env units) and the classic actions with the
        highest twin-critic minimum Q (``critic_arbitration``), in env units and ``actions``' shape."""
        assert self.classifier is not None
        points = self.classifier.actions.points  # (M, A), scaled
        n_candidates, action_dim = len(points) + 1, points.shape[1]
        scaled = self.policy.scale_action(actions.reshape(-1, action_dim))
        n = len(scaled)
        candidates = np.concatenate([scaled[:, None, :], np.broadcast_to(points, (n, *points.shape))], axis=1)
        obs_tensor, _ = self.policy.obs_to_tensor(observation)
        assert isinstance(obs_tensor, th.Tensor)  # a Box observation space (EADRL's classifier needs one)
        with th.no_grad():
            values = self.critic(
                obs_tensor.repeat_interleave(n_candidates, dim=0),
                th.as_tensor(candidates.reshape(-1, action_dim), dtype=th.float32, device=self.device),
            )
            best = th.cat(values, dim=1).min(dim=1)[0].view(n, n_candidates).argmax(dim=1).cpu().numpy()
        picked = self.policy.unscale_action(candidates[np.arange(n), best])
        return picked.reshape(actions.shape)

    # ------------------------------------------------------------------ training, switch and logging

    @property
    def classic_share(self) -> float:
        """Share of classic views in the batches now (see the class docstring)."""
        stage_one, stage_two = self.function_learning_classic_fraction, self.classic_mix_fraction
        return stage_one + (stage_two - stage_one) * self._handoff_progress()

    def _train_networks(self, gradient_steps: int, batch_size: int) -> None:
        assert self.classifier is not None
        pool = self.pool
        stage = self.stage
        pool.classic_fraction = self.classic_share
        pool.set_classic_tables(self.classifier.states.states, self.classifier.actions.points)
        updates_before = self._n_updates
        release = self._release()
        if self.function_learning_update == "classic" and release < 1.0:
            self._train_on_classic_actions(gradient_steps, batch_size, release)
        else:
            super()._train_networks(gradient_steps, batch_size)
        prefix = "function_learning" if stage == 1 else "optimisation_learning"
        critic_loss = float(self.logger.name_to_value["train/critic_loss"])
        self.logger.record_mean(f"{prefix}/critic_loss", critic_loss)
        if self._n_updates // self.policy_delay > updates_before // self.policy_delay:  # the actor was updated
            self.logger.record_mean(f"{prefix}/actor_loss", float(self.logger.name_to_value["train/actor_loss"]))
        if stage == 1:
            self._window_loss_sum += critic_loss
            self._window_loss_count += 1

    def _release(self) -> float:
        """Share of TD3's loss in the actor's loss now: 0 in stage 1, rising to 1 - ``final_regression_weight`` over
        the release."""
        if self.stage == 1:
            return 0.0
        release_steps = self.switch_step if self.actor_release_steps is None else self.actor_release_steps
        release = (self.num_timesteps - cast(int, self.switch_step)) / release_steps if release_steps else 1.0
        return min(release, 1.0 - self.final_regression_weight)

    def _train_on_classic_actions(self, gradient_steps: int, batch_size: int, release: float) -> None:
        """TD3's update with the actor regressing onto the best classic action: in stage 1 (``release`` 0) with the
        critic bootstrapping on snapped actions, after the switch blended with TD3's actor loss by ``release`` in
        [0, 1), and the explorer on TD3's loss (see the class docstring)."""
        assert self.classifier is not None
        self.policy.set_training_mode(True)
        explorer = self.policy.explorer_actor if release > 0.0 else None
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        self._update_learning_rate(optimizers if explorer is None else [*optimizers, explorer.optimizer])
        points = th.as_tensor(self.classifier.actions.points, device=self.device)  # (M, A), scaled
        actor_losses, critic_losses, explorer_losses = [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            if self.regression_target_state == "classic_state":
                data, target_states = self.pool.sample_with_classic_states(batch_size, env=self._vec_normalize_env)
            else:
                data = self.pool.sample(batch_size, env=self._vec_normalize_env)
                target_states = data.observations
            with th.no_grad():
                noise = th.randn_like(data.actions).mul_(self.target_policy_noise)
                noisy = self.actor_target(data.next_observations) + noise.clamp(
                    -self.target_noise_clip, self.target_noise_clip
                )
                next_actions = noisy.clamp(-1.0, 1.0)
                if self.stage == 1:
                    next_actions = points[th.cdist(next_actions, points).argmin(dim=1)]
            critic_losses.append(self._critic_step(data, next_actions))
            if self._n_updates % self.policy_delay == 0:
                with th.no_grad():
                    n, m = len(data.observations), len(points)
                    q_each = self.critic.q1_forward(target_states.repeat_interleave(m, dim=0), points.repeat(n, 1))
                    best = points[q_each.view(n, m).argmax(dim=1)]
                actions = self.actor(data.observations)
                actor_loss = F.mse_loss(actions, best)
                if release > 0.0:
                    q_policy = self.critic.q1_forward(data.observations, actions)
                    q_policy = q_policy / q_policy.abs().mean().detach().clamp_min(1e-6)
                    actor_loss = (1.0 - release) * actor_loss - release * q_policy.mean()
                if self.smoothing:
                    actor_loss = actor_loss + self.smoothness_loss(
                        data.observations, data.next_observations, data.dones, actions
                    )
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                if explorer is not None:
                    explorer_loss = -self.critic.q1_forward(data.observations, explorer(data.observations)).mean()
                    explorer_losses.append(explorer_loss.item())
                    explorer.optimizer.zero_grad()
                    explorer_loss.backward()
                    explorer.optimizer.step()
                self._update_targets()
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))
        if explorer_losses:
            self.logger.record("train/explorer_loss", np.mean(explorer_losses))
        self.logger.record("train/critic_loss", np.mean(critic_losses))

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        """SB3's episode statistics, and the deployment gate's window of training returns."""
        super()._update_info_buffer(infos, dones)
        if self.deployment_gate_episodes == 0 or self.deployment_gate_validation:
            return
        returns = [float(info["episode"]["r"]) for info in infos if "episode" in info]
        self._episode_info_seen = self._episode_info_seen or bool(returns)
        if not self._episode_info_seen and dones is not None and np.any(dones):
            raise ValueError(
                "deployment_gate_episodes needs each training episode's return in info['episode']: wrap the env in "
                "stable_baselines3's Monitor (SB3 does so for a gymnasium env, not for a VecEnv)"
            )
        self.gate_returns.extend(returns)
        if returns and self.stage == 2 and self.gate_reference_return is not None:
            full = len(self.gate_returns) == self.deployment_gate_episodes
            self.gate_open = full and float(np.mean(self.gate_returns)) >= self.gate_reference_return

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
        if self.num_timesteps >= self._function_learning_cap:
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
            self.num_timesteps >= min(self.min_function_learning_steps, self._function_learning_cap)
            and self.window_pool_growth <= self.pool_growth_tolerance
            and self.window_critic_loss_change <= self.critic_loss_tolerance
        )

    def _switch(self, reason: str) -> None:
        """Enter the optimisation learning stage."""
        self.switch_step = self.num_timesteps
        self.switch_reason = reason
        if self.release_explorer:
            self.policy.add_explorer_actor()  # the explorer starts from the actor at the switch
        if self.deployment_gate_episodes > 0:
            self.policy.add_stage_one_actor()
            self.gate_reference_return = float(np.mean(self.gate_returns)) if self.gate_returns else None
            self.gate_returns.clear()
            self.gate_open = self.gate_reference_return is None and not self.deployment_gate_validation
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
        self.logger.record("eadrl/classic_share", self.classic_share)
        if self.stage == 1:
            self.logger.record("eadrl/window_pool_growth", self.window_pool_growth)
            self.logger.record("eadrl/window_critic_loss_change", self.window_critic_loss_change)
        else:
            self.logger.record("eadrl/switch_step", self.switch_step)
            if self.deployment_gate_episodes > 0:
                self.logger.record("eadrl/gate_open", int(self.gate_open))
                if self.gate_returns:
                    self.logger.record("eadrl/gate_window_return", float(np.mean(self.gate_returns)))
                if self.gate_reference_return is not None:
                    self.logger.record("eadrl/gate_reference_return", self.gate_reference_return)
        self._pool_size_at_dump = size
        super().dump_logs()
