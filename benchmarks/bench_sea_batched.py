"""Speed of the batched sea env: scene-steps per second of ``BatchedSeaEnv`` at B = 1, 8, 64 against as many steps
of B single envs, side by side in one process.

For each B, B single envs and a ``BatchedSeaEnv`` of B scenes, seeded alike, run the same trajectories (zero action,
i.e. LOS path following; the single envs reset as their episodes end, the batched env autoresets in the same step,
as SB3 uses it) in alternating chunks of ``--steps`` steps per scene, so that both see the same load. Prints per B
the median scene-steps/s of each, the median of the per-chunk ratios, and how much of the batched env's time goes
to starting new episodes (each scene's ``MaritimeTask.reset``, the encounter generator's rejection sampling
included, plus loading the scene into the stacks; timed apart and multiplied by the number of episode starts).

Usage (one core, one BLAS thread; on a machine shared with other work ``--clock cpu`` times with the process's CPU
time instead of the wall clock)::

    OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/bench_sea_batched.py --env eadrl/SeaMultiVessel-v0 --steps 50

The envs are built from their classes (no ``gym.make`` wrappers); ``--kernels numba`` builds both with the compiled
kernels (``MaritimeConfig.kernels``).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable

import numpy as np
from gymnasium.vector import AutoresetMode
from machine import cpu_name, version

from eadrl.envs.maritime.batched import SUPPORTED_ENVS, BatchedSeaEnv


def single_envs(env_id: str, n: int, seed: int, config: dict[str, str]) -> Callable[[int], int]:
    """A function that runs ``steps`` more steps of each of ``n`` single envs and returns the episode ends."""
    envs = [SUPPORTED_ENVS[env_id](config=config) for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=seed + i)
    task = envs[0].task
    action = np.zeros(task.n_controlled * len(task.action_features), dtype=np.float32)

    def run(steps: int) -> int:
        ends = 0
        for _ in range(steps):
            for env in envs:
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()
                    ends += 1
        return ends

    return run


def batched_env(env_id: str, n: int, seed: int, config: dict[str, str]) -> tuple[Callable[[int], int], BatchedSeaEnv]:
    """A function that runs ``steps`` more steps of a batched env of ``n`` scenes and returns the episode ends."""
    env = BatchedSeaEnv(n, env_id, config, autoreset_mode=AutoresetMode.SAME_STEP)
    env.reset(seed=seed)
    actions = np.zeros((n, env.single_action_space.shape[0]), dtype=np.float32)  # type: ignore[index]

    def run(steps: int) -> int:
        ends = 0
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(actions)
            ends += int(np.count_nonzero(terminated | truncated))
        return ends

    return run, env


def scene_start_s(env: BatchedSeaEnv, clock: Callable[[], float], repeats: int = 20) -> float:
    """Mean time of starting a new episode in one scene of ``env`` (its task's reset and the load) [s]."""
    rng = np.random.default_rng(12345)
    start = clock()
    for k in range(repeats):
        env.task.reset_scene(k % env.num_envs, rng)
    return (clock() - start) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="eadrl/SeaMultiVessel-v0", choices=list(SUPPORTED_ENVS), help="the single env")
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 8, 64], help="numbers of scenes B")
    parser.add_argument("--steps", type=int, default=50, help="steps per scene in each chunk")
    parser.add_argument("--chunks", type=int, default=10, help="alternations single / batched per B")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--clock", choices=("wall", "cpu"), default="wall", help="cpu: process CPU time (steadier on a shared machine)"
    )
    parser.add_argument("--kernels", choices=("numpy", "numba"), default="numpy", help="MaritimeConfig.kernels of both")
    args = parser.parse_args()
    config = {"kernels": args.kernels}
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "unknown"
    print(f"# {cpu_name()}, {os.cpu_count()} cpus, python {platform.python_version()}, numpy {version('numpy')}")
    print(f"# OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, cpu affinity {affinity}")
    print(
        f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}  {args.env}, zero action, seed {args.seed}, "
        f"{args.kernels} kernels"
    )
    print(f"# {args.chunks} chunks of {args.steps} steps per scene, single and batched alternating, {args.clock} clock")
    print("| B | single envs: scene-steps/s | batched: scene-steps/s | speed-up | batched: share of time in episode starts |")
    print("|---:|---:|---:|---:|---:|")
    for n in args.batch:
        single = single_envs(args.env, n, args.seed, config)
        batched, env = batched_env(args.env, n, args.seed, config)
        rates: tuple[list[float], list[float]] = ([], [])
        batched_time, starts = 0.0, 0
        for _ in range(args.chunks):
            for index, run in enumerate((single, batched)):
                start = clock()
                ends = run(args.steps)
                elapsed = clock() - start
                rates[index].append(n * args.steps / elapsed)
                if index == 1:
                    batched_time, starts = batched_time + elapsed, starts + ends
        share = starts * scene_start_s(env, clock) / batched_time
        ratio = statistics.median(b / s for s, b in zip(*rates, strict=True))
        single_rate, batched_rate = (statistics.median(r) for r in rates)
        print(f"| {n} | {single_rate:,.0f} | {batched_rate:,.0f} | {ratio:.1f} | {share:.0%} |")


if __name__ == "__main__":
    main()
