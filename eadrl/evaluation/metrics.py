"""Per-episode evaluation metrics of both worlds, and their aggregates with 95 % bootstrap intervals.

A row is one controlled vehicle's episode. Sea rows (:data:`SEA_METRICS`):

* ``arrived``, ``collision``, ``grounding``, ``off_path``, ``missed_destination``, ``timeout``: the termination reason as 0/1;
* ``domain_violation``: 1 if another vessel entered the own ship domain (Chun et al.'s elliptical domain, the one
  the collision-risk index uses) at any decision step;
* ``min_distance_m``, ``min_distance_lengths``: closest centre distance to any other vessel [m], in own ship lengths;
* COLREGs by rule, counted over the vessel's encounters (:meth:`~eadrl.envs.maritime.colregs.ColregsMonitor.summary`):
  ``colregs_rule16_violations`` (a give-way vessel that acted late or not at all: Rules 8 and 16),
  ``colregs_rule14_15_port_turns`` (a port turn as give-way in a head-on or crossing encounter: Rules 14 and 15),
  ``colregs_rule17_violations`` (a stand-on vessel that changed course or speed before the give-way vessel
  failed, or turned to port: Rule 17), their sum per encounter ``colregs_violations_per_encounter`` (NaN without
  an encounter) and ``colregs_encounters``; ``colregs_give_way_compliance``: the monitor's share of decided
  give-way encounters handled early, substantially and to starboard (NaN without one);
* ``trajectory_length_error_m``: sailed path length minus the preset path's (the paper's measure), if it arrived,
  else NaN (a path left, or cut short by a collision, has no comparable length: counted, a vessel that stopped
  early would lower the mean);
* ``cross_track_rms_m``, ``heading_rate_rms_deg_s``: root mean square over the decision steps;
* ``time_to_arrive_s``: episode duration if it arrived, else NaN.

Road rows (:data:`ROAD_METRICS`): ``arrived``, ``crash``, ``off_road``, ``timeout``; ``crash_type`` (one of
:data:`~eadrl.envs.road.crash.CRASH_TYPES`, empty without a crash; the aggregates give a crash rate per type);
``ttc_exposure_s``: time with a time to collision to the leader, or to crossing or oncoming traffic, below
:data:`TTC_EXPOSURE_THRESHOLD_S` (the time exposed TTC of Minderhoud & Bovy 2001 at FHWA SSAM's 1.5 s);
``min_ttc_<kind>_s`` for the lead, follow, crossing and oncoming conflicts and ``min_pet_s``, the episode's least
post-encroachment time (:mod:`eadrl.envs.road.conflicts`; NaN when there was none); ``min_gap_m`` (NaN if no
leader was ever in range);
``lateral_error_rms_m`` (from the lane centre), ``mean_speed_m_s``, ``yaw_rate_rms_rad_s``, ``jerk_rms_m_s3``.
Both worlds also have ``return`` and ``length_steps``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from eadrl.evaluation.stability import bootstrap_interval, iqm, stratified_bootstrap_interval

#: TTC below which time counts as exposed [s] (FHWA SSAM's default critical TTC)
TTC_EXPOSURE_THRESHOLD_S = 1.5

SEA_METRICS: tuple[str, ...] = (
    "return", "length_steps", "arrived", "collision", "grounding", "off_path", "missed_destination", "timeout",
    "domain_violation",
    "min_distance_m", "min_distance_lengths", "colregs_encounters", "colregs_rule16_violations",
    "colregs_rule14_15_port_turns", "colregs_rule17_violations", "colregs_violations_per_encounter",
    "colregs_give_way_compliance", "trajectory_length_error_m", "cross_track_rms_m", "heading_rate_rms_deg_s",
    "time_to_arrive_s",
)  # fmt: skip
ROAD_METRICS: tuple[str, ...] = (
    "return", "length_steps", "arrived", "crash", "off_road", "timeout", "ttc_exposure_s", "min_ttc_lead_s",
    "min_ttc_follow_s", "min_ttc_crossing_s", "min_ttc_oncoming_s", "min_pet_s", "min_gap_m",
    "lateral_error_rms_m", "mean_speed_m_s", "yaw_rate_rms_rad_s", "jerk_rms_m_s3",
)  # fmt: skip
#: the conflict kinds whose TTC counts towards ``ttc_exposure_s`` (trace columns)
_EXPOSURE_COLUMNS = ("lead_ttc_s", "crossing_ttc_s", "oncoming_ttc_s")
METRICS: dict[str, tuple[str, ...]] = {"sea": SEA_METRICS, "road": ROAD_METRICS}


def _rms(steps: Sequence[dict[str, Any]], column: str) -> float:
    values = np.array([row[column] for row in steps], dtype=np.float64)
    return float(np.sqrt(np.mean(values * values))) if values.size else math.nan


def _reasons(reason: str, names: Sequence[str]) -> dict[str, int]:
    return {name: int(reason == name) for name in names}


def sea_episode_row(episode: dict[str, Any], steps: Sequence[dict[str, Any]], length_m: float) -> dict[str, Any]:
    """The sea metrics of one vessel's episode.

    :param episode: its ``info["episode_metrics"]``
    :param steps: its trace rows, in order
    :param length_m: its length overall [m]
    """
    reason = str(episode["termination_reason"])
    rule16 = episode["colregs_n_give_way_late"] + episode["colregs_n_give_way_failed_to_act"]
    rule14_15 = episode["colregs_n_port_turns"]
    rule17 = episode["colregs_n_stand_on_violations"] + episode["colregs_n_stand_on_port_turns"]
    encounters = episode["colregs_n_encounters"]
    clearance = [row["min_domain_clearance_m"] for row in steps]
    return {
        "return": episode["return"],
        "length_steps": episode["length_steps"],
        "termination_reason": reason,
        **_reasons(reason, ("arrived", "collision", "grounding", "off_path", "missed_destination", "timeout")),
        "domain_violation": int(bool(clearance) and min(clearance) < 0.0),
        "min_distance_m": episode["min_distance_m"],
        "min_distance_lengths": episode["min_distance_m"] / length_m,
        "colregs_encounters": encounters,
        "colregs_rule16_violations": rule16,
        "colregs_rule14_15_port_turns": rule14_15,
        "colregs_rule17_violations": rule17,
        "colregs_violations_per_encounter": (rule16 + rule14_15 + rule17) / encounters if encounters else math.nan,
        "colregs_give_way_compliance": episode["colregs_give_way_compliance_rate"],
        "trajectory_length_error_m": episode["trajectory_length_error_m"] if reason == "arrived" else math.nan,
        "cross_track_rms_m": _rms(steps, "cross_track_m"),
        "heading_rate_rms_deg_s": math.degrees(_rms(steps, "yaw_rate_rad_s")),
        "time_to_arrive_s": episode["duration_s"] if reason == "arrived" else math.nan,
        "scenario": episode.get("scenario", ""),
    }


def road_episode_row(episode: dict[str, Any], steps: Sequence[dict[str, Any]], decision_interval_s: float) -> dict[str, Any]:
    """The road metrics of the ego's episode.

    :param episode: its ``info["episode_metrics"]``
    :param steps: its trace rows, in order
    :param decision_interval_s: simulated time per trace row [s]
    """
    reason = str(episode["termination_reason"])
    exposed = sum(1 for row in steps if min(row.get(c, math.inf) for c in _EXPOSURE_COLUMNS) < TTC_EXPOSURE_THRESHOLD_S)
    min_gap = episode["min_gap_m"]
    conflicts = {
        name: value if math.isfinite(value) else math.nan
        for name in ("min_ttc_lead_s", "min_ttc_follow_s", "min_ttc_crossing_s", "min_ttc_oncoming_s", "min_pet_s")
        for value in (float(episode.get(name, math.inf)),)
    }
    return {
        "return": episode["return"],
        "length_steps": episode["length_steps"],
        "termination_reason": reason,
        **_reasons(reason, ("arrived", "crash", "off_road", "timeout")),
        "crash_type": episode["crash_type"] or "",
        "ttc_exposure_s": exposed * decision_interval_s,
        **conflicts,
        "min_gap_m": min_gap if math.isfinite(min_gap) else math.nan,
        "lateral_error_rms_m": _rms(steps, "lateral_offset_m"),
        "mean_speed_m_s": episode["mean_speed_m_s"],
        "yaw_rate_rms_rad_s": _rms(steps, "yaw_rate_rad_s"),
        "jerk_rms_m_s3": _rms(steps, "jerk_m_s3"),
        "scenario": episode.get("scenario", ""),
    }


def _interval(values: np.ndarray, seed: int) -> dict[str, float]:
    """Mean and 95 % percentile-bootstrap interval of the finite values (NaN when there are none)."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return {"mean": math.nan, "low": math.nan, "high": math.nan, "n": 0}
    point, low, high = bootstrap_interval(finite, np.mean, seed=seed)
    return {"mean": point, "low": low, "high": high, "n": int(finite.size)}


def _columns(frame: pd.DataFrame, world: str) -> dict[str, np.ndarray]:
    columns = {name: frame[name].to_numpy(dtype=np.float64) for name in METRICS[world] if name in frame}
    if world == "road":
        from eadrl.envs.road.crash import CRASH_TYPES

        for crash_type in CRASH_TYPES:
            columns[f"crash_rate_{crash_type}"] = (frame["crash_type"].fillna("") == crash_type).to_numpy(dtype=np.float64)
    return columns


def aggregate(frame: pd.DataFrame, world: str, seed: int = 0) -> dict[str, Any]:
    """Aggregates of per-episode rows: every metric's mean with a 95 % bootstrap interval over the rows (NaNs left
    out), the same per ``kind``, and the interquartile mean of the return with a stratified bootstrap interval
    (rows resampled within each kind).

    :param frame: rows of :func:`sea_episode_row` / :func:`road_episode_row` with a ``kind`` column
    :param world: ``"sea"`` or ``"road"``
    :param seed: seed of the bootstrap resampling
    """
    if world not in METRICS:
        raise ValueError(f"world must be one of {tuple(METRICS)}, got {world!r}")
    if frame.empty:
        raise ValueError("no episodes to aggregate")
    by_kind = {
        str(kind): {name: _interval(values, seed) for name, values in _columns(rows, world).items()}
        for kind, rows in frame.groupby("kind", sort=True)
    }
    returns = {str(kind): rows["return"].to_numpy(dtype=np.float64) for kind, rows in frame.groupby("kind", sort=True)}
    point, low, high = stratified_bootstrap_interval(returns, iqm, seed=seed)
    return {
        "aggregates": {name: _interval(values, seed) for name, values in _columns(frame, world).items()},
        "iqm_return": {"mean": float(point), "low": float(low), "high": float(high), "n": len(frame)},
        "by_kind": by_kind,
    }
