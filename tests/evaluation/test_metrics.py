"""Per-episode metrics against hand-computed episodes; aggregates with intervals."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from eadrl.evaluation.metrics import aggregate, road_episode_row, sea_episode_row


def _sea_episode(**changes: float | str) -> dict:
    episode = {
        "agent": "vessel_0", "return": 12.5, "length_steps": 3, "termination_reason": "arrived", "duration_s": 15.0,
        "min_distance_m": 164.9, "trajectory_length_error_m": -40.0, "scenario": "head_on",
        "colregs_n_encounters": 2.0, "colregs_n_give_way_late": 1.0, "colregs_n_give_way_failed_to_act": 0.0,
        "colregs_n_port_turns": 1.0, "colregs_n_stand_on_violations": 0.0, "colregs_n_stand_on_port_turns": 1.0,
        "colregs_give_way_compliance_rate": 0.5,
    }  # fmt: skip
    return {**episode, **changes}


def test_sea_row_from_a_hand_computed_episode() -> None:
    steps = [
        {"cross_track_m": 3.0, "yaw_rate_rad_s": 0.0, "min_domain_clearance_m": 50.0},
        {"cross_track_m": -4.0, "yaw_rate_rad_s": math.radians(3.0), "min_domain_clearance_m": -1.0},
        {"cross_track_m": 0.0, "yaw_rate_rad_s": math.radians(-3.0), "min_domain_clearance_m": 20.0},
    ]
    row = sea_episode_row(_sea_episode(), steps, length_m=82.45)
    assert row["arrived"] == 1 and row["collision"] == 0 and row["timeout"] == 0
    assert row["domain_violation"] == 1
    assert row["min_distance_lengths"] == pytest.approx(2.0, abs=1e-3)
    assert row["cross_track_rms_m"] == pytest.approx(math.sqrt(25.0 / 3.0))
    assert row["heading_rate_rms_deg_s"] == pytest.approx(math.sqrt(18.0 / 3.0))
    # rule 16: one late give-way; rules 14/15: one port turn; rule 17: one stand-on port turn; 3 over 2 encounters
    assert (row["colregs_rule16_violations"], row["colregs_rule14_15_port_turns"], row["colregs_rule17_violations"]) == (
        1.0, 1.0, 1.0,
    )  # fmt: skip
    assert row["colregs_violations_per_encounter"] == pytest.approx(1.5)
    assert row["time_to_arrive_s"] == 15.0 and row["trajectory_length_error_m"] == -40.0


def test_sea_row_of_a_collision_without_encounters() -> None:
    steps = [{"cross_track_m": 0.0, "yaw_rate_rad_s": 0.0, "min_domain_clearance_m": 10.0}]
    row = sea_episode_row(_sea_episode(termination_reason="collision", colregs_n_encounters=0.0), steps, 100.0)
    assert row["collision"] == 1 and row["arrived"] == 0 and row["domain_violation"] == 0
    assert math.isnan(row["time_to_arrive_s"]) and math.isnan(row["colregs_violations_per_encounter"])
    assert math.isnan(row["trajectory_length_error_m"])  # the path was cut short: no comparable length


def test_road_row_from_a_hand_computed_episode() -> None:
    episode = {
        "return": 3.0, "length_steps": 4, "termination_reason": "crash", "crash_type": "rear-end", "min_gap_m": 0.5,
        "mean_speed_m_s": 20.0, "scenario": "hard_braking",
    }  # fmt: skip
    steps = [
        {"lead_ttc_s": 5.0, "lateral_offset_m": 0.2, "yaw_rate_rad_s": 0.0, "jerk_m_s3": 1.0},
        {"lead_ttc_s": 1.4, "lateral_offset_m": -0.2, "yaw_rate_rad_s": 0.1, "jerk_m_s3": 1.0},
        {"lead_ttc_s": 0.3, "lateral_offset_m": 0.2, "yaw_rate_rad_s": -0.1, "jerk_m_s3": 3.0},
        {"lead_ttc_s": math.inf, "lateral_offset_m": -0.2, "yaw_rate_rad_s": 0.0, "jerk_m_s3": 1.0},
    ]
    row = road_episode_row(episode, steps, decision_interval_s=0.1)
    assert row["crash"] == 1 and row["arrived"] == 0 and row["crash_type"] == "rear-end"
    assert row["ttc_exposure_s"] == pytest.approx(0.2)  # two steps of 0.1 s below 1.5 s
    assert row["lateral_error_rms_m"] == pytest.approx(0.2)
    assert row["yaw_rate_rms_rad_s"] == pytest.approx(math.sqrt(0.02 / 4))
    assert row["jerk_rms_m_s3"] == pytest.approx(math.sqrt(12.0 / 4))
    no_leader = road_episode_row({**episode, "min_gap_m": math.inf, "crash_type": ""}, steps, 0.1)
    assert math.isnan(no_leader["min_gap_m"]) and no_leader["crash_type"] == ""


def test_aggregates_have_intervals_per_metric_and_kind_and_a_stratified_iqm() -> None:
    rng = np.random.default_rng(0)
    frame = pd.DataFrame(
        {
            "kind": ["a"] * 10 + ["b"] * 7,
            "return": np.r_[rng.normal(10.0, 1.0, 10), rng.normal(50.0, 1.0, 7)],
            "arrived": [1] * 10 + [0] * 7,
            "crash": 0,
            "crash_type": [""] * 16 + ["angle"],
            "min_gap_m": [np.nan] * 17,
        }
    )
    summary = aggregate(frame, "road", seed=3)
    arrived = summary["aggregates"]["arrived"]
    assert arrived["mean"] == pytest.approx(10 / 17) and arrived["low"] < arrived["mean"] < arrived["high"]
    assert summary["by_kind"]["a"]["arrived"] == {"mean": 1.0, "low": 1.0, "high": 1.0, "n": 10}
    assert summary["aggregates"]["crash_rate_angle"]["mean"] == pytest.approx(1 / 17)
    assert summary["aggregates"]["min_gap_m"]["n"] == 0 and math.isnan(summary["aggregates"]["min_gap_m"]["mean"])
    iqm = summary["iqm_return"]
    assert iqm["low"] <= iqm["mean"] <= iqm["high"]
    assert aggregate(frame, "road", seed=3) == summary  # reproducible under the seed
    with pytest.raises(ValueError, match="world must be one of"):
        aggregate(frame, "air")
