"""How well each state partition of EADRL's classifier represents the observations of a task.

A classic state stands for every observation of its sub-space. This script rolls a classical controller out on
training seeds (LOS on the sea, keep-lane on the road: never an evaluation suite's seeds), then classifies the
observations with each partition mode and prints, per mode: the classic states opened, the share of observations
in the largest sub-space, and the quantisation error (RMS distance per standardised feature between an observation
and its classic state; 0 would be a lossless partition), median and 90th percentile.

    python benchmarks/classic_states.py --world sea --episodes 20
    python benchmarks/classic_states.py --world road --episodes 3
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np

import eadrl.envs  # noqa: F401 - registers the envs
from eadrl.algorithms.common.classifier import ObservedBehaviourClassifier
from eadrl.evaluation.policy import make_policy

WORLDS = {
    "sea": ("eadrl/SeaEncounter-v0", {}, "los"),
    "road": ("eadrl/RoadAdverse-v0", {"action_mode": "lane", "decision_interval_s": 0.2}, "keep-lane"),
}
#: (mode, radius): declared cells only, cells refined by leaders, leaders alone
MODES = [("declared", math.inf), ("refined", 0.1), ("refined", 0.2), ("refined", 0.3), ("learned", 0.1),
         ("learned", 0.2), ("learned", 0.3)]  # fmt: skip


def collect(world: str, episodes: int) -> tuple[gym.Env, np.ndarray]:
    """Observations of the world's classical controller on training seeds 0..episodes-1."""
    env_id, config, policy_name = WORLDS[world]
    policy = make_policy(policy_name)
    env = gym.make(env_id, config={**config, **policy.env_overrides})
    task = env.unwrapped.task  # type: ignore[attr-defined]
    rows = []
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        policy.reset(task)
        done = False
        while not done:
            rows.append(obs)
            action = policy.predict(obs[None], task)[0]
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    return env, np.array(rows, dtype=np.float32)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", choices=sorted(WORLDS), default="sea")
    parser.add_argument("--episodes", type=int, default=20, help="episodes of the classical controller (seeds 0..N-1)")
    parser.add_argument("--max-states", type=int, default=512, help="the classifier's max_classic_states")
    args = parser.parse_args()
    started = time.perf_counter()
    env, obs = collect(args.world, args.episodes)
    partition = env.unwrapped.behaviour_partition  # type: ignore[attr-defined]
    print(f"{WORLDS[args.world][0]}: {len(obs)} observations of {obs.shape[1]} features, {args.episodes} episodes "
          f"({time.perf_counter() - started:.0f} s); max_classic_states {args.max_states}")  # fmt: skip
    print("| partition | radius | classic states | largest sub-space | quantisation error median | 90th pct |")
    print("|---|---|---|---|---|---|")
    for mode, radius in MODES:
        classifier = ObservedBehaviourClassifier(
            env.observation_space,  # type: ignore[arg-type]
            env.action_space.shape[0],  # type: ignore[index]
            partition=None if mode == "learned" else partition,
            state_radius=radius,
            max_classic_states=args.max_states,
        )
        ids = np.concatenate([classifier.observe_states(chunk) for chunk in np.array_split(obs, max(1, len(obs) // 5))])
        largest = np.bincount(ids).max() / len(ids)
        error = classifier.states.quantisation_error(obs)
        print(f"| {mode} | {radius:g} | {classifier.n_classic_states} | {largest:.1%} | {np.nanmedian(error):.3f} | "
              f"{np.nanpercentile(error, 90):.3f} |")  # fmt: skip
    env.close()


if __name__ == "__main__":
    main()
