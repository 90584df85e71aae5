"""Instructions per SUMO step of a road env, inside and outside ``simulationStep``, counted by callgrind.

Wall-clock timings of the road env's Python are noisy on a busy machine; instruction counts are not. This script
runs itself under ``valgrind --tool=callgrind`` with collection off, steps the env ``--steps`` decisions at the zero
action (resets, which end episodes, are not counted), and reports the instructions per SUMO step in all, inside
``libsumo::Simulation::step`` and outside it (the env's own Python, TraCI calls included). Same env, seed and steps:
the same count to a fraction of a percent, so changes of a few thousand instructions per step show. Needs valgrind
and a C compiler (for the two-function library that switches collection on and off around the steps).

Usage::

    OMP_NUM_THREADS=1 python benchmarks/count_road_step.py --steps 300
    python benchmarks/count_road_step.py --env eadrl/RoadAdverse-v0 --config hyperparams/env_configs/road_lane.yaml
"""

from __future__ import annotations

import argparse
import ctypes
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from eadrl.evaluation.compare import world_of

#: the C function of a bare SUMO step
SUMO_STEP = "libsumo::Simulation::step("
_TOGGLE_SOURCE = "#include <valgrind/callgrind.h>\nvoid toggle_collect(void) { CALLGRIND_TOGGLE_COLLECT; }\n"


def _toggle_library(directory: Path) -> ctypes.CDLL:
    source, library = directory / "toggle.c", directory / "toggle.so"
    source.write_text(_TOGGLE_SOURCE)
    subprocess.run(["cc", "-O1", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    return ctypes.CDLL(str(library))


def run_steps(env_id: str, config: str | None, steps: int, seed: int, directory: Path) -> int:
    """Step the env under callgrind, collecting only inside ``env.step``; the SUMO steps taken."""
    import numpy as np
    from bench_road import open_road_env

    toggle = _toggle_library(directory).toggle_collect
    env = open_road_env(env_id, config)
    task = env.task
    env.reset(seed=seed)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    sumo_steps = 0
    try:
        for k in range(steps):
            before = task.metrics["sumo_steps"]
            toggle()
            _, _, terminated, truncated, _ = env.step(action)
            toggle()
            sumo_steps += task.metrics["sumo_steps"] - before
            if terminated or truncated:
                env.reset(seed=seed + 1 + k)
    finally:
        env.close()
    return sumo_steps


def _inclusive_counts(out_file: Path) -> tuple[int, int]:
    """(all instructions, those inside :data:`SUMO_STEP`) of a callgrind output file."""
    report = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out_file)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    total = int(re.search(r"^\s*([\d,]+).*PROGRAM TOTALS", report, re.M).group(1).replace(",", ""))  # type: ignore[union-attr]
    sumo = max(
        (int(line.split()[0].replace(",", "")) for line in report.splitlines() if SUMO_STEP in line and "(" in line),
        default=0,
    )
    if sumo == 0:
        raise SystemExit(f"{out_file}: no {SUMO_STEP}...) in the callgrind report (libsumo without symbols?)")
    return total, sumo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="eadrl/RoadHighway-v0", help="a road env id")
    parser.add_argument("--config", default=None, help="a YAML file of the env's settings (RoadConfig fields)")
    parser.add_argument("--steps", type=int, default=300, help="env decisions counted")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--inner", metavar="FILE", help=argparse.SUPPRESS)  # under callgrind: write the SUMO steps here
    args = parser.parse_args()
    if args.steps < 1:
        parser.error(f"--steps must be at least 1, got {args.steps}")
    if world_of(args.env) != "road":
        parser.error(f"--env {args.env}: not a road env (an eadrl/Road* id)")
    missing = [tool for tool in ("valgrind", "callgrind_annotate", "cc") if shutil.which(tool) is None]
    if missing and not args.inner:
        parser.error(f"needs {', '.join(missing)} on PATH (valgrind and a C compiler)")
    if args.inner:
        sumo_steps = run_steps(args.env, args.config, args.steps, args.seed, Path(args.inner).parent)
        Path(args.inner).write_text(str(sumo_steps))
        return
    with tempfile.TemporaryDirectory() as directory:
        steps_file, out_file = Path(directory) / "sumo_steps", Path(directory) / "callgrind.out"
        command = [sys.executable, __file__, "--env", args.env, "--steps", str(args.steps), "--seed", str(args.seed)]
        if args.config:
            command += ["--config", args.config]
        subprocess.run(
            ["valgrind", "--tool=callgrind", "--collect-atstart=no", f"--callgrind-out-file={out_file}", "--quiet",
             *command, "--inner", str(steps_file)],
            check=True,
        )  # fmt: skip
        sumo_steps = int(steps_file.read_text())
        total, sumo = _inclusive_counts(out_file)
    print(f"env {args.env}{f' with {args.config}' if args.config else ''}: {args.steps} decisions, {sumo_steps} SUMO steps")
    print(f"instructions per SUMO step: {total / sumo_steps:,.0f} in all, {sumo / sumo_steps:,.0f} in simulationStep, "
          f"{(total - sumo) / sumo_steps:,.0f} outside it")  # fmt: skip


if __name__ == "__main__":
    main()
