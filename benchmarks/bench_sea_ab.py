"""Old against new sea code in one process: the speed-up of a change as a ratio, robust to a loaded machine.

Loads the ``eadrl`` package of two source trees (e.g. a ``git worktree`` of the commit before a change, and this
checkout) into one process, builds the same envs from each, and steps them in alternating chunks on the same
trajectories (zero action, resets as episodes end, the infos and traces built as usual), so both see the same
load. Prints the median µs per step of each and the median of the per-chunk ratios old / new. Usage::

    git worktree add /tmp/sea_old e4f8867
    OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/bench_sea_ab.py --old /tmp/sea_old --chunks 40 --steps 200

``--scenes 64`` adds the batched env of 64 five-vessel scenes (``BatchedSeaEnv``, autoreset in the same step; µs
per scene-step), for trees that have it.

The envs are built from their classes (no ``gym.make`` wrappers). Absolute figures from a loaded machine mean
little; the ratio is the result. ``--new-kernels numba`` builds the new tree's envs with ``kernels: numba`` (the
compiled kernels; the first process compiles them, before the timing starts), ``--old-kernels numba`` the old
tree's (a tree that has the setting).
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def load(tree: Path) -> tuple[ModuleType, ModuleType, ModuleType | None]:
    """The sea env, scenario and batched-env modules of the ``eadrl`` package in ``tree`` (a fresh import; None for
    the batched env of a tree without one)."""
    for name in [m for m in sys.modules if m == "eadrl" or m.startswith("eadrl.")]:
        del sys.modules[name]
    sys.path.insert(0, str(tree))
    try:
        envs = importlib.import_module("eadrl.envs.maritime.envs")
        scenario = importlib.import_module("eadrl.envs.maritime.scenario")
        try:
            batched: ModuleType | None = importlib.import_module("eadrl.envs.maritime.batched")
        except ModuleNotFoundError:
            batched = None
    finally:
        sys.path.remove(str(tree))
    if not str(envs.__file__).startswith(str(tree)):
        raise RuntimeError(f"imported {envs.__file__}, not from {tree}")
    return envs, scenario, batched


def traffic_scene(scenario: ModuleType, rng: np.random.Generator, n_vessels: int) -> object:
    """The random traffic scene of ``bench_sea.py`` (every vessel controlled), from a given scenario module."""
    vessels: list = []
    while len(vessels) < n_vessels:
        centre = rng.uniform(-3000.0, 3000.0, 2)
        course = rng.uniform(-np.pi, np.pi)
        direction = np.array([np.cos(course), np.sin(course)])
        start = centre - 4000.0 * direction
        if all(np.hypot(*(start - v.waypoints_m[0])) > 300.0 for v in vessels):
            path = np.stack((start, centre + 4000.0 * direction))
            vessels.append(scenario.VesselSpec(f"v{len(vessels)}", path, rng.uniform(5.5, 8.5)))
    return scenario.Scenario(f"traffic_{n_vessels}", tuple(vessels), duration_s=1800.0)


def runners(
    modules: tuple[ModuleType, ModuleType, ModuleType | None],
    steps: int,
    vessels: list[int],
    scenes: int,
    config: dict[str, str],
) -> dict[str, tuple[Callable[[], None], int]]:
    """Per env, a function that runs ``steps`` more steps of it (built with the config overrides ``config``) and the
    scene-steps of each of its steps (B for the batched env of ``scenes`` scenes, left out for 0 scenes)."""
    envs, scenario, batched = modules

    def gym_env(cls: type) -> Callable[[], None]:
        env = cls(config=config)
        env.reset(seed=0)
        action = np.zeros(env.action_space.shape, dtype=np.float32)

        def run() -> None:
            for _ in range(steps):
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()

        return run

    def parallel(n: int) -> Callable[[], None]:
        env = envs.SeaParallelEnv(config={"n_vessels": n, **config})
        rng = np.random.default_rng(0)
        scenes = [traffic_scene(scenario, rng, n) for _ in range(4)]
        env.reset(seed=0, options={"scenario": scenes[0]})
        zero = np.zeros(2, dtype=np.float32)
        episodes = [0]

        def run() -> None:
            for _ in range(steps):
                env.step({agent: zero for agent in env.agents})
                if not env.agents:
                    episodes[0] += 1
                    env.reset(options={"scenario": scenes[episodes[0] % len(scenes)]})

        return run

    def batched_env(n: int) -> Callable[[], None]:
        if batched is None:
            raise RuntimeError("--scenes: the old tree has no batched sea env")
        env = batched.BatchedSeaEnv(n, "eadrl/SeaMultiVessel-v0", config, autoreset_mode="SameStep")
        env.reset(seed=0)
        actions = np.zeros((n, env.single_action_space.shape[0]), dtype=np.float32)

        def run() -> None:
            for _ in range(steps):
                env.step(actions)

        return run

    out = {
        "`eadrl/SeaEncounter-v0`": (gym_env(envs.SeaEncounterEnv), 1),
        "`eadrl/SeaMultiVessel-v0` (5 controlled)": (gym_env(envs.SeaMultiVesselEnv), 1),
    }
    out.update({f"parallel env, traffic scene of {n}": (parallel(n), 1) for n in vessels})
    if scenes:
        out[f"batched env of {scenes} `eadrl/SeaMultiVessel-v0` scenes (per scene-step)"] = (batched_env(scenes), scenes)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--old", type=Path, required=True, help="source tree of the code before the change")
    parser.add_argument("--new", type=Path, default=ROOT, help="source tree of the changed code (default: this one)")
    parser.add_argument("--chunks", type=int, default=40, help="alternations old / new per env")
    parser.add_argument("--steps", type=int, default=200, help="env steps per chunk")
    parser.add_argument("--vessels", type=int, nargs="+", default=[5, 20], help="traffic scene sizes (parallel env)")
    parser.add_argument("--new-kernels", choices=("numpy", "numba"), help="the new tree's MaritimeConfig.kernels")
    parser.add_argument("--old-kernels", choices=("numpy", "numba"), help="the old tree's MaritimeConfig.kernels")
    parser.add_argument(
        "--scenes", type=int, default=0, help="also the batched env of this many five-vessel scenes (0: not run)"
    )
    args = parser.parse_args()
    old_config = {} if args.old_kernels is None else {"kernels": args.old_kernels}
    old = runners(load(args.old.resolve()), args.steps, args.vessels, args.scenes, old_config)
    new_config = {} if args.new_kernels is None else {"kernels": args.new_kernels}
    new = runners(load(args.new.resolve()), args.steps, args.vessels, args.scenes, new_config)
    times: dict[str, tuple[list[float], list[float]]] = {name: ([], []) for name in old}
    for _ in range(args.chunks):
        for name in old:
            for (run, scene_steps), out in ((old[name], times[name][0]), (new[name], times[name][1])):
                start = time.perf_counter()
                run()
                out.append((time.perf_counter() - start) / (args.steps * scene_steps))
    print(
        f"# {args.chunks} chunks of {args.steps} steps per env, old ({args.old}, config {old_config}) and new "
        f"({args.new}, config {new_config}) alternating"
    )
    print("| env | old µs/step (median) | new µs/step (median) | speed-up (median of per-chunk old / new) |")
    print("|---|---:|---:|---:|")
    for name, (before, after) in times.items():
        ratio = statistics.median(a / b for a, b in zip(before, after, strict=True))
        print(f"| {name} | {statistics.median(before) * 1e6:,.0f} | {statistics.median(after) * 1e6:,.0f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
