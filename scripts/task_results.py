"""Trained policies against the classical baselines on a world's suites, with spreads over training seeds.

Usage::

    python scripts/task_results.py --world sea --models runs/sea/eadrl-SeaEncounter-v0/TD3/seed_{0,1,2,3,4}/model.zip \
        --algorithm TD3 --suites sea-encounters imazu --out runs/sea_task_results
    python scripts/task_results.py --world road --models runs/road_td3/seed_{0,1,2,3,4}/model.zip --algorithm TD3 \
        --config runs/road_td3/lane.yaml --baselines-from runs/baselines --jobs 2 --out runs/road_task_results

Every policy runs the same suite episodes (deterministic). For the models (one per training seed) each metric is
computed per seed, then averaged over seeds with a 95 % percentile-bootstrap interval over the seeds; baselines are
deterministic, so they get one value and a bootstrap interval over episodes. ``--config`` lays a YAML file's env
settings (the models' action interface) over the models' suite episodes; ``--baselines-from DIR`` reads the
baselines' rows from ``DIR/<suite>/<policy>/episodes.csv`` (``scripts/evaluate_baselines.sh``) instead of running
them. Writes ``results.md`` (the tables) and ``episodes.csv`` (every row) into ``--out``; every (policy, suite)
evaluation is kept in ``OUT/rows/`` and not rerun.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from eadrl.evaluation.policy import make_policy
from eadrl.evaluation.runner import evaluate_policy
from eadrl.evaluation.stability import bootstrap_interval
from eadrl.evaluation.suites import get_suite

#: per world: the baselines, and the (column, what it is) of the tables
BASELINES = {
    "sea": ("los", "colregs-rules", "const:0,1", "const:-0.8,0"),
    "road": ("sumo", "idm-mobil", "keep-lane", "follow-lane"),
}
DEFAULT_SUITES = {
    "sea": ("sea-encounters", "imazu"),
    "road": ("road-highway", "road-bends", "road-intersections", "road-adverse"),
}
COLUMNS = {
    "sea": (
        ("arrived", "arrived"),
        ("collision", "collision"),
        ("domain_violation", "domain violation"),
        ("unsafe", "collision + domain violation"),
        ("trajectory_length_error_m", "trajectory length error of arrivals [m]"),
        ("return", "return"),
    ),
    "road": (
        ("arrived", "arrived"),
        ("crash", "crash"),
        ("off_road", "off road"),
        ("timeout", "timeout"),
        ("ttc_exposure_s", "time with TTC < 1.5 s [s]"),
        ("min_ttc_crossing_s", "least crossing TTC [s]"),
        ("mean_speed_m_s", "mean speed [m/s]"),
        ("return", "return"),
    ),
}


def _with_derived(rows: pd.DataFrame, world: str) -> pd.DataFrame:
    """Sea: ``unsafe`` (collision + domain violation)."""
    if world != "sea":
        return rows
    return rows.assign(unsafe=rows["collision"] + rows["domain_violation"])


def _cell(values: np.ndarray) -> str:
    values = values[np.isfinite(values)]
    if not values.size:
        return "-"
    mean, low, high = bootstrap_interval(values, np.mean, seed=0)
    return f"{mean:.3g} [{low:.3g}, {high:.3g}]"


def table(rows: pd.DataFrame, world: str, model_names: list[str], label: str) -> str:
    """Markdown table of one suite: baselines (interval over episodes) and the models (interval over seeds)."""
    rows, columns = _with_derived(rows, world), COLUMNS[world]
    lines = ["| policy | " + " | ".join(name for _, name in columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for policy in BASELINES[world]:
        own = rows[rows["policy"] == policy]
        lines.append(f"| {policy} | " + " | ".join(_cell(own[c].to_numpy(float)) for c, _ in columns) + " |")
    per_seed = rows[rows["policy"].isin(model_names)].groupby("policy")[[c for c, _ in columns]].mean()
    lines.append(
        f"| {label} ({len(per_seed)} seeds) | " + " | ".join(_cell(per_seed[c].to_numpy(float)) for c, _ in columns) + " |"
    )
    for name in model_names:
        values = per_seed.loc[name].to_numpy(dtype=np.float64)
        lines.append(f"| &nbsp; {name} | " + " | ".join(f"{v:.3g}" for v in values) + " |")
    return "\n".join(lines)


def _evaluate(spec: str, algorithm: str | None, suite_name: str, config: str | None, name: str, out: Path) -> pd.DataFrame:
    """One policy on one suite (in a worker process: libsumo runs one simulation per process); kept in
    ``out/rows/<name>/<suite>.csv``, and read from there if an earlier run finished it."""
    cached = out / "rows" / name / f"{suite_name}.csv"
    if cached.is_file():
        return pd.read_csv(cached)
    torch.set_num_threads(1)  # a learned policy's rows must not depend on the machine's core count
    suite = get_suite(suite_name)
    if config:
        suite = suite.with_config(Path(config))
    rows = evaluate_policy(make_policy(spec, algorithm), suite)[0].assign(policy=name)
    cached.parent.mkdir(parents=True, exist_ok=True)
    rows.to_csv(cached.with_suffix(".tmp"), index=False)
    cached.with_suffix(".tmp").replace(cached)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--world", choices=tuple(BASELINES), default="sea")
    parser.add_argument("--models", nargs="+", required=True, help="saved models, one per training seed")
    parser.add_argument("--algorithm", default=None, help="class of the models (default: from their run folders)")
    parser.add_argument("--label", default="TD3", help="name of the models' row")
    parser.add_argument("--suites", nargs="+", default=None, help="default: sea-encounters imazu / the road suites")
    parser.add_argument("--config", help="YAML env settings over the models' suite episodes")
    parser.add_argument("--baselines-from", help="read the baselines' rows from DIR/<suite>/<policy>/episodes.csv")
    parser.add_argument("--jobs", type=int, default=1, help="evaluations at a time (processes; default: 1)")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    suites = args.suites or (
        ["sea-encounters", "imazu"]
        if args.world == "sea"
        else ["road-highway", "road-bends", "road-intersections", "road-adverse"]
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model_names = ["/".join(Path(m).parent.parts[-2:]) for m in args.models]  # e.g. TD3/seed_0
    jobs = []
    for suite_name in suites:
        if not args.baselines_from:
            jobs += [(spec, None, suite_name, None, spec, out) for spec in BASELINES[args.world]]
        for path, name in zip(args.models, model_names, strict=True):
            jobs.append((path, args.algorithm, suite_name, args.config, name, out))
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context("spawn")) as pool:
        results = list(pool.map(_evaluate, *zip(*jobs, strict=True)))
    frames, sections = [], []
    for suite_name in suites:
        rows = [r for r in results if (r["suite"] == suite_name).all()]
        if args.baselines_from:
            base = Path(args.baselines_from) / suite_name
            rows += [pd.read_csv(base / spec / "episodes.csv").assign(policy=spec) for spec in BASELINES[args.world]]
        suite_rows = pd.concat(rows, ignore_index=True)
        frames.append(suite_rows)
        sections.append(f"### {suite_name}\n\n{table(suite_rows, args.world, model_names, args.label)}\n")
    pd.concat(frames, ignore_index=True).to_csv(out / "episodes.csv", index=False)
    text = "\n".join(sections)
    (out / "results.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
