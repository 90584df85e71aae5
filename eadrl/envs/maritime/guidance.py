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

from eadrl.envs.maritime.compiled import require_numba, update_segments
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
    :param compiled: update by the compiled kernel (:func:`eadrl.envs.maritime.compiled.update_segments`, needs numba;
        the same segments, the LOS headings up to rounding)
    """

    def __init__(
        self,
        paths: Sequence[ArrayLike],
        lookahead_m: float | ArrayLike,
        switch_radius_m: float | ArrayLike,
        compiled: bool = False,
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
        if compiled:
            require_numba("WaypointPaths(compiled=True)")
        self.compiled = compiled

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
        update = _update_segments_compiled if self.compiled else _update_segments
        return update(
            self._table, self._row_offset, self._segment, self._last_segment, self._switch_radius_m, self._lookahead_m,
            self._goal_m, position,
        )  # fmt: skip


def _update_segments(
    table: NDArray[np.float64],
    row_offset: NDArray[np.int64],
    segment: NDArray[np.int64],
    last_segment: NDArray[np.int64],
    switch_radius_m: NDArray[np.float64],
    lookahead_m: NDArray[np.float64],
    goal_m: NDArray[np.float64],
    position: NDArray[np.float64],
) -> PathErrors:
    """Switch the way-points of M vessels where due (``segment`` in place), then their path-following errors.

    :param table: (rows, 7) segments: start north/east, cos, sin, length, path angle, length after [m, 1, m, rad]
    :param row_offset: (M,) row of each vessel's first segment in ``table``
    :param segment: (M,) active segments, advanced in place
    :param last_segment: (M,) each vessel's last real segment
    :param switch_radius_m: (M,) switch radii [m]
    :param lookahead_m: (M,) LOS look-ahead distances [m]
    :param goal_m: (M, 2) final way-points [m]
    :param position: (M, 2) NED positions [m]
    :return: errors with (M,) fields
    """
    while True:
        row = table.take(row_offset + segment, axis=0)
        offset = position - row[:, 0:2]
        cos, sin = row[:, 2], row[:, 3]
        along = offset[:, 0] * cos + offset[:, 1] * sin
        to_go = row[:, 4] - along
        advance = (to_go < switch_radius_m) & (segment < last_segment)
        if not advance.any():
            break
        segment += advance
    cross = offset[:, 1] * cos - offset[:, 0] * sin
    path_angle = row[:, 5].copy()
    los = wrap_angle_rad(path_angle - np.arctan(cross / lookahead_m))
    goal_delta = goal_m - position
    return PathErrors(
        segment_index=segment.copy(),
        path_angle_rad=path_angle,
        along_track_m=along,
        cross_track_m=cross,
        los_heading_rad=los,
        distance_to_goal_m=np.maximum(to_go + row[:, 6], 0.0),
        goal_distance_m=np.hypot(goal_delta[:, 0], goal_delta[:, 1]),
        past_final_waypoint=(segment == last_segment) & (to_go <= 0.0),
    )


def _update_segments_compiled(
    table: NDArray[np.float64],
    row_offset: NDArray[np.int64],
    segment: NDArray[np.int64],
    last_segment: NDArray[np.int64],
    switch_radius_m: NDArray[np.float64],
    lookahead_m: NDArray[np.float64],
    goal_m: NDArray[np.float64],
    position: NDArray[np.float64],
) -> PathErrors:
    """:func:`_update_segments` by the compiled kernel (the same arguments and errors, the LOS headings up to
    rounding)."""
    out = np.empty((6, segment.shape[0]))
    past_final = np.empty(segment.shape[0], dtype=bool)
    update_segments(
        table, row_offset, segment, (last_segment, switch_radius_m, lookahead_m, goal_m), position, out, past_final
    )
    path_angle, along, cross, los, to_goal, goal_distance = out
    return PathErrors(segment.copy(), path_angle, along, cross, los, to_goal, goal_distance, past_final)


#: a table row of the segment padding vessels follow: from the origin 1 m due north (cos 1, sin 0, angle 0)
_DUMMY_SEGMENT = np.array([0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0])


class StackedPaths:
    """The way-point paths of many scenes in stacked arrays, updated in one call with the arithmetic of
    :meth:`WaypointPaths.update` (so the errors are exactly those of each scene's own paths).

    Scene s holds the paths of ``counts[s]`` vessels, loaded from a :class:`WaypointPaths` (:meth:`load`, e.g. right
    after a reset, active segments included); padding vessels (beyond a scene's count) follow a dummy 1 m segment
    from the origin due north and never switch.

    :param n_scenes: number of scenes S
    :param max_vessels: most vessels in a scene N
    :param compiled: update by the compiled kernel (as :class:`WaypointPaths`)
    """

    def __init__(self, n_scenes: int, max_vessels: int, compiled: bool = False) -> None:
        if compiled:
            require_numba("StackedPaths(compiled=True)")
        self.n_scenes, self.max_vessels, self.compiled = n_scenes, max_vessels, compiled
        #: vessels per scene
        self.counts = np.zeros(n_scenes, dtype=np.intp)
        shape = (n_scenes, max_vessels)
        self._segments = np.zeros((*shape, 0, 7))  # per vessel its segments (the WaypointPaths table rows)
        self._segment = np.zeros(shape, dtype=np.int64)
        self._last_segment = np.zeros(shape, dtype=np.int64)
        self._switch_radius_m = np.ones(shape)
        self._lookahead_m = np.ones(shape)
        self._goal_m = np.zeros((*shape, 2))
        self._widen(1)

    def load(self, scene: int, paths: WaypointPaths) -> None:
        """Make scene ``scene`` follow ``paths`` from their active segments on.

        :param scene: scene index
        :param paths: the paths of at most ``max_vessels`` vessels
        :raises ValueError: with more vessels
        """
        n, width = paths.n_vessels, paths._n_segments
        if n > self.max_vessels:
            raise ValueError(f"StackedPaths.load: at most {self.max_vessels} vessels, got {n}")
        if width > self._segments.shape[2]:
            self._widen(width)
        segments = self._segments[scene]
        segments[:] = _DUMMY_SEGMENT
        segments[:n, :width] = paths._table.reshape(n, width, 7)
        for array, value, padding in (
            (self._segment, paths._segment, 0),
            (self._last_segment, paths._last_segment, 0),
            (self._switch_radius_m, paths._switch_radius_m, 1.0),
            (self._lookahead_m, paths._lookahead_m, 1.0),
        ):
            array[scene, :n] = value
            array[scene, n:] = padding
        self._goal_m[scene, :n] = paths._goal_m
        self._goal_m[scene, n:] = 0.0
        self.counts[scene] = n

    def update(self, position_m: NDArray[np.float64]) -> PathErrors:
        """Switch way-points where due, then return the path-following errors of every vessel.

        :param position_m: (S, N, 2) NED positions [m]
        :return: errors with (S, N) fields
        """
        shape = (self.n_scenes, self.max_vessels)
        update = _update_segments_compiled if self.compiled else _update_segments
        errors = update(
            self._segments.reshape(-1, 7), self._row_offset, self._segment.reshape(-1), self._last_segment.reshape(-1),
            self._switch_radius_m.reshape(-1), self._lookahead_m.reshape(-1), self._goal_m.reshape(-1, 2),
            np.asarray(position_m, dtype=np.float64).reshape(-1, 2),
        )  # fmt: skip
        return PathErrors._make(field.reshape(shape) for field in errors)

    def _widen(self, width: int) -> None:
        """Make room for ``width`` segments per vessel (padding segments are dummies, never activated)."""
        segments = np.empty((self.n_scenes, self.max_vessels, width, 7))
        segments[:] = _DUMMY_SEGMENT
        segments[:, :, : self._segments.shape[2]] = self._segments
        self._segments = segments
        self._row_offset = np.arange(self.n_scenes * self.max_vessels) * width
