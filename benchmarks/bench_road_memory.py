"""Memory soak of the road envs: does the process grow with every reset?

For each env id (``--env``, repeatable; default ``eadrl/RoadHighway-v0`` and ``eadrl/RoadAdverse-v0``, whose
default scenario is ``adverse``):

* **RSS pass**: ``--resets`` resets (default 2,000), each followed by ``--steps-per-reset`` random-action steps
  (default 5; fewer if the episode ends first). After a warm-up of ``--warmup`` resets (default 100: warm states
  built, caches filled, allocator arenas grown), the process's resident set (``/proc/self/statm``) is sampled
  every ``--sample-every`` resets (default 100), together with glibc's ``mallinfo2`` (bytes malloc has handed out
  and not got back: SUMO's C++ heap, numpy buffers and Python's large objects; pymalloc's small-object arenas
  are mmapped apart and are not counted there). The slope is a least-squares fit, bytes per reset.
* **tracemalloc pass**: on the same env, ``--trace-resets`` more resets (default 500) with ``tracemalloc`` on:
  the Python heap (``tracemalloc.get_traced_memory``) and the RSS are sampled as above and fitted, and a snapshot
  after the pass's warm-up is compared with one at its end (the allocation sites that grew most, by line). A flat
  Python heap under a growing RSS or malloc figure points at the native side (libsumo); a growing Python heap
  names its own lines.
* **bare SUMO pass** (``--bare-loads``, default 1,000; 0 skips): the same env's libsumo simulation reloaded that
  many times with nothing of the env around it: ``simulation.load`` with the task's arguments and a warm state
  (what every reset does), then ``simulation.loadState`` of a warm state into the running simulation (for
  comparison); malloc's bytes in use and the RSS are sampled and fitted as above. Growth here is SUMO's own.

Target (the issue): memory flat over 2,000 resets. The JSON report (``--out``) holds every sample; stdout has a
short table. Usage::

    python benchmarks/bench_road_memory.py --out memory.json
    python benchmarks/bench_road_memory.py --env eadrl/RoadAdverse-v0 --resets 2000 --steps-per-reset 5 --out m.json
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import datetime
import gc
import json
import os
import platform
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from machine import cpu_name, version

import eadrl  # noqa: F401  (registers the env ids)

DEFAULT_ENVS = ("eadrl/RoadHighway-v0", "eadrl/RoadAdverse-v0")
PAGE_BYTES = os.sysconf("SC_PAGE_SIZE")


def rss_bytes() -> int:
    """The process's resident set size [bytes] (second field of ``/proc/self/statm``, in pages)."""
    with open("/proc/self/statm", encoding="ascii") as statm:
        return int(statm.read().split()[1]) * PAGE_BYTES


class _MallInfo2(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_size_t)
        for name in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")
    ]


def malloc_probe() -> Callable[[], int] | None:
    """A function giving glibc's bytes in use (``uordblks + hblkhd`` of ``mallinfo2``), or None off glibc >= 2.33."""
    name = ctypes.util.find_library("c")
    if not name:
        return None
    libc = ctypes.CDLL(name)
    function = getattr(libc, "mallinfo2", None)
    if function is None:
        return None
    function.restype = _MallInfo2

    def in_use() -> int:
        info = function()
        return int(info.uordblks + info.hblkhd)

    return in_use


def slope_per_reset(resets: list[int], values: list[int]) -> float:
    """Least-squares slope of ``values`` against ``resets`` [bytes per reset] (0 with fewer than two samples)."""
    if len(resets) < 2:
        return 0.0
    return float(np.polyfit(np.asarray(resets, dtype=np.float64), np.asarray(values, dtype=np.float64), 1)[0])


def episode(env: gym.Env, seed: int, steps: int) -> int:
    """One reset and up to ``steps`` random-action steps; the steps taken."""
    env.reset(seed=seed)
    for k in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            return k + 1
    return steps


def rss_pass(
    env: gym.Env, resets: int, steps: int, warmup: int, every: int, seed: int, malloc: Callable[[], int] | None
) -> dict[str, Any]:
    """Resets with a few steps each; RSS (and malloc's bytes in use) sampled every ``every`` resets after ``warmup``."""
    samples: list[dict[str, int]] = []
    taken = 0
    start = time.perf_counter()
    for k in range(1, resets + 1):
        taken += episode(env, seed + k, steps)
        if k >= warmup and (k - warmup) % every == 0:
            gc.collect()
            samples.append({"reset": k, "rss_bytes": rss_bytes(), **({"malloc_bytes": malloc()} if malloc else {})})
    elapsed = time.perf_counter() - start
    xs = [s["reset"] for s in samples]
    result: dict[str, Any] = {
        "resets": resets,
        "steps_taken": taken,
        "wall_s": elapsed,
        "samples": samples,
        "rss_start_bytes": samples[0]["rss_bytes"],
        "rss_end_bytes": samples[-1]["rss_bytes"],
        "rss_slope_bytes_per_reset": slope_per_reset(xs, [s["rss_bytes"] for s in samples]),
    }
    if malloc:
        result["malloc_start_bytes"] = samples[0]["malloc_bytes"]
        result["malloc_end_bytes"] = samples[-1]["malloc_bytes"]
        result["malloc_slope_bytes_per_reset"] = slope_per_reset(xs, [s["malloc_bytes"] for s in samples])
    return result


def trace_pass(
    env: gym.Env, resets: int, steps: int, warmup: int, every: int, seed: int, frames: int, top: int
) -> dict[str, Any]:
    """Resets under tracemalloc: Python-heap and RSS slopes, and the allocation sites that grew most."""
    tracemalloc.start(frames)
    try:
        for k in range(warmup):
            episode(env, seed + k, steps)
        gc.collect()
        first = tracemalloc.take_snapshot()
        samples: list[dict[str, int]] = []
        for k in range(resets + 1):
            if k % every == 0:
                gc.collect()
                samples.append({"reset": k, "python_heap_bytes": tracemalloc.get_traced_memory()[0], "rss_bytes": rss_bytes()})
            if k < resets:
                episode(env, seed + warmup + k, steps)
        gc.collect()
        last = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
    ignore = [tracemalloc.Filter(False, tracemalloc.__file__), tracemalloc.Filter(False, "<frozen importlib._bootstrap*>")]
    diffs = last.filter_traces(ignore).compare_to(first.filter_traces(ignore), "traceback" if frames > 1 else "lineno")
    sites = [
        {
            "site": " <- ".join(f"{Path(f.filename).name}:{f.lineno}" for f in d.traceback),
            "file": d.traceback[0].filename,
            "line": d.traceback[0].lineno,
            "size_diff_bytes": d.size_diff,
            "count_diff": d.count_diff,
            "bytes_per_reset": d.size_diff / resets,
        }
        for d in diffs[:top]
    ]
    xs = [s["reset"] for s in samples]
    return {
        "warmup": warmup,
        "resets": resets,
        "samples": samples,
        "python_heap_start_bytes": samples[0]["python_heap_bytes"],
        "python_heap_end_bytes": samples[-1]["python_heap_bytes"],
        "python_heap_slope_bytes_per_reset": slope_per_reset(xs, [s["python_heap_bytes"] for s in samples]),
        "rss_slope_bytes_per_reset": slope_per_reset(xs, [s["rss_bytes"] for s in samples]),
        "snapshot_diff_bytes": sum(d.size_diff for d in diffs),
        "top_sites": sites,
    }


def bare_pass(
    env: gym.Env, loads: int, how: str, warmup: int, every: int, seed: int, malloc: Callable[[], int] | None
) -> dict[str, Any]:
    """Reload the env's SUMO simulation ``loads`` times (``how``: "load" or "loadState"), nothing else; slopes."""
    task = env.unwrapped.task  # type: ignore[attr-defined]
    scale = task.config.traffic_scale
    states = [str(path) for path in task.warm_states(scale)]
    samples: list[dict[str, int]] = []
    start = time.perf_counter()
    for k in range(1, loads + 1):
        state = states[k % len(states)]
        if how == "load":
            task.session.load([*task.sumo_args(scale, seed + k), "--load-state", state])
        else:
            task.session.api.simulation.loadState(state)
        if k >= warmup and (k - warmup) % every == 0:
            gc.collect()
            samples.append({"reset": k, "rss_bytes": rss_bytes(), **({"malloc_bytes": malloc()} if malloc else {})})
    xs = [s["reset"] for s in samples]
    result: dict[str, Any] = {
        "how": how,
        "loads": loads,
        "ms_per_load": (time.perf_counter() - start) / loads * 1e3,
        "samples": samples,
        "rss_slope_bytes_per_reset": slope_per_reset(xs, [s["rss_bytes"] for s in samples]),
    }
    if malloc:
        result["malloc_slope_bytes_per_reset"] = slope_per_reset(xs, [s["malloc_bytes"] for s in samples])
    return result


def kib(value: float) -> str:
    return f"{value / 1024:,.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", action="append", help=f"env id, repeatable (default: {', '.join(DEFAULT_ENVS)})")
    parser.add_argument("--config", default="{}", help='config overrides of every env as JSON: \'{"scenario": "cut_in"}\'')
    parser.add_argument("--resets", type=int, default=2000, help="resets of the RSS pass")
    parser.add_argument("--steps-per-reset", type=int, default=5, help="random-action steps after each reset")
    parser.add_argument("--warmup", type=int, default=100, help="resets before the first sample")
    parser.add_argument("--sample-every", type=int, default=100)
    parser.add_argument("--trace-resets", type=int, default=500, help="resets of the tracemalloc pass (0 skips it)")
    parser.add_argument("--trace-warmup", type=int, default=50, help="resets under tracemalloc before the first snapshot")
    parser.add_argument("--trace-frames", type=int, default=1, help="frames per traceback (1: group by line)")
    parser.add_argument("--bare-loads", type=int, default=1000, help="bare SUMO reloads of each kind (0 skips)")
    parser.add_argument("--top", type=int, default=10, help="allocation sites to report")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="JSON report")
    args = parser.parse_args()
    for name, count in (("--resets", args.resets), ("--bare-loads", args.bare_loads or 1_000_000)):
        if count < args.warmup + args.sample_every:
            parser.error(f"{name} must be at least --warmup + --sample-every (two samples)")
    env_ids = args.env or list(DEFAULT_ENVS)
    config = json.loads(args.config)
    malloc = malloc_probe()
    report: dict[str, Any] = {
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{cpu_name()}, {os.cpu_count()} cores, {platform.machine()}",
        "python": platform.python_version(),
        "versions": {p: version(p) for p in ("libsumo", "eclipse-sumo", "gymnasium", "numpy")},
        "settings": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "envs": {},
    }
    for env_id in env_ids:
        env = gym.make(env_id, config=config)
        env.action_space.seed(args.seed)
        try:
            soak = rss_pass(env, args.resets, args.steps_per_reset, args.warmup, args.sample_every, args.seed, malloc)
            traced = None
            if args.trace_resets:
                traced = trace_pass(
                    env,
                    args.trace_resets,
                    args.steps_per_reset,
                    args.trace_warmup,
                    args.sample_every,
                    args.seed + 10 * args.resets,
                    args.trace_frames,
                    args.top,
                )
            bare = [
                bare_pass(env, args.bare_loads, how, args.warmup, args.sample_every, args.seed + 20 * args.resets, malloc)
                for how in (("load", "loadState") if args.bare_loads else ())
            ]
        finally:
            env.close()
        report["envs"][env_id] = {"rss_pass": soak, "tracemalloc_pass": traced, "bare_sumo_passes": bare}
        if args.out:  # written after every env, so a long run leaves what it measured
            args.out.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")

    versions = ", ".join(f"{k} {v}" for k, v in report["versions"].items())
    print(f"machine: {report['machine']}; python {report['python']}, {versions}")
    print(
        f"{args.resets} resets x {args.steps_per_reset} random steps, samples every {args.sample_every} after {args.warmup}; "
        f"tracemalloc pass {args.trace_resets} resets"
    )
    print()
    print("| env | RSS start [MiB] | RSS end [MiB] | RSS slope [B/reset] | malloc slope [B/reset] | Python heap [B/reset] |")
    print("|---|---:|---:|---:|---:|---:|")
    for env_id, result in report["envs"].items():
        soak, traced = result["rss_pass"], result["tracemalloc_pass"]
        malloc_slope = f"{soak['malloc_slope_bytes_per_reset']:,.0f}" if "malloc_slope_bytes_per_reset" in soak else "n/a"
        heap = f"{traced['python_heap_slope_bytes_per_reset']:,.0f}" if traced else "n/a"
        print(
            f"| `{env_id}` | {soak['rss_start_bytes'] / 2**20:,.1f} | {soak['rss_end_bytes'] / 2**20:,.1f} "
            f"| {soak['rss_slope_bytes_per_reset']:,.0f} | {malloc_slope} | {heap} |"
        )
    if args.bare_loads:
        print()
        print(f"bare SUMO, {args.bare_loads} reloads each, nothing else:")
        print()
        print("| env | reload | ms per reload | RSS slope [B/reload] | malloc slope [B/reload] |")
        print("|---|---|---:|---:|---:|")
        for env_id, result in report["envs"].items():
            for bare in result["bare_sumo_passes"]:
                bare_malloc = bare.get("malloc_slope_bytes_per_reset")
                malloc_slope = "n/a" if bare_malloc is None else f"{bare_malloc:,.0f}"
                print(
                    f"| `{env_id}` | `simulation.{bare['how']}` | {bare['ms_per_load']:.1f} "
                    f"| {bare['rss_slope_bytes_per_reset']:,.0f} | {malloc_slope} |"
                )
    for env_id, result in report["envs"].items():
        traced = result["tracemalloc_pass"]
        if not traced:
            continue
        print()
        print(f"{env_id}: top growing Python allocation sites over {traced['resets']} resets (KiB, blocks)")
        for site in traced["top_sites"]:
            print(f"  {kib(site['size_diff_bytes']):>9} KiB {site['count_diff']:+7d}  {site['site']}")
    if args.out:
        print(f"\nreport: {args.out}")


if __name__ == "__main__":
    main()
