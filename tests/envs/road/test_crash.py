"""Crash typing by the sector rule, at and around every threshold and sector corner, against hand-solved poses.

The ego is a 4.5 m x 1.8 m car at the origin heading east unless said otherwise; its corner rays leave the
centre at +-atan2(0.9, 2.25) = +-21.80 deg and +-158.20 deg.
"""

from __future__ import annotations

import math

import pytest

from eadrl.envs.road.crash import (
    ANGLE,
    CRASH_TYPES,
    FRONT_ANGLE_MAX_DEG,
    HEAD_ON,
    HEAD_ON_MIN_DEG,
    OFF_ROAD,
    REAR_END,
    REAR_END_MAX_DEG,
    SIDESWIPE,
    SIDESWIPE_MAX_DEG,
    SIDESWIPE_OPPOSITE_MIN_DEG,
    classify_crash,
    sector,
)

LENGTH_M, WIDTH_M = 4.5, 1.8
CORNER_DEG = math.degrees(math.atan2(0.5 * WIDTH_M, 0.5 * LENGTH_M))


def classify(other_xy: tuple[float, float], other_heading_deg: float, ego_heading_deg: float = 0.0) -> tuple[str, str]:
    """Crash type of the ego at the origin; ``other_xy`` is given in the ego's frame (x forward, y left)."""
    h = math.radians(ego_heading_deg)
    c, s = math.cos(h), math.sin(h)
    x, y = other_xy
    world = (c * x - s * y, s * x + c * y)
    return classify_crash((0.0, 0.0), h, LENGTH_M, WIDTH_M, world, h + math.radians(other_heading_deg))


def at_bearing(bearing_deg: float, distance_m: float = 3.0) -> tuple[float, float]:
    b = math.radians(bearing_deg)
    return distance_m * math.cos(b), distance_m * math.sin(b)


def test_thresholds_are_ssam_and_its_mirror() -> None:
    assert (REAR_END_MAX_DEG, HEAD_ON_MIN_DEG, FRONT_ANGLE_MAX_DEG) == (30.0, 150.0, 150.0)
    assert (SIDESWIPE_MAX_DEG, SIDESWIPE_OPPOSITE_MIN_DEG) == (40.0, 140.0)
    assert CRASH_TYPES == (REAR_END, SIDESWIPE, ANGLE, HEAD_ON, OFF_ROAD)


# A crossing car's side is hit by the ego's front: its centre 0.9 m (half its width) beyond the ego's front bumper,
# 0.5 m to the left of the ego's axis, driving north (+90) or south (-90).
@pytest.mark.parametrize("ego_heading_deg", [0.0, 37.0, -120.0, 180.0])
@pytest.mark.parametrize("crossing_deg", [90.0, -90.0])
@pytest.mark.parametrize("yaw_deg", [-0.1, 0.0, 0.1])
def test_right_angle_front_impact_is_angle(ego_heading_deg: float, crossing_deg: float, yaw_deg: float) -> None:
    assert classify((3.15, 0.5), crossing_deg + yaw_deg, ego_heading_deg) == (ANGLE, "front")


@pytest.mark.parametrize("ego_heading_deg", [0.0, 37.0, -120.0])
@pytest.mark.parametrize(
    ("dh_deg", "expected"),
    [
        (HEAD_ON_MIN_DEG - 0.1, ANGLE),
        (HEAD_ON_MIN_DEG + 0.1, HEAD_ON),
        (-(HEAD_ON_MIN_DEG - 0.1), ANGLE),  # the other turned the other way
        (-(HEAD_ON_MIN_DEG + 0.1), HEAD_ON),
        (180.0, HEAD_ON),
        (REAR_END_MAX_DEG - 0.1, REAR_END),
        (REAR_END_MAX_DEG + 0.1, ANGLE),
        (-(REAR_END_MAX_DEG + 0.1), ANGLE),
        (0.0, REAR_END),
    ],
)
def test_front_sector_boundaries(ego_heading_deg: float, dh_deg: float, expected: str) -> None:
    # the other car's centre 4.4 m straight ahead (bumpers touching)
    assert classify((4.4, 0.0), dh_deg, ego_heading_deg) == (expected, "front")


@pytest.mark.parametrize(
    ("dh_deg", "expected"),
    [
        (0.0, REAR_END),  # the ego is run into
        (REAR_END_MAX_DEG - 0.1, REAR_END),
        (REAR_END_MAX_DEG + 0.1, ANGLE),
        (HEAD_ON_MIN_DEG - 0.1, ANGLE),
        (HEAD_ON_MIN_DEG + 0.1, HEAD_ON),  # a car reversing into the ego, or the ego reversing into one
    ],
)
def test_rear_sector_boundaries(dh_deg: float, expected: str) -> None:
    assert classify((-4.4, 0.3), dh_deg) == (expected, "rear")


@pytest.mark.parametrize("side_y", [1.7, -1.7])
@pytest.mark.parametrize(
    ("dh_deg", "expected"),
    [
        (0.0, SIDESWIPE),
        (SIDESWIPE_MAX_DEG - 0.1, SIDESWIPE),
        (SIDESWIPE_MAX_DEG + 0.1, ANGLE),
        (90.0, ANGLE),  # a crossing car hits the ego's side
        (SIDESWIPE_OPPOSITE_MIN_DEG - 0.1, ANGLE),
        (SIDESWIPE_OPPOSITE_MIN_DEG + 0.1, SIDESWIPE),  # opposite direction
        (180.0, SIDESWIPE),
    ],
)
def test_side_sector_boundaries(side_y: float, dh_deg: float, expected: str) -> None:
    assert classify((0.5, side_y), dh_deg) == (expected, "left" if side_y > 0 else "right")


@pytest.mark.parametrize(
    ("ray_deg", "inside", "outside"),
    [
        (CORNER_DEG, "front", "left"),
        (-CORNER_DEG, "front", "right"),
        (180.0 - CORNER_DEG, "rear", "left"),
        (-(180.0 - CORNER_DEG), "rear", "right"),
    ],
)
def test_sector_corner_rays(ray_deg: float, inside: str, outside: str) -> None:
    # a tenth of a degree towards the ego's axis: to a smaller |bearing| at the front, a larger one at the rear
    towards_axis = math.copysign(0.1, ray_deg) * (-1.0 if abs(ray_deg) < 90.0 else 1.0)
    assert sector((0.0, 0.0), 0.0, LENGTH_M, WIDTH_M, at_bearing(ray_deg + towards_axis)) == inside
    assert sector((0.0, 0.0), 0.0, LENGTH_M, WIDTH_M, at_bearing(ray_deg - towards_axis)) == outside
    # exactly on the ray: the front or rear sector (the point through the corner itself)
    corner = (math.copysign(0.5 * LENGTH_M, 90.0 - abs(ray_deg)), math.copysign(0.5 * WIDTH_M, ray_deg))
    assert sector((0.0, 0.0), 0.0, LENGTH_M, WIDTH_M, corner) == inside
    # a right-angle impact is angle on both sides of a corner ray
    assert classify(at_bearing(ray_deg + towards_axis), 90.0)[0] == ANGLE
    assert classify(at_bearing(ray_deg - towards_axis), 90.0)[0] == ANGLE
    # a same-direction corner-to-corner clip takes the name of the sector: rear-end inside, sideswipe outside
    assert classify(at_bearing(ray_deg + towards_axis), 0.0)[0] == REAR_END
    assert classify(at_bearing(ray_deg - towards_axis), 0.0)[0] == SIDESWIPE


def test_sector_follows_the_ego_heading() -> None:
    # ego heading north: a point to the east is on its right, one to the south behind it
    north = math.pi / 2
    assert sector((10.0, 5.0), north, LENGTH_M, WIDTH_M, (13.0, 5.0)) == "right"
    assert sector((10.0, 5.0), north, LENGTH_M, WIDTH_M, (10.0, 1.0)) == "rear"
    assert sector((10.0, 5.0), north, LENGTH_M, WIDTH_M, (9.5, 9.0)) == "front"
