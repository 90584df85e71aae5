"""Check a comparison against the EADRL issue's goal: EADRL's dispersion across time and maximum drawdown at most
half of TD3's, with a final IQM inside TD3's interval or above it.

Reads the ``stability.json`` that ``eadrl compare`` writes beside each env's algorithm folders and prints, per env,
one markdown row per algorithm: its values and TD3's (mean over runs [95 % bootstrap interval]), the ratio and
whether the goal holds. Other algorithms and variants in the same file (ablations) get the same rows against TD3.

With ``--after-switch`` the two curve metrics are also computed over the evaluations from EADRL's median switch
step on (the window of the paper's own measure in ``stability.json``), for every algorithm alike: the whole-run
drawdown is dominated by the fall before learning starts, which every algorithm shows.

With ``--segments`` the dispersion across time is also computed per segment of the budget (evaluations from one
boundary to the next, both included), which says in which phase of training a difference arises.

With ``--windows`` each algorithm's evaluation episodes in each window of steps (both ends included), pooled over
its runs, give a mean return and the share of episodes that ended in a collision (a crash on the road).

    python scripts/stability_goal.py runs/study/*/stability.json --after-switch
    python scripts/stability_goal.py runs/study/eadrl-SeaEncounter-v0/stability.json --segments 0,15000,30000,45000,60000
    python scripts/stability_goal.py runs/study/eadrl-RoadAdverse-v0/stability.json --windows 3000-15000 45000-60000
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from eadrl.evaluation.compare import evaluation_curve
from eadrl.evaluation.stability import bootstrap_interval, dispersion_across_time, max_drawdown

#: metric of ``per_run`` -> the largest ratio to TD3's that meets the goal
HALVED = ("dispersion_across_time", "max_drawdown")


def interval(value: dict[str, float]) -> str:
    return f"{value['mean']:.4g} [{value['low']:.4g}, {value['high']:.4g}]"


def goal_rows(stability: dict[str, Any], reference: str = "TD3") -> list[str]:
    """Markdown rows of every algorithm of one ``stability.json`` against ``reference``."""
    algorithms = stability["algorithms"]
    if reference not in algorithms:
        raise ValueError(f"{stability['env']}: no {reference} runs to compare with (algorithms: {sorted(algorithms)})")
    base = algorithms[reference]
    rows = []
    for name, entry in sorted(algorithms.items()):
        if name == reference:
            continue
        checks = []
        for metric in HALVED:
            mine, theirs = entry["per_run"][metric], base["per_run"][metric]
            ratio = mine["mean"] / theirs["mean"] if theirs["mean"] else float("nan")
            checks.append(f"{interval(mine)} vs {interval(theirs)}: {ratio:.2f}x, {'met' if ratio <= 0.5 else 'not met'}")
        mine_iqm, their_iqm = entry["final_iqm"], base["final_iqm"]
        inside = mine_iqm["point"] >= their_iqm["low"]
        checks.append(
            f"{mine_iqm['point']:.4g} [{mine_iqm['low']:.4g}, {mine_iqm['high']:.4g}] vs "
            f"{their_iqm['point']:.4g} [{their_iqm['low']:.4g}, {their_iqm['high']:.4g}]: {'met' if inside else 'not met'}"
        )
        rows.append(
            f"| {stability['env']} | {name} ({entry['n_runs']}) vs {reference} ({base['n_runs']}) | "
            + " | ".join(checks)
            + " |"
        )
    return rows


def after_switch(stability: dict[str, Any], env_dir: Path) -> dict[str, dict[str, dict[str, float]]]:
    """Per algorithm, dispersion across time and maximum drawdown over the evaluations from the window's start."""
    start = float(stability["paper_std_window_steps"][0])
    result: dict[str, dict[str, dict[str, float]]] = {}
    for name in stability["algorithms"]:
        per_run: dict[str, list[float]] = {metric: [] for metric in HALVED}
        for done in sorted((env_dir / name).glob("seed_*/done.json")):
            steps, values = evaluation_curve(done.parent)
            keep = steps >= start
            per_run["dispersion_across_time"].append(dispersion_across_time(steps[keep], values[keep]))
            per_run["max_drawdown"].append(max_drawdown(values[keep]))
        result[name] = {}
        for metric, values_ in per_run.items():
            mean, low, high = bootstrap_interval(np.array(values_), np.mean)
            result[name][metric] = {"mean": mean, "low": low, "high": high}
    return result


def segment_dispersion(stability: dict[str, Any], env_dir: Path, boundaries: list[int]) -> dict[str, list[dict[str, float]]]:
    """Per algorithm, the dispersion across time over each segment [boundaries[k], boundaries[k + 1]] (env steps)."""
    result: dict[str, list[dict[str, float]]] = {}
    for name in stability["algorithms"]:
        per_segment: list[list[float]] = [[] for _ in boundaries[1:]]
        for done in sorted((env_dir / name).glob("seed_*/done.json")):
            steps, values = evaluation_curve(done.parent)
            for k, (low, high) in enumerate(itertools.pairwise(boundaries)):
                keep = (steps >= low) & (steps <= high)
                per_segment[k].append(dispersion_across_time(steps[keep], values[keep]))
        result[name] = []
        for values_ in per_segment:
            mean, low_, high_ = bootstrap_interval(np.array(values_), np.mean)
            result[name].append({"mean": mean, "low": low_, "high": high_})
    return result


def window_means(stability: dict[str, Any], env_dir: Path, windows: list[tuple[int, int]]) -> dict[str, list[str]]:
    """Per algorithm and window (first, last env step), "mean return; collision share" of its evaluation episodes."""
    result: dict[str, list[str]] = {}
    for name in stability["algorithms"]:
        runs = [pd.read_csv(done.parent / "evaluations.csv") for done in sorted((env_dir / name).glob("seed_*/done.json"))]
        episodes = pd.concat(runs, ignore_index=True)
        cells = []
        for first, last in windows:
            inside = episodes[(episodes["step"] >= first) & (episodes["step"] <= last)]
            if inside.empty:
                cells.append("-")
                continue
            collided = (inside["collision"].fillna(0.0) > 0).mean()
            cells.append(f"{inside['return'].mean():.1f}; {100 * collided:.0f} %")
        result[name] = cells
    return result


def window_list(text: str) -> tuple[int, int]:
    """``"3000-15000"`` -> (3000, 15000): a first and a last env step, the first not after the last."""
    try:
        first, last = (int(part) for part in text.split("-"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a window of env steps such as 3000-15000, got {text!r}") from None
    if first > last:
        raise argparse.ArgumentTypeError(f"a window's first step must not be after its last, got {text!r}")
    return first, last


def boundary_list(text: str) -> list[int]:
    """``"0,15000,30000"`` -> [0, 15000, 30000]: at least two strictly increasing env steps."""
    try:
        boundaries = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated env steps such as 0,15000,30000, got {text!r}") from None
    if len(boundaries) < 2 or any(b <= a for a, b in itertools.pairwise(boundaries)):
        raise argparse.ArgumentTypeError(f"expected at least two strictly increasing env steps, got {text!r}")
    return boundaries


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+", type=Path, help="stability.json files written by eadrl compare")
    parser.add_argument("--after-switch", action="store_true", help="also the curve metrics from EADRL's median switch")
    parser.add_argument("--segments", type=boundary_list, help="also the dispersion across time between these steps")
    parser.add_argument("--windows", type=window_list, nargs="+", help="also the mean return and collision share in these")
    args = parser.parse_args()
    print("| env | runs | dispersion across time (goal: ratio <= 0.5) | maximum drawdown (goal: ratio <= 0.5) | final IQM "
          "(goal: at least TD3's lower bound) |")  # fmt: skip
    print("|---|---|---|---|---|")
    stabilities = [(path, json.loads(path.read_text())) for path in args.files]
    for _, stability in stabilities:
        for row in goal_rows(stability):
            print(row)
    if args.after_switch:
        print("\nFrom EADRL's median switch step on (the same evaluations for every algorithm):\n")
        print(
            "| env | from step | runs | dispersion across time (goal: ratio <= 0.5) | maximum drawdown (goal: ratio <= 0.5) |"
        )
        print("|---|---|---|---|---|")
        for path, stability in stabilities:
            windowed = after_switch(stability, path.parent)
            start = stability["paper_std_window_steps"][0]
            for name in sorted(windowed):
                if name == "TD3":
                    continue
                cells = []
                for metric in HALVED:
                    mine, theirs = windowed[name][metric], windowed["TD3"][metric]
                    ratio = mine["mean"] / theirs["mean"] if theirs["mean"] else float("nan")
                    cells.append(
                        f"{interval(mine)} vs {interval(theirs)}: {ratio:.2f}x, {'met' if ratio <= 0.5 else 'not met'}"
                    )
                print(f"| {stability['env']} | {start:.0f} | {name} vs TD3 | " + " | ".join(cells) + " |")
    if args.segments:
        bounds = args.segments
        print("\nDispersion across time by segment of the budget (env steps; mean over runs [95 % bootstrap interval]):\n")
        print("| env | runs | " + " | ".join(f"{a}-{b}" for a, b in itertools.pairwise(bounds)) + " |")
        print("|---|---|" + "---|" * (len(bounds) - 1))
        for path, stability in stabilities:
            for name, segments in sorted(segment_dispersion(stability, path.parent, bounds).items()):
                print(f"| {stability['env']} | {name} | " + " | ".join(interval(segment) for segment in segments) + " |")
    if args.windows:
        print("\nEvaluation episodes by window of env steps, pooled over the runs: mean return; share with a collision:\n")
        print("| env | runs | " + " | ".join(f"{a}-{b}" for a, b in args.windows) + " |")
        print("|---|---|" + "---|" * len(args.windows))
        for path, stability in stabilities:
            for name, cells in sorted(window_means(stability, path.parent, args.windows).items()):
                print(f"| {stability['env']} | {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
