"""How bang-bang a policy's actions are on a suite: per action, the share of decisions beyond +-0.9 and the mean
squared change from one decision to the next.

Usage::

    python scripts/action_smoothness.py --suite road-adverse --episodes 20 \
        --config hyperparams/env_configs/road_follow.yaml \
        --models runs/study/eadrl-RoadAdverse-v0/TD3/seed_{0,1,2,3,4}/model.zip --algorithm TD3
    python scripts/action_smoothness.py --suite ebg --models models/eadrl_singapore_ebg.zip --algorithm EADRL

Reads the ``action_<name>`` columns of the env's trace rows (one row per agent and decision). The change is taken
between successive decisions of one agent in one episode. Prints one markdown row per model and action, and, with
more than one model, their mean with a 95 % percentile-bootstrap interval over the models.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from eadrl.evaluation.policy import make_policy
from eadrl.evaluation.runner import evaluate_policy
from eadrl.evaluation.stability import bootstrap_interval
from eadrl.evaluation.suites import get_suite

#: |action| beyond this counts as saturated
SATURATED = 0.9


def action_smoothness(trace: pd.DataFrame) -> pd.DataFrame:
    """Per ``action_*`` column of ``trace`` (columns ``episode``, ``agent``, ``step`` and the actions): the share of
    rows with |action| > :data:`SATURATED`, the mean squared change between an agent's successive decisions in an
    episode, and the mean |action|."""
    columns = [c for c in trace.columns if c.startswith("action_")]
    if not columns:
        raise ValueError("the trace has no action_* columns")
    ordered = trace.sort_values(["episode", "agent", "step"], kind="stable")
    changes = ordered.groupby(["episode", "agent"], sort=False)[columns].diff()
    return pd.DataFrame(
        {
            "saturated": (ordered[columns].abs() > SATURATED).mean(),
            "mean_squared_change": changes.pow(2).mean(),
            "mean_abs": ordered[columns].abs().mean(),
        }
    ).rename_axis("action")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", required=True)
    parser.add_argument("--models", nargs="+", required=True, help="saved models or classical policy names")
    parser.add_argument("--algorithm", default=None, help="class of the models (default: from their run folders)")
    parser.add_argument("--config", help="YAML env settings over the suite's episodes (the models' action interface)")
    parser.add_argument("--episodes", type=int, default=None, help="the suite's first N episodes (default: all)")
    args = parser.parse_args()
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    torch.set_num_threads(1)  # a learned policy's actions must not depend on the machine's core count
    try:  # every input checked before the first episode runs
        suite = get_suite(args.suite)
        if args.config:
            suite = suite.with_config(Path(args.config))
        policies = {spec: make_policy(spec, args.algorithm) for spec in args.models}
    except (ValueError, FileNotFoundError) as error:
        parser.error(str(error))
    per_model = {
        spec: action_smoothness(pd.DataFrame(evaluate_policy(policy, suite, args.episodes)[1]))
        for spec, policy in policies.items()
    }
    print("| model | action | share beyond ±0.9 | mean squared change per decision | mean abs |")
    print("|---|---|---|---|---|")
    for spec, table in per_model.items():
        for action, row in table.iterrows():
            print(f"| {spec} | {action} | {row.saturated:.3f} | {row.mean_squared_change:.4f} | {row.mean_abs:.3f} |")
    if len(per_model) > 1:
        stacked = pd.concat(per_model.values(), keys=per_model.keys(), names=["model"])
        for action, group in stacked.groupby(level="action", sort=False):
            cells = []
            for column in ("saturated", "mean_squared_change", "mean_abs"):
                mean, low, high = bootstrap_interval(group[column].to_numpy(np.float64), np.mean, seed=0)
                cells.append(f"{mean:.3g} [{low:.3g}, {high:.3g}]")
            print(f"| mean of {len(per_model)} | {action} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
