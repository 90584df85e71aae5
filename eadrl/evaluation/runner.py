"""Run a policy on a suite's episodes and collect traces and per-episode metrics.

Episodes of a suite that share an env (same id and config) run in one env, one after the other, so a road suite
opens one SUMO simulation per env (libsumo runs one per process). Policies act deterministically. Where the env is a
one-vessel sea env a :class:`~eadrl.envs.maritime.batched.BatchedSeaEnv` can carry and the policy reads no simulator
state (:attr:`~eadrl.evaluation.policy.Policy.reads_simulator`), the episodes run many at a time in one batched env
(:func:`run_batched_episodes`), with exactly the results of the one-at-a-time path.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
from gymnasium.vector import AutoresetMode

from eadrl.envs.common.env import NavigationEnv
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


def runs_batched(env_id: str, config: Mapping[str, Any], policy: Policy) -> bool:
    """Whether :func:`run_batched_episodes` can run ``policy``'s episodes of ``env_id`` with ``config``: a one-vessel sea
    env that :class:`~eadrl.envs.maritime.batched.BatchedSeaEnv` batches, and a policy that reads no simulator state."""
    from eadrl.envs.maritime.batched import SUPPORTED_ENVS, batches

    single = env_id in SUPPORTED_ENVS and issubclass(SUPPORTED_ENVS[env_id], NavigationEnv)
    return single and not policy.reads_simulator and batches(env_id, config)


def run_batched_episodes(
    env_id: str,
    config: Mapping[str, Any],
    policy: Policy,
    episodes: Sequence[tuple[int, Mapping[str, Any]]],
    batch_size: int,
    on_episode: Callable[[], None] | None = None,
) -> list[EpisodeResult]:
    """Episodes of ``policy`` in a one-vessel sea env, ``batch_size`` scenes at a time in one batched env (each scene
    starts the next episode as its own ends), with the results :func:`run_episode` gives in the single env.

    The policy predicts each scene's action from that scene's observation and task, one scene per call, as in the
    single env (a batched forward pass of a network rounds differently from one-row passes).

    :param episodes: (reset seed, reset options) of each episode
    :param on_episode: called as each episode ends
    :return: one result per episode, in the order of ``episodes``
    :raises ValueError: a scene the batched env cannot carry
    """
    from eadrl.envs.maritime.batched import BatchedSeaEnv

    env = BatchedSeaEnv(min(batch_size, len(episodes)), env_id, config, autoreset_mode=AutoresetMode.DISABLED, trace=True)
    n = env.num_envs
    tasks = env.task.tasks
    results: dict[int, EpisodeResult] = {}
    running: list[int | None] = [None] * n  # the episode each scene runs
    steps: list[list[dict[str, Any]]] = [[] for _ in range(n)]
    observations = np.zeros((n, len(env.observation_layout)), dtype=np.float32)
    actions = np.zeros((n, len(tasks[0].action_features)))
    queue = iter(range(len(episodes)))

    def start(scene: int) -> None:
        index = running[scene] = next(queue, None)
        if index is None:
            return
        seed, options = episodes[index]
        seeds: list[int | None] = [None] * n
        seeds[scene] = seed
        mask = np.zeros(n, dtype=bool)
        mask[scene] = True
        observations[scene] = env.reset(seed=seeds, options={**options, "reset_mask": mask})[0][scene]
        steps[scene] = []
        policy.reset(tasks[scene])

    try:
        for scene in range(n):
            start(scene)
        while any(index is not None for index in running):
            for scene, index in enumerate(running):
                if index is not None:
                    actions[scene] = policy.predict(observations[scene][None], tasks[scene])[0]
            observed, _, terminated, truncated, infos = env.step(actions)
            for scene, index in enumerate(running):
                if index is None:
                    continue
                observations[scene] = observed[scene]
                steps[scene].append(infos["trace"][scene])
                if terminated[scene] or truncated[scene]:
                    rows = _metric_rows(tasks[scene], [infos["episode_metrics"][scene]], steps[scene])
                    results[index] = EpisodeResult(rows, steps[scene])
                    if on_episode is not None:
                        on_episode()
                    start(scene)
    finally:
        env.close()
    return [results[index] for index in range(len(episodes))]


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
    policy: Policy, suite: Suite, n_episodes: int | None = None, progress: bool = False, batch_size: int = 64
) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    """Run ``policy`` on the episodes of ``suite``.

    :param n_episodes: the suite's first ``n_episodes`` only (default: all)
    :param progress: show a progress bar
    :param batch_size: scenes run at a time where the episodes can be batched (:func:`runs_batched`); 1 runs every
        episode in a single env. The results are the same either way.
    :return: per-episode metric rows (one per controlled vehicle; columns ``suite``, ``policy``, ``episode``,
        ``kind``, ``seed``, ``agent`` and the world's metrics) and the trace rows (with ``episode``)
    """
    episodes = suite.episodes(n_episodes)
    rows: list[dict[str, Any]] = []
    steps: list[dict[str, Any]] = []
    bar = _progress(len(episodes), f"{policy.name} on {suite.name}", progress)
    for group in _groups(episodes).values():
        first = group[0][1]
        config = {**first.config, **policy.env_overrides}
        if batch_size > 1 and runs_batched(first.env_id, config, policy):
            seeded = [(episode.seed, episode.options) for _, episode in group]
            results = run_batched_episodes(first.env_id, config, policy, seeded, batch_size, lambda: bar.update(1))
        else:
            results = _run_one_at_a_time(group, config, policy, lambda: bar.update(1))
        for (index, episode), result in zip(group, results, strict=True):
            header = {"suite": suite.name, "policy": policy.name, "episode": index, "kind": episode.kind}
            rows.extend({**header, "seed": episode.seed, **row} for row in result.rows)
            steps.extend({"episode": index, **row} for row in result.steps)
    bar.close()
    return pd.DataFrame(rows).sort_values(["episode", "agent"], kind="stable").reset_index(drop=True), steps


def _run_one_at_a_time(
    group: Sequence[tuple[int, SuiteEpisode]], config: Mapping[str, Any], policy: Policy, on_episode: Callable[[], None]
) -> list[EpisodeResult]:
    """The episodes of one env group, one after the other in one env."""
    env = make_env(group[0][1].env_id, config)
    results = []
    try:
        for _, episode in group:
            results.append(run_episode(env, policy, episode.seed, episode.options))
            on_episode()
    finally:
        env.close()
    return results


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
