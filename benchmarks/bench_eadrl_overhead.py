"""Training overhead of EADRL's classifier and classic pool against TD3 (the DRL baseline), same budget.

Two parts, on one torch thread (run on an otherwise idle machine; ``taskset -c 0`` steadies the numbers):

* **Per call** (one env, ``n_envs=1``): the observed-behaviour classifier (learned leader clustering on
  Pendulum-v1 observations; the declared cells of ``eadrl/SeaEncounter-v0`` refined by leaders), the action grid,
  one ``add_behaviours`` into the pool and one draw of a batch with its classic part -- best of 5 repeats of
  ``--calls`` calls each.
* **Training wall time** on Pendulum-v1 for ``--steps`` env steps: DRL (TD3 with Gaussian noise), EADRL kept in
  the function learning stage for the whole budget (classifier and pool act at every step: the worst case)
  and EADRL switching half way. Also with ``learning_starts = steps`` (no gradient step), which isolates the
  rollout path. Runs are interleaved, ``--repeats`` times; the median is reported.

Usage::

    taskset -c 0 python benchmarks/bench_eadrl_overhead.py --steps 3000 --repeats 5 --seed 0
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch as th
from gymnasium import spaces

import eadrl  # noqa: F401  (registers the env ids)
from eadrl.algorithms import DRL, EADRL
from eadrl.algorithms.common.classic_buffer import ClassicBehaviourReplayBuffer
from eadrl.algorithms.common.classifier import ObservedBehaviourClassifier


def best_us_per_call(func: Callable[[], Any], calls: int) -> float:
    """Best of 5 repeats of ``calls`` calls, in microseconds per call."""
    best = np.inf
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(calls):
            func()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6


def collect_observations(env_id: str, steps: int, seed: int) -> np.ndarray:
    """Observations of ``steps`` random-action steps."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rows = []
    for _ in range(steps):
        rows.append(obs)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = env.reset()
    return np.array(rows, dtype=np.float32)


def time_case(name: str, space: spaces.Box, partition: Any, observations: np.ndarray, calls: int) -> list[tuple[str, float]]:
    """Microseconds per call of the stage-1 pieces for one observation space."""
    classifier = ObservedBehaviourClassifier(space, 1, partition=partition)
    classifier.observe_states(observations)  # open the sub-spaces these runs visit
    pool = ClassicBehaviourReplayBuffer(1000, space, spaces.Box(-1, 1, (1,)), device="cpu")
    obs = observations[len(observations) // 2 : len(observations) // 2 + 1]
    ids = classifier.observe_states(obs)
    scaled = np.array([[0.3]], dtype=np.float32)
    action_ids = classifier.observe_actions(scaled)
    reward, done = np.array([-1.0], dtype=np.float32), np.array([0.0], dtype=np.float32)
    infos: list[dict[str, Any]] = [{}]

    def add() -> None:
        pool.add_behaviours(obs, obs, scaled, reward, done, infos, ids, action_ids, ids)

    def full_step() -> None:
        state_ids = classifier.observe_states(obs)
        classifier.classic_states(state_ids, obs)
        new_action_ids = classifier.observe_actions(scaled)
        classifier.classic_actions(new_action_ids)
        pool.add_behaviours(obs, obs, scaled, reward, done, infos, state_ids, new_action_ids, state_ids)

    for _ in range(300):  # rows to sample from
        add()
    pool.classic_fraction = 0.1
    pool.set_classic_tables(classifier.states.states, classifier.actions.points)

    return [
        (f"{name} ({classifier.n_classic_states} classic states, D={space.shape[0]})", 0.0),
        ("observe_states (classify, open new)", best_us_per_call(lambda: classifier.observe_states(obs), calls)),
        ("classic_states", best_us_per_call(lambda: classifier.classic_states(ids, obs), calls)),
        (
            "observe_actions + classic_actions",
            best_us_per_call(lambda: classifier.classic_actions(classifier.observe_actions(scaled)), calls),
        ),
        ("pool.add_behaviours", best_us_per_call(add, calls)),
        ("whole stage-1 step (all of the above)", best_us_per_call(full_step, calls)),
        ("pool.sample(128), a tenth classic views", best_us_per_call(lambda: pool.sample(128), calls)),
    ]


def per_call_table(calls: int, seed: int) -> list[tuple[str, float]]:
    """Microseconds per call: learned sub-spaces on Pendulum-v1, declared ones on SeaEncounter-v0."""
    pendulum = gym.make("Pendulum-v1")
    sea = gym.make("eadrl/SeaEncounter-v0")
    assert isinstance(pendulum.observation_space, spaces.Box) and isinstance(sea.observation_space, spaces.Box)
    partition = sea.unwrapped.behaviour_partition  # type: ignore[attr-defined]
    return [
        *time_case(
            "learned, Pendulum-v1", pendulum.observation_space, None, collect_observations("Pendulum-v1", 5000, seed), calls
        ),
        *time_case(
            "declared, SeaEncounter-v0",
            sea.observation_space,
            partition,
            collect_observations("eadrl/SeaEncounter-v0", 2000, seed),
            calls,
        ),
    ]


def train_seconds(kind: str, steps: int, seed: int, net: list[int], learning_starts: int) -> float:
    """Wall time of ``learn(steps)`` on Pendulum-v1 [s]."""
    common: dict[str, Any] = {
        "policy_kwargs": {"net_arch": net},
        "learning_starts": learning_starts,
        "seed": seed,
        "device": "cpu",
    }
    if kind == "DRL (TD3)":
        model: DRL = DRL("MlpPolicy", "Pendulum-v1", **common)
    elif kind == "EADRL, stage 1 throughout":
        model = EADRL(
            "MlpPolicy", "Pendulum-v1", **common, min_function_learning_steps=0, max_function_learning_steps=10 * steps
        )
    else:
        model = EADRL(
            "MlpPolicy", "Pendulum-v1", **common, min_function_learning_steps=0, max_function_learning_steps=steps // 2
        )
    start = time.perf_counter()
    model.learn(steps)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per training run")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repeats per configuration")
    parser.add_argument("--calls", type=int, default=20000, help="calls per per-call timing")
    parser.add_argument("--net", type=int, nargs="+", default=[64, 64], help="hidden layer sizes of actor and critic")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    th.set_num_threads(1)
    print(
        f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}, "
        f"torch {th.__version__}, SB3 {stable_baselines3.__version__}, 1 torch thread"
    )

    print("\n## Per call, one env [µs]\n")
    print("| piece | µs per call |\n|---|---:|")
    for name, us in per_call_table(args.calls, args.seed):
        print(f"| {name} | {us:.1f} |" if us else f"| **{name}** | |")

    kinds = ["DRL (TD3)", "EADRL, stage 1 throughout", "EADRL, switch at half"]
    for label, learning_starts in [
        ("with training (1 gradient step per env step)", 100),
        ("rollout only (no gradient step)", args.steps),
    ]:
        times: dict[str, list[float]] = {kind: [] for kind in kinds}
        for _ in range(args.repeats):
            for kind in kinds:
                times[kind].append(train_seconds(kind, args.steps, args.seed, args.net, learning_starts))
        base = statistics.median(times[kinds[0]])
        print(f"\n## Pendulum-v1, {args.steps} steps, net {args.net}, {label}; median of {args.repeats}\n")
        print("| algorithm | wall time [s] | per env step [ms] | overhead vs DRL |\n|---|---:|---:|---:|")
        for kind in kinds:
            median = statistics.median(times[kind])
            print(f"| {kind} | {median:.2f} | {median / args.steps * 1e3:.3f} | {100 * (median / base - 1):+.1f} % |")


if __name__ == "__main__":
    main()
