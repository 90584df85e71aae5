"""The simulation side of a navigation env, shared by the sea and the road.

A :class:`NavigationTask` owns one simulated scene with one or more *controlled* vehicles (agents) and is
vectorised over them: actions, observations, reward terms and outcomes are arrays with one row per agent.
The gymnasium env (:mod:`eadrl.envs.common.env`) and the PettingZoo-style parallel env
(:mod:`eadrl.envs.common.parallel`) are thin drivers around the same task, so single-agent and multi-agent
forms cannot drift apart.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.common.config import EnvConfig
from eadrl.envs.common.features import BehaviourPartition, ClassicManoeuvres, Feature, ObservationLayout

#: Outcomes that end an agent's episode by truncation (the state is not terminal; value bootstrapping applies).
TRUNCATION_REASONS: frozenset[str] = frozenset({"timeout"})


class NavigationTask(ABC):
    """A scene with controlled vehicles, stepped one decision at a time.

    Subclasses declare :attr:`config_class`, :attr:`termination_reasons` and :attr:`reward_term_names`, build
    :attr:`layout`, :attr:`partition` and :attr:`action_features` in ``__init__`` and implement the abstract
    methods; they may name their classic manoeuvres (:attr:`manoeuvres`). Reward terms are unweighted; the drivers
    weight them with ``config.reward_weights``.
    """

    config_class: ClassVar[type[EnvConfig]]
    #: every outcome an agent can end with; ``"timeout"`` is a truncation, the rest are terminal
    termination_reasons: ClassVar[tuple[str, ...]]
    #: names of the reward terms, in the order of ``reward_weights``
    reward_term_names: ClassVar[tuple[str, ...]]

    layout: ObservationLayout
    partition: BehaviourPartition | None
    action_features: tuple[Feature, ...]

    def __init__(self, config: EnvConfig | Mapping[str, Any] | None = None) -> None:
        self.config = self.config_class.resolve(config)
        weights = dict(getattr(self.config, "reward_weights", {}))
        unknown = sorted(set(weights) - set(self.reward_term_names))
        if unknown:
            raise ValueError(f"reward_weights: unknown term(s) {unknown}; terms: {', '.join(self.reward_term_names)}")
        self.reward_weights = np.array([float(weights.get(name, 0.0)) for name in self.reward_term_names])

    @property
    def manoeuvres(self) -> ClassicManoeuvres | None:
        """The task's classic manoeuvres, in its normalised action units (EADRL's classic actions, as
        :attr:`partition` gives its classic states), or None (the default: EADRL falls back to an action grid)."""
        return None

    @property
    @abstractmethod
    def n_controlled(self) -> int:
        """Number of controlled vehicles every episode of this config has (fixed when the task is built)."""

    @property
    @abstractmethod
    def agent_names(self) -> tuple[str, ...]:
        """Names of the controlled vehicles, known when the task is built and the same in every episode."""

    @abstractmethod
    def reset(self, rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> None:
        """Start a new episode, drawing all randomness from ``rng``."""

    @abstractmethod
    def step(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """Advance one decision interval.

        :param actions: (n_agents, action_dim) normalised actions in [-1, 1]; rows of inactive agents are ignored
        :param active: (n_agents,) agents still running; finished agents no longer act
        """

    @abstractmethod
    def observe(self) -> NDArray[np.float64]:
        """Raw observations (n_agents, D) in the units of :attr:`layout`."""

    @abstractmethod
    def reward_terms(self) -> NDArray[np.float64]:
        """Unweighted reward terms of the last step, (n_agents, len(reward_term_names))."""

    @abstractmethod
    def outcomes(self) -> list[str | None]:
        """Per agent: the reason its episode ended at the last step (one of :attr:`termination_reasons`) or None."""

    @abstractmethod
    def trace_rows(self) -> list[dict[str, float | int | str]]:
        """Per agent: the per-step trace row (columns of :data:`eadrl.envs.common.trace.STEP_COLUMNS` and more), new
        dicts at every call (the envs add the reward to them)."""

    @abstractmethod
    def episode_metrics(self, agent: int) -> dict[str, float | int | str]:
        """Metrics of agent ``agent``'s episode so far (keys of :data:`eadrl.envs.common.trace.EPISODE_COLUMNS` and more)."""

    def all_episode_metrics(self) -> list[dict[str, float | int | str]]:
        """:meth:`episode_metrics` of every agent (a world may compute them in one pass)."""
        return [self.episode_metrics(agent) for agent in range(len(self.agent_names))]

    @abstractmethod
    def render_rgb(self) -> NDArray[np.uint8]:
        """A top view of the scene as an (H, W, 3) image."""

    def weighted_rewards(self, terms: NDArray[np.float64]) -> NDArray[np.float64]:
        """Contributions ``weight * term`` (n_agents, n_terms); their row sum is the reward."""
        return terms * self.reward_weights

    def close(self) -> None:  # noqa: B027 - optional hook, nothing to release by default
        """Release simulator resources (nothing by default)."""
