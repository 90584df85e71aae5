"""Run a policy on a suite's episodes and collect traces and per-episode metrics.

Episodes of a suite that share an env (same id and config) run in one env, one after the other, so a road suite
opens one SUMO simulation per env (libsumo runs one per process). Policies act deterministically.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from eadrl.envs.common.parallel import ParallelNavigationEnv
from eadrl.envs.common.task import NavigationTask
from eadrl.evaluation.metrics import road_episode_row, sea_episode_row
from eadrl.evaluation.policy import Policy
from eadrl.evaluation.suites import AIS_PARALLEL, Suite, SuiteEpisode


@dataclass
class EpisodeResult:
    """One episode: a metrics row per controlled vehicle and the trace rows of all of them."""

    rows: list[dict[str, Any]]
    steps: list[dict[str, Any]]


def make_env(env_id: str, config: Mapping[str, Any]) -> gym.Env | ParallelNavigationEnv:
    """The env of a suite episode: ``gym.make(env_id, config=...)``, or for :data:`AIS_PARALLEL` an
    :class:`~eadrl.ais.envs.AISParallelEnv` of ``config["scenario_file"]`` with the other settings as its config."""
    if env_id == AIS_PARALLEL:
        from eadrl.ais.envs import AISParallelEnv

        settings = dict(config)
        return AISParallelEnv(config=settings, scenario_file=settings.pop("scenario_file", None))
    if env_id not in gym.registry:
        raise ValueError(f"unknown env {env_id!r}")
    return gym.make(env_id, config=dict(config), disable_env_checker=True)


def task_of(env: gym.Env | ParallelNavigationEnv) -> NavigationTask:
    """The navigation task behind an env (gymnasium wrappers unwrapped)."""
    task = getattr(env.unwrapped if isinstance(env, gym.Env) else env, "task", None)
    if not isinstance(task, NavigationTask):
        raise ValueError(f"{env} is not a navigation env (no task)")
    return task


def run_episode(
    env: gym.Env | ParallelNavigationEnv,
    policy: Policy,
    seed: int,
    options: Mapping[str, Any] | None = None,
    on_step: Callable[[NavigationTask], None] | None = None,
) -> EpisodeResult:
    """One episode of ``policy`` in a navigation env (single-vehicle gymnasium env or parallel env).

    :param on_step: called with the task after the reset and after every step (e.g. an
        :class:`eadrl.video.SeaFilm` recording the scene)
    :return: the ``info["episode_metrics"]`` of every controlled vehicle (its trace rows' world metrics added) and
        every trace row
    """
    steps: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    if isinstance(env, ParallelNavigationEnv):
        observations, _ = env.reset(seed=seed, options=dict(options or {}))
        task = task_of(env)
        policy.reset(task)
        if on_step is not None:
            on_step(task)
        names = list(env.possible_agents)
        latest = np.stack([observations[a] for a in names])
        while env.agents:
            actions = policy.predict(latest, task)
            observations, _, _, _, infos = env.step({a: actions[names.index(a)] for a in env.agents})
            for name, info in infos.items():
                latest[names.index(name)] = observations[name]
                steps.append(info["trace"])
                if "episode_metrics" in info:
                    episodes.append(info["episode_metrics"])
            if on_step is not None:
                on_step(task)
    else:
        observation, _ = env.reset(seed=seed, options=dict(options or {}))
        task = task_of(env)
        policy.reset(task)
        if on_step is not None:
            on_step(task)
        done = False
        while not done:
            action = policy.predict(np.asarray(observation)[None], task)[0]
            observation, _, terminated, truncated, info = env.step(action)
            steps.append(info["trace"])
            done = bool(terminated or truncated)
            if on_step is not None:
                on_step(task)
        episodes.append(info["episode_metrics"])
    return EpisodeResult(_metric_rows(task, episodes, steps), steps)


def _metric_rows(task: NavigationTask, episodes: list[dict[str, Any]], steps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    from eadrl.envs.maritime.task import MaritimeTask

    rows = []
    for episode in episodes:
        agent = episode["agent"]
        own = [row for row in steps if row["agent"] == agent]
        if isinstance(task, MaritimeTask):
            vessel = task.controlled[task.agent_names.index(agent)]
            rows.append({"agent": agent, **sea_episode_row(episode, own, float(task.length_m[vessel]))})
        else:
            interval_s = float(getattr(task.config, "decision_interval_s"))  # noqa: B009 - every world's config has one
            rows.append({"agent": agent, **road_episode_row(episode, own, interval_s)})
    return rows


def _groups(episodes: Sequence[SuiteEpisode]) -> dict[str, list[tuple[int, SuiteEpisode]]]:
    """Episodes by env (id and config), in suite order within each."""
    groups: dict[str, list[tuple[int, SuiteEpisode]]] = {}
    for index, episode in enumerate(episodes):
        key = json.dumps([episode.env_id, dict(episode.config)], sort_keys=True, default=str)
        groups.setdefault(key, []).append((index, episode))
    return groups


def evaluate_policy(
    policy: Policy, suite: Suite, n_episodes: int | None = None, progress: bool = False
) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    """Run ``policy`` on the episodes of ``suite``.

    :param n_episodes: the suite's first ``n_episodes`` only (default: all)
    :param progress: show a progress bar
    :return: per-episode metric rows (one per controlled vehicle; columns ``suite``, ``policy``, ``episode``,
        ``kind``, ``seed``, ``agent`` and the world's metrics) and the trace rows (with ``episode``)
    """
    episodes = suite.episodes(n_episodes)
    rows: list[dict[str, Any]] = []
    steps: list[dict[str, Any]] = []
    bar = _progress(len(episodes), f"{policy.name} on {suite.name}", progress)
    for group in _groups(episodes).values():
        first = group[0][1]
        env = make_env(first.env_id, {**first.config, **policy.env_overrides})
        try:
            for index, episode in group:
                result = run_episode(env, policy, episode.seed, episode.options)
                header = {"suite": suite.name, "policy": policy.name, "episode": index, "kind": episode.kind}
                rows.extend({**header, "seed": episode.seed, **row} for row in result.rows)
                steps.extend({"episode": index, **row} for row in result.steps)
                bar.update(1)
        finally:
            env.close()
    bar.close()
    return pd.DataFrame(rows).sort_values(["episode", "agent"], kind="stable").reset_index(drop=True), steps


def _progress(total: int, description: str, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=description, disable=not enabled, leave=False)


def check_policy_world(policy_world: str | None, suites: Iterable[Suite]) -> None:
    """Refuse a classical controller of one world on a suite of the other.

    :raises ValueError: naming the policy's world and the suite
    """
    for suite in suites:
        if policy_world is not None and policy_world != suite.world:
            raise ValueError(f"that policy drives the {policy_world}; suite {suite.name} is a {suite.world} suite")
