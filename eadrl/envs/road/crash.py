"""Car footprints, their overlap, and the crash type classified from geometry.

SUMO's own collision labels are coarse and location based (``collision`` on a lane, ``side``, ``junction``,
``frontal``), and its collider/victim assignment is arbitrary for side and junction crashes; it also places the
freely moved ego by its front bumper along the lane it maps it to, so its picture of a car driving across or
against a lane is wrong. The crash type is therefore classified here from the two cars' poses at first contact.

Rule (the sector rule of Feng et al. 2023, "Dense reinforcement learning for safety validation of autonomous
vehicles", Nature 615, data-analysis notebook; with the conflict angles of FHWA SSAM, Gettman et al. 2008,
"Surrogate Safety Assessment Model and Validation", FHWA-HRT-08-051): find the sector of the ego in which the
other car's centre lies -- front, rear, left or right, bounded by the rays from the ego's centre through its
corners (a point on a corner ray counts as front or rear) -- and the heading difference ``dh`` in [0, 180] deg:

* front or rear: ``dh <= 30`` rear-end, ``30 < dh < 150`` angle, ``dh >= 150`` head-on;
* left or right: ``dh <= 40`` or ``dh >= 140`` sideswipe (same or opposite direction), otherwise angle.

Why these numbers: a boundary must not sit where real crashes do, or a tenth of a degree of yaw flips the type.
Real crash configurations cluster at ``dh`` near 0 (following, lane changing: a few degrees, up to about 15 on
a bend or in a lane change), near 90 (crossing paths at a right-angle junction) and near 180 (oncoming). SSAM
classifies a conflict by its conflict angle as rear-end below 30 deg and crossing above 85 deg (lane change in
between); the rear-end cone here is SSAM's 30 deg, and the head-on cone its mirror image, 30 deg around the
opposite direction (``dh >= 150``; SSAM has no head-on class). The front-sector angle band 30-150 deg is then
centred on the right angle with 60 deg of margin each side, so a right-angle front impact is ``angle`` however
the cars yaw. The side-sector thresholds (40 and 140 deg) lie midway between a lane-change contact (under about
15 deg) and a crossing car hitting the ego's side (90 deg). At 90 deg both sector groups say angle, so a
right-angle impact near a corner ray is angle on either side of it. (A head-on boundary at 90 deg would flip a
right-angle front impact between angle and head-on with a 0.06 deg heading change.) What the corner rays do
decide is a same-direction corner-to-corner clip (``dh`` near 0, the other car's centre about one car width to
the side): rear-end just inside the front or rear sector, sideswipe just outside -- the two names of that contact.

Leaving the road is the fifth type, ``off-road``.
"""

from __future__ import annotations

import math
from typing import Final

REAR_END: Final = "rear-end"
SIDESWIPE: Final = "sideswipe"
ANGLE: Final = "angle"
HEAD_ON: Final = "head-on"
OFF_ROAD: Final = "off-road"
#: every crash type, in the order of the crash-rate bar chart
CRASH_TYPES: tuple[str, ...] = (REAR_END, SIDESWIPE, ANGLE, HEAD_ON, OFF_ROAD)

#: heading-difference thresholds of the sector rule [deg] (module docstring): front/rear sector rear-end up to
#: ``REAR_END_MAX_DEG`` (SSAM's 30 deg), angle below ``FRONT_ANGLE_MAX_DEG``, head-on from it on; side sectors
#: sideswipe up to ``SIDESWIPE_MAX_DEG`` and from ``SIDESWIPE_OPPOSITE_MIN_DEG`` on, angle between
REAR_END_MAX_DEG = 30.0
FRONT_ANGLE_MAX_DEG = 150.0
HEAD_ON_MIN_DEG = FRONT_ANGLE_MAX_DEG
SIDESWIPE_MAX_DEG = 40.0
SIDESWIPE_OPPOSITE_MIN_DEG = 140.0


Point = tuple[float, float]


def centre_from_front(front_x_m: float, front_y_m: float, heading_rad: float, length_m: float) -> Point:
    """Body centre of a car given by its front-bumper centre (SUMO's position) [m]."""
    return front_x_m - 0.5 * length_m * math.cos(heading_rad), front_y_m - 0.5 * length_m * math.sin(heading_rad)


def sector(ego_xy_m: Point, ego_heading_rad: float, ego_length_m: float, ego_width_m: float, other_xy_m: Point) -> str:
    """Sector of the ego (``front``, ``rear``, ``left``, ``right``) holding a point, bounded by the corner rays.

    A point on a corner ray belongs to the front or rear sector.
    """
    dx, dy = other_xy_m[0] - ego_xy_m[0], other_xy_m[1] - ego_xy_m[1]
    c, s = math.cos(ego_heading_rad), math.sin(ego_heading_rad)
    bearing = math.atan2(-s * dx + c * dy, c * dx + s * dy)  # positive to the left
    corner = math.atan2(0.5 * ego_width_m, 0.5 * ego_length_m)
    if abs(bearing) <= corner:
        return "front"
    if abs(bearing) >= math.pi - corner:
        return "rear"
    return "left" if bearing > 0 else "right"


def heading_difference_deg(heading_a_rad: float, heading_b_rad: float) -> float:
    """Absolute heading difference folded into [0, 180] [deg]."""
    return abs(math.degrees(math.remainder(heading_b_rad - heading_a_rad, math.tau)))


def classify_crash(
    ego_xy_m: Point,
    ego_heading_rad: float,
    ego_length_m: float,
    ego_width_m: float,
    other_xy_m: Point,
    other_heading_rad: float,
) -> tuple[str, str]:
    """Crash type of the ego with another car at contact, by the sector rule (module docstring).

    :param ego_xy_m: ego body centre [m]
    :param ego_heading_rad: counter-clockwise from east [rad]
    :param other_xy_m: the other car's body centre [m]
    :return: (crash type, sector of the ego hit)
    """
    where = sector(ego_xy_m, ego_heading_rad, ego_length_m, ego_width_m, other_xy_m)
    dh = heading_difference_deg(ego_heading_rad, other_heading_rad)
    if where in ("front", "rear"):
        if dh <= REAR_END_MAX_DEG:
            return REAR_END, where
        return (ANGLE if dh < HEAD_ON_MIN_DEG else HEAD_ON), where
    return (SIDESWIPE if dh <= SIDESWIPE_MAX_DEG or dh >= SIDESWIPE_OPPOSITE_MIN_DEG else ANGLE), where
