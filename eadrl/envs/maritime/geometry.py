"""Angle and frame helpers for the maritime simulator (NED: x north, y east, angles clockwise from north)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

_TWO_PI = 2.0 * np.pi


def wrap_angle_rad(angle_rad: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to [-pi, pi).

    :param angle_rad: angle(s) [rad]
    :return: wrapped angle(s) [rad]
    """
    wrapped = np.add(angle_rad, np.pi, dtype=np.float64)
    if type(wrapped) is not np.ndarray:  # a scalar
        return (np.asarray(angle_rad, dtype=np.float64) + np.pi) % _TWO_PI - np.pi
    np.remainder(wrapped, _TWO_PI, out=wrapped)  # the same operations as (angle + pi) % 2 pi - pi, in place
    wrapped -= np.pi
    return wrapped


def bearing_rad(from_xy_m: ArrayLike, to_xy_m: ArrayLike) -> NDArray[np.float64]:
    """Compass bearing of ``to`` seen from ``from`` (NED), clockwise from north, in [-pi, pi).

    :param from_xy_m: (..., 2) north/east positions [m]
    :param to_xy_m: (..., 2) north/east positions [m]
    :return: bearing(s) [rad]
    """
    delta = np.asarray(to_xy_m, dtype=np.float64) - np.asarray(from_xy_m, dtype=np.float64)
    return np.arctan2(delta[..., 1], delta[..., 0])


def heading_vector(heading_rad: ArrayLike) -> NDArray[np.float64]:
    """Unit vector(s) (north, east) pointing along compass heading(s).

    :param heading_rad: heading(s) [rad]
    :return: (..., 2) unit vectors
    """
    heading = np.asarray(heading_rad, dtype=np.float64)
    if not heading.ndim:  # one heading: the same values without np.stack's overhead
        return np.array((np.cos(heading), np.sin(heading)))
    return np.stack((np.cos(heading), np.sin(heading)), axis=-1)
