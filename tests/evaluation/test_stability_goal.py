"""``scripts/stability_goal.py``: the goal rows and the dispersion across time by segment, on a hand-made run tree."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.script_loading import load_script, run_script


def _run(env_dir: Path, label: str, seed: int, returns: list[float], collisions: list[float] | None = None) -> None:
    """One finished run folder: one evaluation episode per 1,000 steps with the given returns (and collisions)."""
    run = env_dir / label / f"seed_{seed}"
    run.mkdir(parents=True)
    flags = collisions or [0.0] * len(returns)
    rows = ["step,episode,seed,return,collision"] + [
        f"{1000 * k},0,2000000,{r},{c}" for k, (r, c) in enumerate(zip(returns, flags, strict=True))
    ]
    (run / "evaluations.csv").write_text("\n".join(rows) + "\n")
    (run / "done.json").write_text(json.dumps({"label": label, "seed": seed}))


def test_segment_dispersion_is_the_iqr_of_each_segments_differences(tmp_path: Path) -> None:
    # differences of run A: +0, +4, +0, +4 over 0-2000 and 2000-4000; run B: steady climbing by 2 (IQR 0)
    _run(tmp_path, "X", 0, [0.0, 0.0, 4.0, 4.0, 8.0])
    _run(tmp_path, "X", 1, [0.0, 2.0, 4.0, 6.0, 8.0])
    module = load_script("stability_goal")
    segments = module.segment_dispersion({"algorithms": {"X": {}}}, tmp_path, [0, 2000, 4000])
    # one segment of run A holds the differences {0, 4}: IQR (linear) = 2; run B's are {2, 2}: 0; mean over runs 1
    assert [segment["mean"] for segment in segments["X"]] == pytest.approx([1.0, 1.0])


def test_window_means_pool_the_runs_episodes_between_both_ends(tmp_path: Path) -> None:
    _run(tmp_path, "X", 0, [10.0, 20.0, 30.0, 40.0], [0.0, 1.0, 0.0, 0.0])
    _run(tmp_path, "X", 1, [0.0, 0.0, -30.0, 50.0], [0.0, 0.0, 1.0, 0.0])
    module = load_script("stability_goal")
    cells = module.window_means({"algorithms": {"X": {}}}, tmp_path, [(1000, 2000), (3000, 3000), (5000, 9000)])
    # steps 1000-2000: returns 20, 30, 0, -30 (mean 5), two of four collided; step 3000: 40 and 50; none after
    assert cells["X"] == ["5.0; 50 %", "45.0; 0 %", "-"]


@pytest.mark.parametrize(
    ("option", "bad", "expected"),
    [("--segments", bad, "strictly increasing env steps|comma-separated env steps") for bad in ("0", "0,0", "15000,0", "0,a")]
    + [("--windows", bad, "a window of env steps|must not be after its last") for bad in ("3000", "15000-3000", "a-b")],
)  # fmt: skip
def test_bad_segments_and_windows_are_refused_with_what_was_expected(
    tmp_path: Path, option: str, bad: str, expected: str
) -> None:
    (tmp_path / "stability.json").write_text("{}")
    done = run_script("stability_goal", str(tmp_path / "stability.json"), option, bad)
    assert done.returncode == 2 and re.search(expected, done.stderr)
