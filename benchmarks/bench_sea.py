"""Speed of the maritime envs: env steps per second and simulated seconds per wall second.

Measures, on one core (``taskset`` or ``OMP_NUM_THREADS=1`` recommended), with a constant zero action (LOS):

* ``eadrl/SeaEncounter-v0`` (one controlled vessel among scripted targets),
* the five-vessel scene through the centralised ``eadrl/SeaMultiVessel-v0`` and the PettingZoo parallel env,
* scaling of the cost per step with the number of vessels (2 ... 50) in the parallel env, on random traffic
  scenes (:func:`traffic_scene`).

Episodes are reset as they end; the reset time is included. ``--kernels numba`` runs every env on the compiled
kernels (``MaritimeConfig.kernels``; compiled, or loaded from numba's cache, before the timing). Usage::

    python benchmarks/bench_sea.py --steps 20000 --seed 0 [--kernels numba]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import eadrl  # noqa: F401  (registers the env ids)
from eadrl.envs.maritime.compiled import KERNELS, warm_up
from eadrl.envs.maritime.envs import SeaParallelEnv
from eadrl.envs.maritime.scenario import Scenario, VesselSpec


def time_gym_env(env_id: str, steps: int, seed: int, kernels: str = "numpy") -> tuple[float, float]:
    """Return (env steps per second, simulated seconds per wall second) for ``steps`` steps."""
    env = gym.make(env_id, config={"kernels": kernels})
    env.reset(seed=seed)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    interval = env.unwrapped.config.decision_interval_s
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    return steps / elapsed, steps * interval / elapsed


def traffic_scene(rng: np.random.Generator, n_vessels: int) -> Scenario:
    """``n_vessels`` controlled vessels on straight 8 km paths through a disc of 5 km radius (random crossings).

    The generator's encounters put every target on a collision course with the ego, which cannot be packed
    beyond about ten vessels; this scene only serves to measure how the cost grows with the vessel count.
    """
    vessels = []
    while len(vessels) < n_vessels:
        centre = rng.uniform(-3000.0, 3000.0, 2)
        course = rng.uniform(-np.pi, np.pi)
        direction = np.array([np.cos(course), np.sin(course)])
        start = centre - 4000.0 * direction
        if all(np.hypot(*(start - v.waypoints_m[0])) > 300.0 for v in vessels):
            path = np.stack((start, centre + 4000.0 * direction))
            vessels.append(VesselSpec(f"v{len(vessels)}", path, rng.uniform(5.5, 8.5)))
    return Scenario(f"traffic_{n_vessels}", tuple(vessels), duration_s=1800.0)


def time_parallel_env(n_vessels: int, steps: int, seed: int, kernels: str = "numpy") -> tuple[float, float]:
    """Return (scene steps per second, simulated seconds per wall second) in traffic scenes of ``n_vessels``."""
    env = SeaParallelEnv(config={"n_vessels": n_vessels, "kernels": kernels})
    rng = np.random.default_rng(seed)
    scenes = [traffic_scene(rng, n_vessels) for _ in range(4)]
    env.reset(seed=seed, options={"scenario": scenes[0]})
    zero = np.zeros(2, dtype=np.float32)
    interval = env.config.decision_interval_s
    episodes = 0
    start = time.perf_counter()
    for _ in range(steps):
        env.step({agent: zero for agent in env.agents})
        if not env.agents:
            episodes += 1
            env.reset(options={"scenario": scenes[episodes % len(scenes)]})
    elapsed = time.perf_counter() - start
    return steps / elapsed, steps * interval / elapsed


def breakdown(seed: int, number: int = 300) -> None:
    """Print the cost of each part of a five-vessel step (timeit, best of 7) on the state after 20 steps."""
    import timeit

    from eadrl.envs.maritime.envs import SeaMultiVesselEnv

    env = SeaMultiVesselEnv()
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(20):
        env.step(zero)
    task, dyn = env.task, env.task.dynamics  # the parts are timed on this state (the task is not reset in between)
    active = np.ones(task.n_controlled, dtype=bool)
    heading, speed = task.errors.los_heading_rad.copy(), task.cruise_m_s.copy()

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(zero)
        if terminated or truncated:
            env.reset()

    parts = {
        "dynamics: advance 5 s (5 RK4 sub-steps, autopilot, actuator limits)": lambda: dyn.advance(heading, speed, 5.0),
        "sensing: path errors, pairwise risk, COLREGs classification": task._sense,
        "COLREGs compliance monitor": lambda: task.colregs.update(
            task.encounters, task.risk, dyn.state[:, 2], dyn.speed_m_s, task.time_s, task.errors.path_angle_rad
        ),
        "outcomes and reward terms": lambda: task._resolve_outcomes(active, np.zeros(task.n_vessels)),
        "observation and normalisation": lambda: task.layout.normalise(task.observe()),
        "trace rows": task.trace_rows,
        "whole env.step (the parts above, the driver, the info dicts; resets as episodes end)": step,
    }
    print("| part of a five-vessel step | µs |")
    print("|---|---|")
    for name, part in parts.items():
        best = min(timeit.repeat(part, number=number, repeat=7)) / number
        print(f"| {name} | {best * 1e6:,.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20000, help="env steps per measurement")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vessels", type=int, nargs="+", default=[2, 5, 10, 20, 50], help="scene sizes for the scaling run")
    parser.add_argument("--breakdown", action="store_true", help="only time the parts of a five-vessel step")
    parser.add_argument("--kernels", choices=KERNELS, default="numpy", help="MaritimeConfig.kernels of every env")
    args = parser.parse_args()
    if args.breakdown:
        breakdown(args.seed)
        return
    machine = f"{platform.machine()} {platform.processor() or ''}".strip()
    print(f"# machine: {machine}, {os.cpu_count()} cpus, python {platform.python_version()}")
    print(f"# date: {time.strftime('%Y-%m-%d')}  seed {args.seed}  steps {args.steps}  kernels {args.kernels}")
    if args.kernels == "numba":
        print(f"# numba kernels ready in {warm_up():.1f} s (not timed below)")
    print("| env | vessels | env steps/s | simulated s per wall s |")
    print("|---|---|---|---|")
    for env_id, n in (("eadrl/SeaEncounter-v0", "1 controlled + targets"), ("eadrl/SeaMultiVessel-v0", "5 controlled")):
        rate, sim = time_gym_env(env_id, args.steps, args.seed, args.kernels)
        print(f"| `{env_id}` | {n} | {rate:,.0f} | {sim:,.0f} |")
    print()
    print("| traffic scene vessels | scene steps/s | µs per step | µs per step per vessel | simulated s per wall s |")
    print("|---|---|---|---|---|")
    for n in args.vessels:
        steps = max(args.steps * 5 // max(n, 5), 500)
        rate, sim = time_parallel_env(n, steps, args.seed, args.kernels)
        print(f"| {n} | {rate:,.0f} | {1e6 / rate:,.0f} | {1e6 / rate / n:,.1f} | {sim:,.0f} |")


if __name__ == "__main__":
    main()
