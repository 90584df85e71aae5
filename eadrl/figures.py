"""Figures drawn from trace rows (the shared per-step schema), in the layout of the EADRL paper's Fig. 2.

Headless: matplotlib's Agg canvas, no display needed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from eadrl.io import save_figure_atomic

if TYPE_CHECKING:
    from eadrl.ais.scenario_file import Replay

KNOTS_PER_M_S = 3600.0 / 1852.0


def tracks_by_agent(steps: Sequence[dict[str, Any]]) -> dict[str, dict[str, np.ndarray]]:
    """Trace rows grouped per agent into column arrays, in time order."""
    grouped: dict[str, list[dict[str, Any]]] = {}
    for row in steps:
        grouped.setdefault(str(row["agent"]), []).append(row)
    return {
        agent: {key: np.array([r[key] for r in rows]) for key in rows[0] if key != "agent"}
        for agent, rows in sorted(grouped.items())
    }


def pairwise_distances(tracks: dict[str, dict[str, np.ndarray]]) -> tuple[np.ndarray, dict[tuple[str, str], np.ndarray]]:
    """Centre distance of every pair of agents at every common step: (times [s], {(a, b): distances [m]})."""
    times = np.unique(np.concatenate([t["time_s"] for t in tracks.values()]))
    distances = {}
    for a, b in itertools.combinations(tracks, 2):
        shared, ia, ib = np.intersect1d(tracks[a]["time_s"], tracks[b]["time_s"], return_indices=True)
        values = np.full(times.shape, np.nan)
        delta_n = tracks[a]["x_m"][ia] - tracks[b]["x_m"][ib]
        delta_e = tracks[a]["y_m"][ia] - tracks[b]["y_m"][ib]
        values[np.searchsorted(times, shared)] = np.hypot(delta_n, delta_e)
        distances[(a, b)] = values
    return times, distances


def closest_pair(
    times: np.ndarray, distances: dict[tuple[str, str], np.ndarray]
) -> tuple[tuple[str, str], float, float] | None:
    """The closest approach of :func:`pairwise_distances`: ((a, b), time [s], distance [m]); None without a pair
    that shares a step (one vessel, or tracks that never overlap in time)."""
    best: tuple[tuple[str, str], float, float] | None = None
    for pair, values in distances.items():
        finite = np.isfinite(values)
        if finite.any():
            k = int(np.flatnonzero(finite)[np.argmin(values[finite])])
            if best is None or values[k] < best[2]:
                best = (pair, float(times[k]), float(values[k]))
    return best


def recorded_tracks_at(replay: Replay, names: Sequence[str], times: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """The recorded tracks of vessels ``names`` sampled at ``times`` [s], each where it lies inside its track: the
    positions the simulator gives a replayed vessel (``time_s``, ``x_m``, ``y_m``)."""
    sampled = {}
    for name in names:
        position, _, _, inside = replay.recorded_track(name).sample(times)
        sampled[name] = {"time_s": times[inside], "x_m": position[inside, 0], "y_m": position[inside, 1]}
    return sampled


def plot_replay(steps: Sequence[dict[str, Any]], replay: Replay, out: Path, title: str = "") -> dict[str, Any]:
    """Draw ``trajectories.png`` (driven tracks against the recorded ones) and ``timeseries.png`` (speed, heading,
    along-track angle error and encounter distances over time) into ``out``; return the closest approach.

    The encounter distances and both closest approaches cover every pair of the scenario's vessels at the driven
    steps' times, the replayed ones (not driven: on their recorded tracks) included.

    :param steps: trace rows of every controlled vessel of one replayed episode
    :param replay: the scenario's recorded tracks (:func:`eadrl.ais.scenario_file.load_replay`)
    :param out: output folder
    :return: ``closest_m``, ``closest_pair``, ``closest_time_s`` of the replay and ``recorded_closest_m``,
        ``recorded_closest_pair``, ``recorded_closest_time_s`` of the recording at the same steps, over the same pairs
        (NaN and "" without a pair of vessels present at one step), and the written ``files``
    """
    out.mkdir(parents=True, exist_ok=True)
    tracks = tracks_by_agent(steps)
    step_times = np.unique(np.concatenate([track["time_s"] for track in tracks.values()]))
    others = [name for name in replay.tracks if name not in tracks]
    replayed = recorded_tracks_at(replay, others, step_times)
    everyone = {name: tracks[name] if name in tracks else replayed[name] for name in replay.tracks}  # the file's order
    times, distances = pairwise_distances(everyone)
    figure = Figure(figsize=(7.0, 7.0), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for k, (agent, track) in enumerate(tracks.items()):
        colour = f"C{k}"
        recorded = replay.recorded_track(agent)
        axes.plot(recorded.position_m[:, 1], recorded.position_m[:, 0], ":", color=colour, linewidth=1.0)
        axes.plot(track["y_m"], track["x_m"], color=colour, label=agent)
        axes.plot(track["y_m"][0], track["x_m"][0], "o", color=colour, markersize=4)
    for name in others:
        recorded = replay.recorded_track(name)
        axes.plot(recorded.position_m[:, 1], recorded.position_m[:, 0], "--", color="0.5", linewidth=1.0)
        axes.annotate(name, (recorded.position_m[0, 1], recorded.position_m[0, 0]), fontsize=7, color="0.4")
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("east of the scenario origin [m]")
    axes.set_ylabel("north [m]")
    axes.set_title(f"{title}\nsolid: driven, dotted: recorded (AIS), grey dashed: replayed as recorded", fontsize=9)
    axes.legend(fontsize=7)
    save_figure_atomic(figure, out / "trajectories.png")

    figure = Figure(figsize=(8.0, 9.0), dpi=100)
    FigureCanvasAgg(figure)
    panels = figure.subplots(4, 1, sharex=True)
    for k, (agent, track) in enumerate(tracks.items()):
        minutes = track["time_s"] / 60.0
        panels[0].plot(minutes, track["speed_m_s"] * KNOTS_PER_M_S, color=f"C{k}", label=agent)
        panels[1].plot(minutes, np.rad2deg(track["heading_rad"]) % 360.0, color=f"C{k}")
        panels[2].plot(minutes, np.rad2deg(track["along_track_angle_error_rad"]), color=f"C{k}")
    for pair, values in distances.items():
        driven = pair[0] in tracks or pair[1] in tracks
        label = f"{pair[0]}-{pair[1]}" + ("" if driven else " (both replayed)")
        panels[3].plot(times / 60.0, values, "-" if driven else ":", label=label)
    panels[0].set_ylabel("speed [kn]")
    panels[1].set_ylabel("heading [deg]")
    panels[2].set_ylabel("along-track\nangle error [deg]")
    panels[3].set_ylabel("encounter\ndistance [m]")
    panels[3].set_yscale("log")
    panels[3].set_xlabel("time [min]")
    panels[0].legend(fontsize=7, ncol=5)
    if distances:
        panels[3].legend(fontsize=6, ncol=4)
    panels[0].set_title(title, fontsize=9)
    figure.tight_layout()
    save_figure_atomic(figure, out / "timeseries.png")

    files = ["trajectories.png", "timeseries.png", "steps.csv", "episodes.csv"]
    recorded_times, recorded_distances = pairwise_distances(recorded_tracks_at(replay, list(everyone), step_times))
    return {
        **_closest_summary("closest", closest_pair(times, distances)),
        **_closest_summary("recorded_closest", closest_pair(recorded_times, recorded_distances)),
        "files": files,
    }


def _closest_summary(prefix: str, closest: tuple[tuple[str, str], float, float] | None) -> dict[str, Any]:
    """``{prefix}_m``, ``{prefix}_pair``, ``{prefix}_time_s`` of :func:`closest_pair` (NaN and "" for None)."""
    if closest is None:
        return {f"{prefix}_m": math.nan, f"{prefix}_pair": "", f"{prefix}_time_s": math.nan}
    (a, b), time_s, distance_m = closest
    return {f"{prefix}_m": distance_m, f"{prefix}_pair": f"{a}-{b}", f"{prefix}_time_s": time_s}
