"""Line-of-sight (LOS) guidance along preset way-point paths, vectorised over vessels.

Each vessel follows its own piecewise-linear path in NED metres (x north, y east). For the active segment from
way-point k to k+1 (Fossen 2021, p. 350; ``cybergalactic/MSS:GNC/LOSchi.m``, ``GNC/crosstrackWpt.m``):

* path-tangential angle  pi_p = atan2(y_{k+1} - y_k, x_{k+1} - x_k)
* along-track distance   x_e = (x - x_k) cos pi_p + (y - y_k) sin pi_p   (from the segment start)
* cross-track error      y_e = -(x - x_k) sin pi_p + (y - y_k) cos pi_p
  (positive = the vessel is to **starboard** of the path, i.e. right of the direction of travel)
* proportional LOS course chi_d = pi_p - atan(y_e / Delta), look-ahead Delta > 0

Way-point switching follows the along-track rule of MSS ``LOSchi.m``: advance to the next segment when the
along-track distance still to go on the active segment, d_k - x_e, is below the switch radius. Several
segments may be skipped in one update (segments shorter than the radius); after the last way-point the last
segment stays active, so pi_p keeps the last bearing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eadrl.envs.maritime.geometry import wrap_angle_rad


class PathErrors(NamedTuple):
    """Path-following errors of every vessel on its active segment; each field has shape (N,)."""

    #: index of the active segment (segment k runs from way-point k to k+1)
    segment_index: NDArray[np.int64]
    #: tangent angle pi_p of the active segment, clockwise from north [rad]
    path_angle_rad: NDArray[np.float64]
    #: along-track distance x_e from the start of the active segment [m]
    along_track_m: NDArray[np.float64]
    #: cross-track error y_e, positive = vessel to starboard (right) of the path [m]
    cross_track_m: NDArray[np.float64]
    #: desired course of proportional LOS, chi_d = pi_p - atan(y_e / lookahead), wrapped to [-pi, pi) [rad]
    los_heading_rad: NDArray[np.float64]
    #: remaining along-path distance to the final way-point (projection on the active segment + later
    #: segments), clipped at 0 once past the final way-point [m]
    distance_to_goal_m: NDArray[np.float64]
    #: straight-line distance to the final way-point [m]
    goal_distance_m: NDArray[np.float64]
    #: True once the vessel has crossed the line abeam of the final way-point (perpendicular to the last segment)
    past_final_waypoint: NDArray[np.bool_]


def along_track_angle_error_rad(heading_rad: ArrayLike, errors: PathErrors) -> NDArray[np.float64]:
    """The paper's "along-track angle error": heading minus path-tangential angle, wrapped to [-pi, pi).

    :param heading_rad: (N,) vessel headings psi [rad]
    :param errors: errors from :meth:`WaypointPaths.update` for the same vessels
    :return: (N,) psi - pi_p [rad]
    """
    return wrap_angle_rad(np.asarray(heading_rad, dtype=np.float64) - errors.path_angle_rad)


def _per_vessel(value: float | ArrayLike, n_vessels: int, name: str) -> NDArray[np.float64]:
    """Broadcast a positive scalar or (N,) array to (N,), validating it."""
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0:
        array = np.full(n_vessels, float(array))
    if array.shape != (n_vessels,):
        raise ValueError(f"{name}: expected a scalar or shape ({n_vessels},), got shape {array.shape}")
    if not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f"{name}: expected finite values > 0 [m], got {array.tolist()}")
    return array


class WaypointPaths:
    """Way-point paths of N vessels with LOS guidance, all vessels updated in one vectorised call.

    Paths of different lengths are padded internally to (N, K_max, 2) by repeating the last way-point; padded
    segments are never activated.

    :param paths: one (K_i, 2) array of NED way-points [m] per vessel, K_i >= 2, finite, no zero-length segment
    :param lookahead_m: LOS look-ahead distance Delta, scalar or (N,) [m]
    :param switch_radius_m: way-point switch radius, scalar or (N,) [m]
    """

    def __init__(
        self,
        paths: Sequence[ArrayLike],
        lookahead_m: float | ArrayLike,
        switch_radius_m: float | ArrayLike,
    ) -> None:
        if len(paths) == 0:
            raise ValueError("paths: expected at least one path, got none")
        originals: list[NDArray[np.float64]] = []
        for index, path in enumerate(paths):
            array = np.array(path, dtype=np.float64)
            if array.ndim != 2 or array.shape[1] != 2 or array.shape[0] < 2:
                raise ValueError(f"path {index}: expected shape (K, 2) with K >= 2 way-points, got shape {array.shape}")
            if not np.all(np.isfinite(array)):
                raise ValueError(f"path {index}: way-points must be finite, got {array.tolist()}")
            lengths = np.hypot(*np.diff(array, axis=0).T)
            if np.any(lengths == 0.0):
                raise ValueError(f"path {index}: zero-length segment(s) at index {np.flatnonzero(lengths == 0.0).tolist()}")
            array.setflags(write=False)
            originals.append(array)
        self._paths = originals
        n_vessels = len(originals)
        self._lookahead_m = _per_vessel(lookahead_m, n_vessels, "lookahead_m")
        self._switch_radius_m = _per_vessel(switch_radius_m, n_vessels, "switch_radius_m")

        n_waypoints = np.array([len(path) for path in originals])
        k_max = int(n_waypoints.max())
        padded = np.empty((n_vessels, k_max, 2))
        for row, path in enumerate(originals):
            padded[row, : len(path)] = path
            padded[row, len(path) :] = path[-1]
        self._waypoints_m = padded
        delta = np.diff(padded, axis=1)  # (N, K_max - 1, 2); zero for padded segments
        seg_length = np.hypot(delta[..., 0], delta[..., 1])
        # Flattened per-segment tables, indexed by row * (K_max - 1) + segment.
        self._n_segments = k_max - 1
        self._row_offset = np.arange(n_vessels) * self._n_segments
        self._last_segment = n_waypoints - 2
        self._seg_start = padded[:, :-1].reshape(-1, 2)
        self._seg_length = seg_length.reshape(-1)
        self._path_angle = np.arctan2(delta[..., 1], delta[..., 0]).reshape(-1)
        self._cos = np.cos(self._path_angle)
        self._sin = np.sin(self._path_angle)
        # Path length after the end of each segment (0 for the last real segment and the padding).
        after = np.cumsum(seg_length[:, ::-1], axis=1)[:, ::-1] - seg_length
        self._length_after = after.reshape(-1)
        # The same per-segment values as one (segments, 7) table, gathered in one take per update: start north/east,
        # cos, sin, length, path angle, length after.
        self._table = np.column_stack(
            (self._seg_start, self._cos, self._sin, self._seg_length, self._path_angle, self._length_after)
        )
        self._goal_m = padded[np.arange(n_vessels), n_waypoints - 1]
        self._segment = np.zeros(n_vessels, dtype=np.int64)

    @property
    def n_vessels(self) -> int:
        """Number of vessels (paths)."""
        return len(self._paths)

    @property
    def paths(self) -> list[NDArray[np.float64]]:
        """The original (K_i, 2) way-point arrays [m] (read-only)."""
        return list(self._paths)

    def reset(self) -> None:
        """Make segment 0 active for every vessel."""
        self._segment[:] = 0

    def update(self, position_m: ArrayLike) -> PathErrors:
        """Switch way-points where due, then return the path-following errors.

        :param position_m: (N, 2) NED positions [m]
        :return: errors on the (possibly advanced) active segments
        """
        position = np.asarray(position_m, dtype=np.float64)
        if position.shape != (self.n_vessels, 2):
            raise ValueError(f"position_m: expected shape ({self.n_vessels}, 2), got shape {position.shape}")
        while True:
            segment = self._table.take(self._row_offset + self._segment, axis=0)
            offset = position - segment[:, 0:2]
            cos, sin = segment[:, 2], segment[:, 3]
            along = offset[:, 0] * cos + offset[:, 1] * sin
            to_go = segment[:, 4] - along
            advance = (to_go < self._switch_radius_m) & (self._segment < self._last_segment)
            if not advance.any():
                break
            self._segment += advance
        cross = offset[:, 1] * cos - offset[:, 0] * sin
        path_angle = segment[:, 5].copy()
        los = wrap_angle_rad(path_angle - np.arctan(cross / self._lookahead_m))
        goal_delta = self._goal_m - position
        return PathErrors(
            segment_index=self._segment.copy(),
            path_angle_rad=path_angle,
            along_track_m=along,
            cross_track_m=cross,
            los_heading_rad=los,
            distance_to_goal_m=np.maximum(to_go + segment[:, 6], 0.0),
            goal_distance_m=np.hypot(goal_delta[:, 0], goal_delta[:, 1]),
            past_final_waypoint=(self._segment == self._last_segment) & (to_go <= 0.0),
        )
