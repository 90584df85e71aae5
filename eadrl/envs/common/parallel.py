"""PettingZoo-style parallel driver for a :class:`~eadrl.envs.common.task.NavigationTask` with several agents.

Every controlled vehicle is an agent. An agent that finishes (arrives, collides, times out) leaves ``agents``
and no longer appears in the returned dicts; the scene goes on for the others. Wrap it in
:class:`~eadrl.envs.common.vec_env.SharedPolicyVecEnv` to train all vehicles with one SB3 policy.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.env import EpisodeBook, checked_render_mode, validate_actions
from eadrl.envs.common.features import ClassicManoeuvres
from eadrl.envs.common.task import TRUNCATION_REASONS, NavigationTask


class ParallelNavigationEnv(ParallelEnv):
    """All controlled vehicles of a navigation task as PettingZoo parallel agents sharing one space.

    :param config: a config of the task's ``config_class`` or a mapping of overrides
    :param render_mode: ``"rgb_array"`` or None
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 4, "name": "eadrl_parallel_v0"}
    task_class: ClassVar[type[NavigationTask]]
    #: config values of this env that differ from the task's defaults (user settings override them)
    config_defaults: ClassVar[Mapping[str, Any]] = {}

    def __init__(
        self, config: EnvConfig | Mapping[str, Any] | None = None, render_mode: str | None = None, **task_kwargs: Any
    ) -> None:
        self.render_mode = checked_render_mode(render_mode, self.metadata["render_modes"])
        self.task = self.task_class(self.task_class.config_class.resolve(config, self.config_defaults), **task_kwargs)
        self.config = self.task.config
        self._observation_space = self.task.layout.space()
        self._action_space = spaces.Box(-1.0, 1.0, shape=(len(self.task.action_features),), dtype=np.float32)
        self.possible_agents: list[str] = list(self.task.agent_names)
        self.agents: list[str] = []
        self._rng, _ = seeding.np_random(None)
        self.book = EpisodeBook(0)

    @property
    def behaviour_partition(self):
        """The task's declared behaviour partition, or None."""
        return self.task.partition

    @property
    def classic_manoeuvres(self) -> ClassicManoeuvres | None:
        """The task's declared classic manoeuvres, one agent's actions (in :meth:`action_space`), or None."""
        return self.task.manoeuvres

    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._action_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng, _ = seeding.np_random(seed)
        self.task.reset(self._rng, options)
        names = self.task.agent_names
        if list(names) != self.possible_agents:
            raise ValueError(
                f"the scenario's controlled vehicles {list(names)} differ from the env's agents {self.possible_agents}"
            )
        self.agents = list(names)
        self.book = EpisodeBook(len(names))
        obs = self.task.layout.normalise(self.task.observe())
        return {a: obs[i] for i, a in enumerate(names)}, {a: {} for a in names}

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called with no agent left; call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for active agent(s) {missing}")
        names = self.task.agent_names
        active = self.book.active.copy()
        action_array = self._actions(actions, names, active)
        self.task.step(action_array, active)
        contributions = self.task.weighted_rewards(self.task.reward_terms())
        rewards = contributions.sum(axis=1)
        outcomes = self.task.outcomes()
        self.book.record(rewards, outcomes)
        obs = self.task.layout.normalise(self.task.observe())
        rows = self.task.trace_rows()
        term_names, term_rows, reward_values = self.task.reward_term_names, contributions.tolist(), rewards.tolist()
        out_obs, out_rew, out_term, out_trunc, out_info = {}, {}, {}, {}, {}
        for i in np.flatnonzero(active).tolist():
            name = names[i]
            reason = outcomes[i]
            out_obs[name] = obs[i]
            out_rew[name] = reward_values[i]
            out_term[name] = reason is not None and reason not in TRUNCATION_REASONS
            out_trunc[name] = reason in TRUNCATION_REASONS
            trace = rows[i]
            trace["reward"] = reward_values[i]
            # (zip's strict check costs more than the dict here; the rows have one entry per term by construction)
            info: dict[str, Any] = {"reward_terms": dict(zip(term_names, term_rows[i], strict=False)), "trace": trace}
            if reason is not None:
                info["termination_reason"] = reason
                info["episode_metrics"] = self.book.metrics(self.task, i)
            out_info[name] = info
        self.agents = [names[i] for i in np.flatnonzero(self.book.active).tolist()]
        return out_obs, out_rew, out_term, out_trunc, out_info

    def _actions(self, actions: Mapping[str, Any], names: tuple[str, ...], active: NDArray[np.bool_]) -> NDArray[np.float64]:
        """(n_agents, action_dim) validated actions, zero rows for finished agents (all agents' in one array operation
        when they come as same-shape finite values; else one by one, which names the bad one)."""
        shape = self._action_space.shape
        action_array = np.zeros((len(names), shape[0]))
        indices = np.flatnonzero(active).tolist()
        try:
            stacked = np.array([actions[names[i]] for i in indices], dtype=np.float64)
        except (TypeError, ValueError):  # ragged or not numbers
            stacked = None
        if stacked is not None and stacked.shape == (len(indices), *shape):
            with np.errstate(invalid="ignore", over="ignore"):
                finite = np.isfinite(stacked.sum())
            if finite or np.isfinite(stacked).all():
                action_array[indices] = np.minimum(np.maximum(stacked, -1.0), 1.0)
                return action_array
        for i in indices:
            action_array[i] = validate_actions(actions[names[i]], shape)
        return action_array

    def render(self) -> NDArray[np.uint8] | None:
        return self.task.render_rgb() if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        self.task.close()
