"""Gymnasium drivers for a :class:`~eadrl.envs.common.task.NavigationTask`.

* :class:`NavigationEnv`: one controlled vehicle (the usual ``gym.make`` env).
* :class:`JointNavigationEnv`: all controlled vehicles of a scene as one centralised agent (observations and
  actions concatenated), for users who want a single-agent view of a multi-vehicle scene. For one *shared*
  policy across vehicles use :class:`~eadrl.envs.common.parallel.ParallelNavigationEnv` with
  :class:`~eadrl.envs.common.vec_env.SharedPolicyVecEnv` instead.

Both report ``info["reward_terms"]`` (weighted contributions, summing to the reward), ``info["trace"]`` (the
per-step trace row) and, on the last step, ``info["termination_reason"]`` and ``info["episode_metrics"]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.features import ClassicManoeuvres
from eadrl.envs.common.task import TRUNCATION_REASONS, NavigationTask

#: actions of up to this many entries are checked entry by entry in Python (faster than numpy's reductions there)
_SMALL_ACTION = 32


def validate_actions(action: Any, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Check an action's shape and finiteness and clip it to [-1, 1] (a new float64 array).

    :raises ValueError: wrong shape or a NaN / infinite entry
    """
    array = np.array(action, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {array.shape}")
    if array.size <= _SMALL_ACTION and all(-1.0 <= v <= 1.0 for v in array.ravel().tolist()):
        return array  # inside the box (the usual case): nothing to clip, and NaN fails the test
    with np.errstate(invalid="ignore", over="ignore"):
        total = array.sum()  # one reduction: NaN or inf anywhere makes the sum non-finite (so may huge finite values)
    if not np.isfinite(total) and not np.isfinite(array).all():
        raise ValueError(f"action must be finite, got {array.tolist()}")
    return np.minimum(np.maximum(array, -1.0), 1.0)


def checked_render_mode(render_mode: str | None, modes: list[str]) -> str | None:
    """``render_mode`` if it is one of ``modes`` or None, else a ValueError naming the valid ones."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be one of {modes} or None, got {render_mode!r}")
    return render_mode


class EpisodeBook:
    """Return, length and outcome of every agent of the current episode."""

    def __init__(self, n_agents: int) -> None:
        self.returns = np.zeros(n_agents)
        self.lengths = np.zeros(n_agents, dtype=np.int64)
        self.active = np.ones(n_agents, dtype=bool)
        self.reasons: list[str | None] = [None] * n_agents

    def record(self, rewards: NDArray[np.float64], outcomes: list[str | None]) -> None:
        """Book one step for the agents that were active, and mark those whose episode ended at this step."""
        active = self.active
        if len(outcomes) == 1 and active[0]:  # one running agent: the same sum without array arithmetic
            self.returns[0] += rewards[0]
            self.lengths[0] += 1
        else:
            self.returns += np.where(active, rewards, 0.0)
            self.lengths += active
        for i, reason in enumerate(outcomes):
            if reason is not None and active[i]:
                self.reasons[i] = reason
                active[i] = False

    def metrics(self, task: NavigationTask, agent: int) -> dict[str, Any]:
        """Episode metrics of ``agent``: the task's own plus return, length and outcome."""
        return self._with_book(task, agent, task.episode_metrics(agent))

    def all_metrics(self, task: NavigationTask) -> list[dict[str, Any]]:
        """:meth:`metrics` of every agent (the task's :meth:`~NavigationTask.all_episode_metrics`)."""
        return [self._with_book(task, agent, own) for agent, own in enumerate(task.all_episode_metrics())]

    def _with_book(self, task: NavigationTask, agent: int, own: dict[str, Any]) -> dict[str, Any]:
        reason = self.reasons[agent]
        return {
            "agent": task.agent_names[agent],
            "return": float(self.returns[agent]),
            "length_steps": int(self.lengths[agent]),
            "termination_reason": reason if reason is not None else "",
            **own,
        }


class _TaskEnv(gym.Env[NDArray[Any], NDArray[Any]]):
    """Common construction and reset of the gymnasium drivers."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012 - gymnasium's class attribute
    task_class: ClassVar[type[NavigationTask]]
    #: config values of this env that differ from the task's defaults (user settings override them)
    config_defaults: ClassVar[Mapping[str, Any]] = {}

    def __init__(
        self, config: EnvConfig | Mapping[str, Any] | None = None, render_mode: str | None = None, **task_kwargs: Any
    ) -> None:
        self.render_mode = checked_render_mode(render_mode, self.metadata["render_modes"])
        self.task = self.task_class(self.task_class.config_class.resolve(config, self.config_defaults), **task_kwargs)
        self.config = self.task.config
        self.book = EpisodeBook(0)

    @property
    def behaviour_partition(self):
        """The task's declared behaviour partition (read by the EADRL classifier), or None."""
        return self.task.partition

    @property
    def classic_manoeuvres(self) -> ClassicManoeuvres | None:
        """The task's declared classic manoeuvres (EADRL's classic actions) in this env's action units, or None."""
        return self.task.manoeuvres

    @property
    def observation_layout(self):
        """The declared observation features."""
        return self.task.layout

    def _reset_task(self, seed: int | None, options: dict[str, Any] | None) -> None:
        super().reset(seed=seed)
        self.task.reset(self.np_random, options)
        self.book = EpisodeBook(len(self.task.agent_names))

    def _step_task(self, actions: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[str | None]]:
        active = self.book.active.copy()
        self.task.step(actions, active)
        contributions = self.task.weighted_rewards(self.task.reward_terms())
        rewards = contributions.sum(axis=1)
        outcomes = self.task.outcomes()
        self.book.record(rewards, outcomes)
        self._last_contributions = contributions.tolist()
        return rewards, active, outcomes

    def _terms(self, agent: int) -> dict[str, float]:
        return dict(zip(self.task.reward_term_names, self._last_contributions[agent], strict=False))  # equal lengths

    def render(self) -> NDArray[np.uint8] | None:
        return self.task.render_rgb() if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        self.task.close()


class NavigationEnv(_TaskEnv):
    """A navigation task with exactly one controlled vehicle as a gymnasium env.

    :param config: a config of the task's ``config_class`` or a mapping of overrides
    :param render_mode: ``"rgb_array"`` or None
    :param task_kwargs: further arguments of the task (e.g. a fixed ``scenario``)
    """

    def __init__(
        self, config: EnvConfig | Mapping[str, Any] | None = None, render_mode: str | None = None, **task_kwargs: Any
    ) -> None:
        super().__init__(config, render_mode, **task_kwargs)
        self.observation_space = self.task.layout.space()
        self._action_shape = (len(self.task.action_features),)
        self.action_space = spaces.Box(-1.0, 1.0, shape=self._action_shape, dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        self._reset_task(seed, options)
        if len(self.task.agent_names) != 1:
            raise ValueError(
                f"{type(self).__name__} drives one vehicle, but the scenario has {len(self.task.agent_names)} controlled "
                "vehicles; use the parallel env for several"
            )
        return self.task.layout.normalise(self.task.observe()[0]), {"agent": self.task.agent_names[0]}

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not self.book.active[0]:
            raise RuntimeError("step() called after the episode ended; call reset() first")
        actions = validate_actions(action, self._action_shape)[None, :]
        rewards, _, outcomes = self._step_task(actions)
        reason, reward = outcomes[0], float(rewards[0])
        trace = self.task.trace_rows()[0]
        trace["reward"] = reward
        info: dict[str, Any] = {"reward_terms": self._terms(0), "trace": trace}
        if reason is not None:
            info["termination_reason"] = reason
            info["episode_metrics"] = self.book.metrics(self.task, 0)
        terminated = reason is not None and reason not in TRUNCATION_REASONS
        truncated = reason in TRUNCATION_REASONS
        return self.task.layout.normalise(self.task.observe()[0]), reward, terminated, truncated, info


class JointNavigationEnv(_TaskEnv):
    """All controlled vehicles of a scene as one centralised agent.

    Observation: the agents' normalised observations concatenated ((n_agents * D,)); action: their actions
    concatenated. The reward is the sum over agents still running; a finished agent's observation is frozen
    and its actions are ignored. The episode ends when every agent has finished; it is *terminated* if any
    agent ended terminally (collision, arrival, ...) and *truncated* only if all ended by timeout.
    The number of controlled vehicles must be the same at every reset (``config`` fixes it).
    """

    def __init__(
        self, config: EnvConfig | Mapping[str, Any] | None = None, render_mode: str | None = None, **task_kwargs: Any
    ) -> None:
        super().__init__(config, render_mode, **task_kwargs)
        self.n_agents = self.task.n_controlled
        dim = len(self.task.layout)
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(self.n_agents * dim,), dtype=np.float32)
        self._action_shape = (self.n_agents * len(self.task.action_features),)
        self.action_space = spaces.Box(-1.0, 1.0, shape=self._action_shape, dtype=np.float32)
        self._last_obs = np.zeros((self.n_agents, dim), dtype=np.float32)

    @property
    def classic_manoeuvres(self) -> ClassicManoeuvres | None:
        """The task's classic manoeuvres with one controlled vehicle, else None: they are one vehicle's actions, and
        a joint action is one per vehicle (use the parallel env for per-vehicle manoeuvres)."""
        return self.task.manoeuvres if self.n_agents == 1 else None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        self._reset_task(seed, options)
        if len(self.task.agent_names) != self.n_agents:
            raise ValueError(
                f"scenario has {len(self.task.agent_names)} controlled vehicles, the env was built for {self.n_agents}"
            )
        self._last_obs = self.task.layout.normalise(self.task.observe())
        return self._last_obs.reshape(-1).copy(), {"agents": self.task.agent_names}

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not self.book.active.any():
            raise RuntimeError("step() called after the episode ended; call reset() first")
        actions = validate_actions(action, self._action_shape).reshape(self.n_agents, -1)
        rewards, active, _ = self._step_task(actions)
        obs = self.task.layout.normalise(self.task.observe())
        self._last_obs[active] = obs[active]
        rows = self.task.trace_rows()
        reward_values = rewards.tolist()
        info: dict[str, Any] = {
            "reward_terms": {name: self._terms(i) for i, name in enumerate(self.task.agent_names) if active[i]},
            "trace": [{**rows[i], "reward": reward_values[i]} for i in np.flatnonzero(active).tolist()],
        }
        done = not self.book.active.any()
        terminated = truncated = False
        if done:
            reasons = [r for r in self.book.reasons if r is not None]
            info["termination_reason"] = {name: self.book.reasons[i] for i, name in enumerate(self.task.agent_names)}
            info["episode_metrics"] = self.book.all_metrics(self.task)
            truncated = all(r in TRUNCATION_REASONS for r in reasons)
            terminated = not truncated
        return self._last_obs.reshape(-1).copy(), float(rewards[active].sum()), terminated, truncated, info
