"""The road benchmarks refuse bad arguments with one line naming the argument (the benchmarks themselves are run by
hand, their results recorded in BENCHMARKS.md)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.mark.parametrize(
    ("script", "args", "expected"),
    [
        ("bench_road.py", ["--steps", "0"], "--steps must be at least 1, got 0"),
        ("bench_road.py", ["--rounds", "0"], "--rounds must be at least 1, got 0"),
        ("bench_road.py", ["--env", "Pendulum-v1"], "--env Pendulum-v1: not a road env"),
        ("profile_road_step.py", ["--steps", "0"], "--steps must be at least 1, got 0"),
        ("profile_road_step.py", ["--env", "eadrl/SeaEncounter-v0"], "--env eadrl/SeaEncounter-v0: not a road env"),
        ("count_road_step.py", ["--steps", "0"], "--steps must be at least 1, got 0"),
        ("count_road_step.py", ["--env", "eadrl/SeaEncounter-v0"], "--env eadrl/SeaEncounter-v0: not a road env"),
    ],
)
def test_bad_arguments_are_refused(script: str, args: list[str], expected: str) -> None:
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), *args], capture_output=True, text=True)
    assert done.returncode != 0 and expected in done.stderr, done.stderr[-500:]


def test_count_road_step_names_the_missing_tools() -> None:
    """Without valgrind on PATH the counter stops at once with one line naming it, before any env is opened."""
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / "count_road_step.py")], capture_output=True, text=True, env={"PATH": ""}
    )
    assert done.returncode != 0 and "needs valgrind, callgrind_annotate, cc on PATH" in done.stderr, done.stderr[-500:]
