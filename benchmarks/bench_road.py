"""Speed of the road env against bare SUMO and highway-env, measured side by side in one run.

* ``eadrl/RoadHighway-v0`` (straight three-lane highway, about 50 vehicles of cars and trucks, continuous action,
  the policy's zero action: straight on at constant speed), or another road id and settings (``--env``,
  ``--config``: e.g. ``eadrl/RoadAdverse-v0`` with ``hyperparams/env_configs/road_lane.yaml``, the training
  studies' task): env SUMO steps per second (decisions per second times the SUMO steps per decision), everything
  of ``env.step`` included (bicycle model, ``moveToXY``, the SUMO step, sensing, reward, trace row). Episodes that
  end (a crash into a slower leader, the timeout) are reset; resets are timed apart.
* Bare ``simulationStep`` with the same traffic: the warm state and seed of each of the round's episodes reloaded
  (``RoadTask.episode_sumo_args``) and stepped as many SUMO steps as the env took in it, no ego, no other call.
  The ratio env / bare is the share of SUMO's own speed the env keeps (target 0.6).
* Reset: ``env.reset(seed=...)`` with the warm states already cached (target under 30 ms).
* highway-env's ``highway-v0`` with ``ContinuousAction`` at 10 Hz simulation and policy frequency (one simulated
  frame per env step, like the road env), three lanes, 50 vehicles, random actions.

Rounds are interleaved and medians are reported; the ratio is the median of the per-round ratios (each pair
measured back to back, a fraction of a second apart: many short rounds pair well on a loaded machine). Pin to one
core for steady numbers (``--cpu 0`` or ``taskset -c 0``); on a machine shared with other work, ``--clock cpu``
times with the process's CPU time instead of the wall clock. Usage::

    python benchmarks/bench_road.py --steps 1000 --rounds 15 --cpu 0
    python benchmarks/bench_road.py --steps 300 --rounds 40 --clock cpu --highway-env-steps 0  # a loaded machine
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from machine import cpu_name, version

import eadrl  # noqa: F401  (registers the ids)
from eadrl.envs.road.envs import RoadEnv
from eadrl.evaluation.compare import load_env_config, world_of


def open_road_env(env_id: str, config: str | None) -> RoadEnv:
    """The road env ``env_id`` with the settings of the YAML file ``config`` (or its defaults), episodes long enough
    for a round; SystemExit naming the argument for an env of another world."""
    if world_of(env_id) != "road":
        raise SystemExit(f"--env {env_id}: not a road env (an eadrl/Road* id)")
    settings = load_env_config(config, env_id) if config else {}
    env = gym.make(env_id, config={**settings, "duration_s": 1000.0}).unwrapped
    assert isinstance(env, RoadEnv)
    return env


def road_round(env: RoadEnv, steps: int, seed: int, clock: Callable[[], float]) -> tuple[float, float, float]:
    """Env SUMO steps/s of one round of ``steps`` decisions, then bare SUMO steps/s with the same traffic as many
    steps (each episode of the round replayed from its own start), and the mean vehicle count."""
    task = env.task
    env.reset(seed=seed)
    episodes = [(task.episode_sumo_args, 0)]  # (start state and seed, SUMO steps) of every episode of the round
    action = np.zeros(env.action_space.shape, dtype=np.float32)  # the meta mode's () is its action 0, keep
    elapsed, done, counts = 0.0, 0, []
    while done < steps:
        before = task.metrics["sumo_steps"]
        start = clock()
        _, _, terminated, truncated, _ = env.step(action)
        elapsed += clock() - start
        done += 1
        episodes[-1] = (episodes[-1][0], episodes[-1][1] + task.metrics["sumo_steps"] - before)
        if done % 100 == 0:
            counts.append(task.api.vehicle.getIDCount())
        if (terminated or truncated) and done < steps:
            env.reset(seed=seed + done)
            episodes.append((task.episode_sumo_args, 0))
    sumo_steps = sum(n for _, n in episodes)
    env_rate = sumo_steps / elapsed
    # The same warm traffic without the ego: load the state and seed each episode started from, step SUMO alone.
    bare_elapsed = 0.0
    for episode_args, n in episodes:
        task.session.load(episode_args)
        api = task.session.api
        start = clock()
        for k in range(n):
            api.simulationStep()
            if k % 100 == 0:
                counts.append(api.vehicle.getIDCount())
        bare_elapsed += clock() - start
    return env_rate, sumo_steps / bare_elapsed, float(np.mean(counts))


def reset_times_ms(env: RoadEnv, resets: int, seed: int) -> list[float]:
    env.reset(seed=seed)  # warm states built or found
    times = []
    for k in range(resets):
        start = time.perf_counter()
        env.reset(seed=seed + 1 + k)
        times.append((time.perf_counter() - start) * 1e3)
    return times


def highway_env_round(steps: int, seed: int, clock: Callable[[], float]) -> tuple[float, float]:
    """highway-env steps/s (resets excluded) and its vehicle count."""
    import highway_env  # noqa: F401  (registers highway-v0)

    config = {
        "action": {"type": "ContinuousAction"},
        "simulation_frequency": 10,
        "policy_frequency": 10,
        "lanes_count": 3,
        "vehicles_count": 50,
        "duration": 10_000,
    }
    env = gym.make("highway-v0", config=config)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    elapsed, vehicles = 0.0, []
    for k in range(steps):
        action = env.action_space.sample()
        start = clock()
        _, _, terminated, truncated, _ = env.step(action)
        elapsed += clock() - start
        vehicles.append(len(env.unwrapped.road.vehicles))  # type: ignore[attr-defined]
        if terminated or truncated:
            env.reset(seed=seed + k)
    env.close()
    return steps / elapsed, float(np.mean(vehicles))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="eadrl/RoadHighway-v0", help="a road env id")
    parser.add_argument("--config", default=None, help="a YAML file of the env's settings (RoadConfig fields)")
    parser.add_argument("--steps", type=int, default=1000, help="env decisions per round (and as many bare SUMO steps)")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--resets", type=int, default=50)
    parser.add_argument("--highway-env-steps", type=int, default=300, help="0 skips highway-env")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cpu", type=int, default=None, help="pin the process to this core")
    parser.add_argument(
        "--clock", choices=("wall", "cpu"), default="wall", help="cpu: process CPU time (steadier on a shared machine)"
    )
    args = parser.parse_args()
    for name in ("steps", "rounds", "resets"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1, got {getattr(args, name)}")
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    env = open_road_env(args.env, args.config)
    env_rates, bare_rates, counts, highway_rates, highway_counts = [], [], [], [], []
    try:
        resets = reset_times_ms(env, args.resets, args.seed)
        for r in range(args.rounds):
            env_rate, bare_rate, count = road_round(env, args.steps, args.seed + 1000 * r, clock)
            env_rates.append(env_rate)
            bare_rates.append(bare_rate)
            counts.append(count)
            if args.highway_env_steps and version("highway-env") != "not installed" and env.task.substeps == 1:
                rate, vehicles = highway_env_round(args.highway_env_steps, args.seed + r, clock)
                highway_rates.append(rate)
                highway_counts.append(vehicles)
    finally:
        env.close()
    env_rate, bare_rate = statistics.median(env_rates), statistics.median(bare_rates)
    ratio = statistics.median(e / b for e, b in zip(env_rates, bare_rates, strict=True))  # pairs close in time
    print(f"machine: {cpu_name()}, {os.cpu_count()} cores{'' if args.cpu is None else f', pinned to core {args.cpu}'}")
    print(
        f"python {platform.python_version()}, eclipse-sumo/libsumo {version('libsumo')}, gymnasium {version('gymnasium')}, "
        f"highway-env {version('highway-env')}"
    )
    per_round = f"env {[round(x) for x in env_rates]}, bare {[round(x) for x in bare_rates]}"
    print(f"env: {args.env}{f' with {args.config}' if args.config else ''}, {env.task.substeps} SUMO step(s) per decision")
    print(f"clock: {args.clock}; rounds: {args.rounds} x {args.steps} decisions (medians; per round: {per_round})")
    print()
    print("| measurement | value |")
    print("|---|---|")
    print(f"| vehicles on the road (mean) | {statistics.mean(counts):.0f} |")
    print(f"| {args.env} env SUMO steps/s | {env_rate:,.0f} |")
    print(f"| bare libsumo simulationStep/s, same traffic | {bare_rate:,.0f} |")
    print(f"| ratio env / bare (median over rounds) | {ratio:.2f} |")
    print(f"| reset (warm traffic), median of {len(resets)} | {statistics.median(resets):.1f} ms |")
    print(f"| reset, 90th percentile | {np.percentile(resets, 90):.1f} ms |")
    if highway_rates:
        highway = statistics.median(highway_rates)
        label = f"highway-env highway-v0 ContinuousAction 10 Hz env steps/s ({statistics.mean(highway_counts):.0f} vehicles)"
        print(f"| {label} | {highway:,.1f} |")
        print(f"| road env / highway-env | {env_rate / highway:,.0f}x |")
    elif version("highway-env") == "not installed":
        print("| highway-env | not installed (pip install highway-env) |")


if __name__ == "__main__":
    main()
