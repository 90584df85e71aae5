"""The road reward ranks drivers as a driver would, on the road evaluation suites.

SUMO's own driver (safe, follows, yields, stops at red) must earn more than a car that only keeps its lane and its
speed, and any episode that ends in a crash or off the road must earn far less than any that does not. The
weights were set from the terms' sizes (``DEFAULT_REWARD_WEIGHTS``), not tuned on these episodes; this checks
the ranking on each suite's first episodes (both signalised turns and the priority crossing, four adverse
scenarios).
"""

from __future__ import annotations

import pandas as pd
import pytest

from eadrl.evaluation.policy import make_policy
from eadrl.evaluation.runner import evaluate_policy
from eadrl.evaluation.suites import get_suite

EPISODES = {"road-highway": 10, "road-bends": 10, "road-intersections": 8, "road-adverse": 8}
#: how far below the worst safe episode the best crash episode must lie (a tenth of the 200 a crash costs)
MARGIN = 20.0


@pytest.fixture(scope="module")
def episodes() -> pd.DataFrame:
    frames = [
        evaluate_policy(make_policy(spec), get_suite(suite), n)[0]
        for suite, n in EPISODES.items()
        for spec in ("sumo", "keep-lane")
    ]
    return pd.concat(frames, ignore_index=True)


@pytest.mark.parametrize("suite", list(EPISODES))
def test_sumo_earns_more_than_keeping_lane_and_speed(episodes: pd.DataFrame, suite: str) -> None:
    rows = episodes[episodes["suite"] == suite]
    means = rows.groupby("policy")["return"].mean()
    assert means["sumo"] > means["keep-lane"]


def test_any_crash_earns_far_less_than_any_safe_episode(episodes: pd.DataFrame) -> None:
    crashed = (episodes["crash"] + episodes["off_road"]) > 0
    assert crashed.any() and (~crashed).any()  # both kinds occur, so the comparison means something
    assert episodes.loc[crashed, "return"].max() < episodes.loc[~crashed, "return"].min() - MARGIN
