"""Where a road env step's time goes: SUMO's own step with and without the ego, and the env's Python around it.

``bench_road.py`` gives the ratio of the env's speed to bare ``simulationStep``; this script splits the env's step
to show what bounds that ratio. Rounds are interleaved, each on its own warm episode; medians over rounds [µs per
SUMO step]:

* **SUMO**: bare ``simulationStep`` with the episode's traffic and no ego (as in ``bench_road.py``); the ego
  pushed with ``moveToXY`` along its bicycle model at the zero action, without the sensor's subscriptions; the same
  with them (``Sensor.subscribe``); and the ``simulationStep`` inside full env steps.
* **Python**: the env's own parts, timed inside full env steps (each listed method wrapped by a timer, which adds
  about 0.3 µs per call; nested parts are listed under their callers and included in them), and everything of
  ``env.step`` outside ``simulationStep``.

Usage::

    python benchmarks/profile_road_step.py --steps 600 --rounds 6 --cpu 0
    python benchmarks/profile_road_step.py --env eadrl/RoadAdverse-v0 --config hyperparams/env_configs/road_lane.yaml
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import traci.constants as tc
from bench_road import open_road_env
from machine import cpu_name, version

import eadrl  # noqa: F401  (registers the ids)
from eadrl.envs.road.envs import RoadEnv
from eadrl.envs.road.sensing import EGO_ID, SENSING_RANGE_M

#: (owner attribute path on the task, method, label) of the timed Python parts, callers before their parts
PARTS: tuple[tuple[str, str, str], ...] = (
    ("", "_sense", "sense (every SUMO step)"),
    ("sensor", "_surroundings", "  nearest cars, contact, conflicts"),
    ("sensor.conflicts", "update", "    conflict tracker"),
    ("route", "project", "  route projection"),
    ("sensor", "_route_frame", "  route frame and guidance"),
    ("", "_complete_perception", "complete (per decision)"),
    ("sensor", "_lane_neighbours", "  neighbours along the lanes"),
    ("", "observe", "observation row"),
    ("layout", "normalise", "normalisation"),
    ("", "trace_rows", "trace row"),
    ("", "_step_terms", "reward terms"),
    ("", "_book_metrics", "episode metrics"),
    ("bicycle", "step", "bicycle model"),
    ("", "weighted_rewards", "weighted rewards"),
)


def _owner(task: Any, path: str) -> Any:
    owner = task
    for name in filter(None, path.split(".")):
        owner = getattr(owner, name)
    return owner


def _timed(function: Callable[..., Any], totals: Counter[str], label: str) -> Callable[..., Any]:
    clock = time.perf_counter

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = clock()
        result = function(*args, **kwargs)
        totals[label] += clock() - start
        return result

    return wrapper


@contextmanager
def timed_parts(task: Any, totals: Counter[str]) -> Iterator[None]:
    """Time the :data:`PARTS` of ``task`` into ``totals`` [s] while inside the block."""
    installed = []
    for path, method, label in PARTS:
        owner = _owner(task, path)
        installed.append((owner, method, method in vars(owner), getattr(owner, method)))
        setattr(owner, method, _timed(getattr(owner, method), totals, label))
    try:
        yield
    finally:
        for owner, method, own_attribute, original in reversed(installed):
            if own_attribute:
                setattr(owner, method, original)
            else:
                delattr(owner, method)


def sumo_round(env: RoadEnv, steps: int, seed: int, ego: bool, subscribed: bool) -> float:
    """µs per ``simulationStep`` of a fresh episode: with the ego pushed by ``moveToXY`` (``ego``) and with or
    without the sensor's subscriptions, or bare (the episode's warm traffic reloaded without the ego)."""
    task = env.task
    env.reset(seed=seed)
    api, bicycle, dt = task.api, task.bicycle, task.config.step_length_s
    if not ego:
        task.session.load(task.episode_sumo_args)
        api = task.session.api
    elif not subscribed:
        api.vehicle.unsubscribeContext(EGO_ID, tc.CMD_GET_VEHICLE_VARIABLE, SENSING_RANGE_M)
        api.vehicle.unsubscribe(EGO_ID)
    start = time.perf_counter()
    for _ in range(steps):
        if ego:
            bicycle.step(0.0, 0.0, dt)
            api.vehicle.moveToXY(EGO_ID, "", -1, bicycle.front_x_m, bicycle.front_y_m, bicycle.sumo_angle_deg, 2)
        api.simulationStep()
    return (time.perf_counter() - start) / steps * 1e6


def env_round(env: RoadEnv, steps: int, seed: int, totals: Counter[str]) -> tuple[float, float, int]:
    """(µs per SUMO step of full env steps, of which µs in ``simulationStep``, SUMO steps) of a fresh episode at
    the zero action; the timed parts add to ``totals`` [s]."""
    task = env.task
    env.reset(seed=seed)
    step_sumo = task.api.simulationStep
    task.api.simulationStep = _timed(step_sumo, totals, "simulationStep")
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    before, in_sumo, elapsed = task.metrics["sumo_steps"], totals["simulationStep"], 0.0
    try:
        with timed_parts(task, totals):
            for _ in range(steps):
                start = time.perf_counter()
                _, _, terminated, truncated, _ = env.step(action)
                elapsed += time.perf_counter() - start
                if terminated or truncated:
                    break
    finally:
        task.api.simulationStep = step_sumo
    sumo_steps = task.metrics["sumo_steps"] - before
    return elapsed / sumo_steps * 1e6, (totals["simulationStep"] - in_sumo) / sumo_steps * 1e6, sumo_steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="eadrl/RoadHighway-v0", help="a road env id")
    parser.add_argument("--config", default=None, help="a YAML file of the env's settings (RoadConfig fields)")
    parser.add_argument("--steps", type=int, default=600, help="env decisions per round (SUMO steps for the SUMO rounds)")
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cpu", type=int, default=None, help="pin the process to this core")
    args = parser.parse_args()
    for name in ("steps", "rounds"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1, got {getattr(args, name)}")
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    env = open_road_env(args.env, args.config)
    task = env.task
    totals: Counter[str] = Counter()
    rows: dict[str, list[float]] = {k: [] for k in ("bare", "ego", "ego+subs", "env", "env sumo")}
    sumo_steps = 0
    try:
        for r in range(args.rounds):
            seed = args.seed + 1000 * r
            rows["bare"].append(sumo_round(env, args.steps, seed, ego=False, subscribed=False))
            rows["ego"].append(sumo_round(env, args.steps, seed, ego=True, subscribed=False))
            rows["ego+subs"].append(sumo_round(env, args.steps, seed, ego=True, subscribed=True))
            per_step, in_sumo, n = env_round(env, args.steps, seed, totals)
            rows["env"].append(per_step)
            rows["env sumo"].append(in_sumo)
            sumo_steps += n
    finally:
        env.close()
    med = {k: statistics.median(v) for k, v in rows.items()}
    print(f"machine: {cpu_name()}, {os.cpu_count()} cores{'' if args.cpu is None else f', pinned to core {args.cpu}'}")
    print(f"eclipse-sumo/libsumo {version('libsumo')}; env {args.env}{f' with {args.config}' if args.config else ''}")
    print(f"rounds: {args.rounds} x {args.steps} decisions, {task.substeps} SUMO step(s) per decision (medians)")
    print()
    print("| SUMO step | µs per SUMO step |")
    print("|---|---:|")
    print(f"| bare `simulationStep`, same traffic, no ego | {med['bare']:.0f} |")
    print(f"| with the ego pushed by `moveToXY`, no subscriptions | {med['ego']:.0f} |")
    print(f"| with the ego and the sensor's subscriptions | {med['ego+subs']:.0f} |")
    print(f"| inside full env steps | {med['env sumo']:.0f} |")
    print(f"| **full env step** | **{med['env']:.0f}** |")
    print(f"| env step outside `simulationStep` | {med['env'] - med['env sumo']:.0f} |")
    print(f"| ratio bare / full env step (the `bench_road.py` ratio) | {med['bare'] / med['env']:.2f} |")
    print(f"| bound of that ratio with no Python at all: bare / with the ego and subscriptions | "
          f"{med['bare'] / med['ego+subs']:.2f} |")  # fmt: skip
    print()
    print("| Python part, inside full env steps | µs per SUMO step |")
    print("|---|---:|")
    for _, _, label in PARTS:
        print(f"| {label.replace('  ', '&nbsp;&nbsp;')} | {totals[label] / sumo_steps * 1e6:.1f} |")


if __name__ == "__main__":
    main()
