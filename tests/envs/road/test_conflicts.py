"""Encounter kinds, TTC and PET of the ego's conflicts, against hand-solved cases.

Unless said otherwise the cars are 4 m x 2 m (half length 2, half width 1), so the hand solutions stay in round
numbers. Tolerances: TTCs and gaps are closed-form, checked to 1e-9; PETs are interpolated linearly between 0.1 s
steps, which is exact for straight constant-speed paths, so they are checked to 1e-6 (the requirement is one step).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable

import pytest

from eadrl.envs.common.geometry import rectangles_overlap
from eadrl.envs.road.conflicts import (
    CROSSING,
    FOLLOW,
    HYSTERESIS_DEG,
    KINDS,
    LEAD,
    NO_KIND,
    ONCOMING,
    ONCOMING_MIN_DEG,
    SAME_DIRECTION_MAX_DEG,
    CarState,
    ConflictTracker,
    encounter,
    encounter_kind,
    time_to_collision,
)

EAST, NORTH, WEST = 0.0, 0.5 * math.pi, math.pi
DT = 0.1  # [s] SUMO step


def car(
    x: float, y: float, heading_rad: float = EAST, speed: float = 0.0, length: float = 4.0, width: float = 2.0
) -> CarState:
    return CarState(x, y, heading_rad, speed, length, width)


def rotated(c: CarState, angle_rad: float) -> CarState:
    """The same car with the whole scene turned about the origin (TTC and kind must not change)."""
    ca, sa = math.cos(angle_rad), math.sin(angle_rad)
    return c._replace(x_m=ca * c.x_m - sa * c.y_m, y_m=sa * c.x_m + ca * c.y_m, heading_rad=c.heading_rad + angle_rad)


# ---------------------------------------------------------------- TTC, hand-solved
def test_lead_ttc_is_bumper_gap_over_closing_speed() -> None:
    ego, lead = car(0.0, 0.0, speed=20.0), car(30.0, 0.0, speed=10.0)
    e = encounter(ego, lead)
    assert e.kind == LEAD
    assert e.gap_m == pytest.approx(26.0, abs=1e-9)  # 30 - 2 - 2
    assert e.ttc_s == pytest.approx(26.0 / 10.0, abs=1e-9)
    # a lateral offset inside the lane, a longer lead and a turned scene change nothing but the gap
    assert time_to_collision(ego, lead._replace(y_m=0.6)) == pytest.approx(2.6, abs=1e-9)
    truck = lead._replace(x_m=33.0, length_m=10.0)  # rear bumper at 28 as before
    assert time_to_collision(ego, truck) == pytest.approx(2.6, abs=1e-9)
    for angle in (0.3, 2.0, -2.5):
        assert time_to_collision(rotated(ego, angle), rotated(lead, angle)) == pytest.approx(2.6, abs=1e-9)


def test_follower_ttc() -> None:
    ego, follower = car(0.0, 0.0, speed=15.0), car(-20.0, 0.0, speed=25.0)
    e = encounter(ego, follower)
    assert e.kind == FOLLOW
    assert e.ttc_s == pytest.approx(16.0 / 10.0, abs=1e-9)  # gap 20 - 4 closed at 10 m/s
    assert encounter(ego, follower._replace(speed_m_s=10.0)).ttc_s == math.inf  # slower follower: gap opens


def test_oncoming_head_on_ttc() -> None:
    ego, other = car(0.0, 0.0, speed=10.0), car(50.0, 0.0, WEST, speed=15.0)
    e = encounter(ego, other)
    assert e.kind == ONCOMING
    assert e.ttc_s == pytest.approx(46.0 / 25.0, abs=1e-9)  # gap / (v1 + v2)
    # the oncoming lane 3.5 m to the left: they pass with 1.5 m clearance
    assert time_to_collision(ego, other._replace(y_m=3.5)) == math.inf


def test_crossing_ttc_at_right_angles() -> None:
    # The ego's front reaches the other's path strip (x = -1) at (20 - 2 - 1) / 10 = 1.7 s, but the other's front
    # reaches the ego's path strip (y = -1) only at (30 - 2 - 1) / 15 = 1.8 s, when the ego still covers x = 0.
    ego, other = car(-20.0, 0.0, speed=10.0), car(0.0, -30.0, NORTH, speed=15.0)
    e = encounter(ego, other)
    assert e.kind == CROSSING
    assert e.ttc_s == pytest.approx(1.8, abs=1e-9)
    assert time_to_collision(ego, other, horizon_s=1.7) == math.inf  # beyond the horizon
    assert time_to_collision(rotated(ego, 1.0), rotated(other, 1.0)) == pytest.approx(1.8, abs=1e-9)


def test_crossing_miss() -> None:
    # paths cross at the origin: the ego clears the other's strip (centre x >= 3) at 1.3 s, the other enters the
    # ego's strip (centre y >= -3) at 5.7 s
    ego, other = car(-10.0, 0.0, speed=10.0), car(0.0, -60.0, NORTH, speed=10.0)
    e = encounter(ego, other)
    assert (e.kind, e.ttc_s) == (CROSSING, math.inf)


def test_touching_or_overlapping_now_is_zero_and_standing_apart_is_inf() -> None:
    ego = car(0.0, 0.0, speed=5.0)
    assert time_to_collision(ego, car(4.0, 0.0)) == 0.0  # bumpers touch
    assert time_to_collision(ego, car(1.0, 1.0, NORTH)) == 0.0
    assert encounter(ego, car(1.0, 1.0, NORTH)).gap_m < 0.0
    assert time_to_collision(car(0.0, 0.0), car(10.0, 0.0)) == math.inf  # nobody moves


def test_gap_is_bumper_gap_in_line_and_lateral_clearance_abreast() -> None:
    ego = car(0.0, 0.0)
    assert encounter(ego, car(-12.0, 0.0)).gap_m == pytest.approx(8.0, abs=1e-9)
    assert encounter(ego, car(0.0, 3.5)).gap_m == pytest.approx(1.5, abs=1e-9)
    # corner to corner (3 m, 4 m apart, true distance 5 m): a lower bound
    assert encounter(ego, car(7.0, 6.0)).gap_m == pytest.approx(4.0, abs=1e-9)


def test_ttc_agrees_with_sampled_rectangle_overlap() -> None:
    """Random pairs against the independent overlap test of ``eadrl.envs.common.geometry`` on a 0.01 s grid."""
    rng = random.Random(7)
    dt, horizon, hits = 0.01, 5.0, 0
    for _ in range(300):
        ego = CarState(0.0, 0.0, rng.uniform(-3.2, 3.2), rng.uniform(0.0, 20.0), rng.uniform(3.0, 6.0), rng.uniform(1.5, 2.5))
        other = CarState(
            rng.uniform(-20.0, 20.0),
            rng.uniform(-20.0, 20.0),
            rng.uniform(-3.2, 3.2),
            rng.uniform(0.0, 20.0),
            rng.uniform(3.0, 12.0),
            rng.uniform(1.5, 2.5),
        )
        ttc = time_to_collision(ego, other, horizon)

        def overlap(t: float, grow: float = 0.0, a: CarState = ego, b: CarState = other) -> bool:
            return rectangles_overlap(
                (a.x_m + t * a.speed_m_s * math.cos(a.heading_rad), a.y_m + t * a.speed_m_s * math.sin(a.heading_rad)),
                a.heading_rad,
                a.length_m + grow,
                a.width_m + grow,
                (b.x_m + t * b.speed_m_s * math.cos(b.heading_rad), b.y_m + t * b.speed_m_s * math.sin(b.heading_rad)),
                b.heading_rad,
                b.length_m + grow,
                b.width_m + grow,
            )

        first = next((k * dt for k in range(int(horizon / dt) + 1) if overlap(k * dt)), math.inf)
        assert ttc <= first + 1e-9
        if ttc < math.inf:
            hits += 1
            assert overlap(ttc, grow=1e-6)  # they touch at the TTC
            assert first - ttc < dt + 1e-9 or first == math.inf  # a graze shorter than a grid step may be missed
    assert 30 <= hits <= 270  # the sample holds collisions and misses


# ---------------------------------------------------------------- kinds
@pytest.mark.parametrize(
    ("dh_deg", "kind"),
    [
        (0.0, LEAD),
        (SAME_DIRECTION_MAX_DEG - 0.5, LEAD),
        (SAME_DIRECTION_MAX_DEG + 0.5, CROSSING),
        (90.0, CROSSING),
        (-90.0, CROSSING),
        (ONCOMING_MIN_DEG - 0.5, CROSSING),
        (ONCOMING_MIN_DEG + 0.5, ONCOMING),
        (180.0, ONCOMING),
        (-175.0, ONCOMING),
    ],
)
def test_kind_by_heading_difference(dh_deg: float, kind: str) -> None:
    for ego_heading in (0.0, 3.0, -2.0):  # across the wrap at +-180 deg
        ego = car(0.0, 0.0, ego_heading)
        ahead = car(20.0 * math.cos(ego_heading), 20.0 * math.sin(ego_heading), ego_heading + math.radians(dh_deg))
        assert encounter_kind(ego, ahead) == kind
        assert encounter(ego, ahead).kind == kind


def test_lead_or_follow_by_side_along_the_ego_heading() -> None:
    ego = car(0.0, 0.0, NORTH)
    assert encounter_kind(ego, car(3.5, 10.0, NORTH)) == LEAD  # ahead in the next lane
    assert encounter_kind(ego, car(-3.5, -1.0, NORTH)) == FOLLOW


@pytest.mark.parametrize(
    ("previous", "dh_deg", "kind"),
    [
        (CROSSING, SAME_DIRECTION_MAX_DEG - HYSTERESIS_DEG + 1.0, CROSSING),
        (CROSSING, SAME_DIRECTION_MAX_DEG - HYSTERESIS_DEG - 1.0, LEAD),
        (LEAD, SAME_DIRECTION_MAX_DEG + HYSTERESIS_DEG - 1.0, LEAD),
        (LEAD, SAME_DIRECTION_MAX_DEG + HYSTERESIS_DEG + 1.0, CROSSING),
        (CROSSING, ONCOMING_MIN_DEG + HYSTERESIS_DEG - 1.0, CROSSING),
        (CROSSING, ONCOMING_MIN_DEG + HYSTERESIS_DEG + 1.0, ONCOMING),
        (ONCOMING, ONCOMING_MIN_DEG - HYSTERESIS_DEG + 1.0, ONCOMING),
        (ONCOMING, ONCOMING_MIN_DEG - HYSTERESIS_DEG - 1.0, CROSSING),
    ],
)
def test_kind_hysteresis(previous: str, dh_deg: float, kind: str) -> None:
    ego, other = car(0.0, 0.0), car(20.0, 0.0, math.radians(dh_deg))
    assert encounter_kind(ego, other, previous) == kind


def test_tracker_keeps_a_kind_inside_the_hysteresis_band() -> None:
    tracker, ego = ConflictTracker(), car(0.0, 0.0)
    assert tracker.update(0.0, ego, {"a": car(20.0, 0.0, math.radians(40.0))}).encounters["a"].kind == CROSSING
    assert tracker.update(0.1, ego, {"a": car(20.0, 0.0, math.radians(28.0))}).encounters["a"].kind == CROSSING
    assert tracker.update(0.2, ego, {"a": car(20.0, 0.0, math.radians(24.0))}).encounters["a"].kind == LEAD
    assert tracker.update(0.3, ego, {"a": car(20.0, 0.0, math.radians(28.0))}).encounters["a"].kind == LEAD


# ---------------------------------------------------------------- tracker: TTC by kind
def test_snapshot_by_kind_and_episode_summary() -> None:
    ego = car(0.0, 0.0, speed=20.0)
    others = {
        "lead": car(30.0, 0.0, speed=10.0),  # 2.6 s
        "lead_far": car(60.0, 0.0, speed=10.0),  # 5.6 s, farther
        "follower": car(-20.0, 0.0, speed=30.0),  # 1.6 s
        "crosser": car(40.0, -40.0, NORTH, speed=20.0),  # ego front at x=37 (1.85 s), crosser front at y=-1 (1.85 s)
        "oncoming": car(100.0, 3.5, WEST, speed=20.0),  # next lane: passes
    }
    tracker = ConflictTracker()
    snap = tracker.update(0.0, ego, others)
    assert snap.lead.ttc_s == pytest.approx(2.6, abs=1e-9)
    assert (snap.lead.ttc_vehicle, snap.lead.nearest_vehicle) == ("lead", "lead")
    assert snap.lead.gap_m == pytest.approx(26.0, abs=1e-9)
    assert snap.follow.ttc_s == pytest.approx(1.6, abs=1e-9)
    assert snap.crossing.ttc_s == pytest.approx(1.85, abs=1e-9)
    assert snap.crossing.ttc_vehicle == "crosser"
    assert (snap.oncoming.ttc_s, snap.oncoming.ttc_vehicle, snap.oncoming.nearest_vehicle) == (math.inf, "", "oncoming")
    assert snap.min_ttc_s == pytest.approx(1.6, abs=1e-9)
    assert {k: e.kind for k, e in snap.encounters.items()} == {
        "lead": LEAD,
        "lead_far": LEAD,
        "follower": FOLLOW,
        "crosser": CROSSING,
        "oncoming": ONCOMING,
    }
    # one step later without the follower: its kind is empty now, but the episode keeps its minimum
    snap = tracker.update(0.1, ego, {"lead": others["lead"]})
    assert snap.follow == NO_KIND
    assert tracker.episode_summary() == pytest.approx(
        {
            "min_ttc_lead_s": 2.6,
            "min_ttc_follow_s": 1.6,
            "min_ttc_crossing_s": 1.85,
            "min_ttc_oncoming_s": math.inf,
            "min_pet_s": math.inf,
        },
        abs=1e-9,
    )
    assert tracker.episode_summary(gaps=True)["min_gap_follow_m"] == pytest.approx(16.0, abs=1e-9)
    tracker.reset()
    assert tracker.episode_summary(gaps=True) == dict.fromkeys(
        [f"min_ttc_{k}_s" for k in KINDS] + ["min_pet_s"] + [f"min_gap_{k}_m" for k in KINDS], math.inf
    )


def test_tracker_rejects_bad_settings() -> None:
    with pytest.raises(ValueError, match="horizon_s"):
        ConflictTracker(horizon_s=0.0)
    with pytest.raises(ValueError, match="pet_window_s"):
        ConflictTracker(pet_window_s=-1.0)


# ---------------------------------------------------------------- PET
Motion = Callable[[float], CarState]  # a car's state at time t [s]


def run(
    ego_at: Motion,
    others_at: dict[str, Motion],
    t_end_s: float = 10.0,
    t0_s: float = 0.03,
    tracker: ConflictTracker | None = None,
) -> tuple[ConflictTracker, dict[str, list[tuple[float, float]]]]:
    """Step a scene of straight constant-speed cars (functions of time) every 0.1 s; the PETs seen, by car."""
    tracker = tracker or ConflictTracker()
    pets: dict[str, list[tuple[float, float]]] = {}
    for k in range(round(t_end_s / DT)):
        t = t0_s + k * DT  # off the round numbers, so entries and exits fall inside steps
        snap = tracker.update(t, ego_at(t), {vid: f(t) for vid, f in others_at.items()})
        for vid, pet in snap.pets.items():
            pets.setdefault(vid, []).append((t, pet))
    return tracker, pets


def test_pet_right_angle_crossing_hand_solved() -> None:
    # Conflict area: the 2 m x 2 m square at the origin; a 4 m x 2 m car covers it while its centre is within
    # a = 2 + 1 = 3 m of the origin along its path. The other car (north at 10 m/s from y = -20) leaves it at
    # y = 3, t = 2.3 s; the ego (east at 10 m/s from x = -41) enters it at x = -3, t = 3.8 s: PET = 1.5 s.
    tracker, pets = run(
        lambda t: car(-41.0 + 10.0 * t, 0.0, speed=10.0), {"f": lambda t: car(0.0, -20.0 + 10.0 * t, NORTH, 10.0)}
    )
    assert list(pets) == ["f"] and len(pets["f"]) == 1
    t_seen, pet = pets["f"][0]
    assert pet == pytest.approx(1.5, abs=1e-6)
    assert 3.8 <= t_seen < 3.8 + DT  # reported at the step the ego enters
    assert tracker.episode_summary()["min_pet_s"] == pytest.approx(1.5, abs=1e-6)
    assert tracker.episode_summary()["min_ttc_crossing_s"] == math.inf  # no collision course


def test_pet_ego_first_and_another_angle() -> None:
    # 60 deg: a = 2 + (1 + 1 cos 60) / sin 60 = 2 + sqrt(3) for both cars. The ego (east at 10 m/s from x = -10)
    # leaves at (10 + a) / 10; the other (heading 60 deg at 8 m/s, 30 m before the origin) enters at (30 - a) / 8.
    a = 2.0 + math.sqrt(3.0)
    h = math.radians(60.0)
    _, pets = run(
        lambda t: car(-10.0 + 10.0 * t, 0.0, speed=10.0),
        {"f": lambda t: car((8.0 * t - 30.0) * math.cos(h), (8.0 * t - 30.0) * math.sin(h), h, 8.0)},
    )
    assert pets["f"][0][1] == pytest.approx((30.0 - a) / 8.0 - (10.0 + a) / 10.0, abs=1e-6)


def test_pet_of_a_car_first_seen_past_the_point_is_back_extrapolated() -> None:
    # the other car is first seen at y = 5 heading north at 10 m/s: it left the area (y = 3) at t = 0.03 - 0.2 s;
    # the ego enters at x = -3, t = 0.03 + 3.0 s
    _, pets = run(
        lambda t: car(-33.0 + 10.0 * (t - 0.03), 0.0, speed=10.0),
        {"f": lambda t: car(0.0, 5.0 + 10.0 * (t - 0.03), NORTH, 10.0)},
    )
    assert pets["f"][0][1] == pytest.approx(3.2, abs=1e-6)


def test_pet_zero_when_both_occupy_the_area() -> None:
    # both arrive together: a collision course, PET 0
    _, pets = run(lambda t: car(-20.0 + 10.0 * t, 0.0, speed=10.0), {"f": lambda t: car(0.0, -20.0 + 10.0 * t, NORTH, 10.0)})
    assert pets["f"][0][1] == 0.0


def yielding(t: float) -> CarState:
    """The ego from x = -14 at 10 m/s braking at 10 m/s2: it stops at x = -9 after 1 s, 6 m short of the area (x = -3)."""
    tau = min(t, 1.0)
    return car(-14.0 + 10.0 * tau - 5.0 * tau**2, 0.0, speed=max(0.0, 10.0 - 10.0 * t))


def test_no_pet_when_paths_never_cross() -> None:
    scenes = {
        # side by side in the same direction, and oncoming in the next lane
        "parallel": (lambda t: car(10.0 * t, 0.0, speed=10.0), {"b": lambda t: car(5.0 + 10.0 * t, 3.5, speed=10.0)}),
        "oncoming": (lambda t: car(10.0 * t, 0.0, speed=10.0), {"b": lambda t: car(80.0 - 10.0 * t, 3.5, WEST, 10.0)}),
        # both already past the crossing point, moving apart
        "diverging": (lambda t: car(5.0 + 10.0 * t, 0.0, speed=10.0), {"b": lambda t: car(0.0, 5.0 + 10.0 * t, NORTH, 10.0)}),
        # the ego stops short of the crossing and the other car passes
        "yield": (yielding, {"b": lambda t: car(0.0, -30.0 + 10.0 * t, NORTH, 10.0)}),
    }
    for name, (ego_at, others_at) in scenes.items():
        tracker, pets = run(ego_at, others_at)
        assert pets == {}, name
        assert tracker.episode_summary()["min_pet_s"] == math.inf, name


def test_reset_forgets_a_half_seen_conflict() -> None:
    other = lambda t: car(0.0, -20.0 + 10.0 * t, NORTH, 10.0)  # noqa: E731
    ego = lambda t: car(-41.0 + 10.0 * t, 0.0, speed=10.0)  # noqa: E731
    tracker, pets = run(ego, {"f": other}, t_end_s=3.0)  # the other has left, the ego not arrived
    assert pets == {}
    tracker.reset()
    # a new episode in which the ego alone drives through: no exit of the other car is remembered
    _, pets = run(lambda t: ego(t + 3.0), {}, t_end_s=2.0, tracker=tracker)
    assert pets == {} and tracker.min_pet_s == math.inf
