"""COLREGs encounter classification and compliance monitor (eadrl.envs.maritime.colregs)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pytest

from eadrl.envs.maritime.colregs import (
    ROLE_OF,
    ROLE_TABLE,
    ColregsMonitor,
    ColregsThresholds,
    Encounter,
    Role,
    classify_encounters,
)
from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.imazu import IMAZU_CASE_IDS, imazu_scenario
from eadrl.envs.maritime.risk import pairwise_risk
from eadrl.envs.maritime.vessel import SUPPLY_VESSEL

E = Encounter
HO, CGW, CSO, OT, OTN = E.HEAD_ON, E.CROSSING_GIVE_WAY, E.CROSSING_STAND_ON, E.OVERTAKING, E.OVERTAKEN
MIRROR = {E.NONE: E.NONE, HO: HO, CGW: CSO, CSO: CGW, OT: OTN, OTN: OT}
# Gate wide open: the truth tables test the angle sectors only (TCPA > 0 is still required).
OPEN_GATE = ColregsThresholds(max_tcpa_s=math.inf, max_dcpa_m=math.inf)


def _scene(positions, courses_deg, speeds):
    courses = np.radians(courses_deg)
    pos = np.asarray(positions, dtype=float)
    vel = np.stack((speeds * np.cos(courses), speeds * np.sin(courses)), axis=1)
    n = len(courses)
    risk = pairwise_risk(pos, vel, courses, np.full(n, 100.0), np.full(n, 20.0))
    return pos, courses, vel, risk


def _classify_pair(beta_deg, ct_deg, own_speed=5.0, target_speed=5.0, range_m=2000.0, thresholds=OPEN_GATE):
    """Own ship at the origin heading north; target at bearing beta, course C_T (both degrees)."""
    b = math.radians(beta_deg)
    pos, courses, vel, risk = _scene(
        [[0.0, 0.0], [range_m * math.cos(b), range_m * math.sin(b)]], [0.0, ct_deg], np.array([own_speed, target_speed])
    )
    assert risk.tcpa_s[0, 1] > 0.0, "test geometry must be closing"
    enc = classify_encounters(pos, courses, vel, risk, thresholds)
    assert enc[1, 0] == MIRROR[Encounter(enc[0, 1])]
    return Encounter(enc[0, 1])


# ----------------------------------------------------------------------------- classification


@pytest.mark.parametrize(
    ("beta_deg", "ct_deg", "own_speed", "target_speed", "expected"),
    [
        # Head-on: |C_T - 180°| <= 15° and either ship within 20° of the other's bow (alpha = beta + 180° - C_T).
        (0.0, 180.0, 5.0, 5.0, HO),
        (19.9, 180.0, 5.0, 5.0, HO),
        (340.1, 180.0, 5.0, 5.0, HO),
        (0.0, 194.9, 5.0, 5.0, HO),
        (0.0, 165.1, 5.0, 5.0, HO),
        # Just outside the course window: a crossing. C_T = 195.1°: alpha = -15.1°, own ship on the target's port
        # side -> own gives way; C_T = 164.9°: alpha = +15.1° -> the target gives way.
        (0.0, 195.1, 5.0, 5.0, CGW),
        (0.0, 164.9, 5.0, 5.0, CSO),
        # The own ship is off the target's bow by more than 20° but the target is within 20° of the own bow.
        (4.0, 176.0, 5.0, 5.0, HO),
        (25.0, 186.0, 5.0, 5.0, HO),  # alpha = 19°
        # Nearly reciprocal, both see the other to starboard (alpha = 25°, 30°): the ship whose course the other
        # crosses from starboard to port gives way (C_T in (180°, 360°): the own ship).
        (30.0, 185.0, 5.0, 5.0, CGW),
        (25.0, 175.0, 5.0, 5.0, CSO),
        # Crossing: target to starboard, beta in (0°, 112.5°] -> give way; to port -> stand on.
        (45.0, 270.0, 5.0, 5.0, CGW),
        (4.9, 250.0, 5.0, 5.0, CGW),  # alpha = -65.1°: own ship on the target's port side (Rule 15 from both)
        (112.4, 250.0, 5.0, 5.0, CGW),
        (300.0, 90.0, 5.0, 5.0, CSO),
        (355.1, 110.0, 5.0, 5.0, CSO),
        (247.6, 110.0, 5.0, 6.0, CSO),
        # Converging under 67.5° of course difference (no role in set A): crossings by the side of the target.
        (75.0, 330.0, 5.0, 5.0, CGW),
        (285.0, 30.0, 5.0, 5.0, CSO),
        (85.0, 350.0, 5.0, 5.0, CGW),
        # Abaft the own beam (beta > 112.5°): the target comes up from astern, the own ship is overtaken.
        (112.6, 250.0, 5.0, 5.0, OTN),
        (247.4, 110.0, 5.0, 6.0, OTN),
        (112.6, 0.0, 3.0, 6.0, OTN),
        (247.4, 0.0, 3.0, 6.0, OTN),
        (180.0, 0.0, 3.0, 6.0, OTN),
        # Just forward of 112.5°: the faster target is a crossing vessel (it sees the own ship on its port side).
        (112.4, 0.0, 3.0, 6.0, CGW),
        (247.6, 0.0, 3.0, 6.0, CSO),
        # Overtaking: the own ship more than 22.5° abaft the target's beam (alpha in (112.5°, 247.5°)), closing.
        (292.6, 0.0, 6.0, 3.0, OT),
        (67.4, 0.0, 6.0, 3.0, OT),
        (0.0, 0.0, 6.0, 3.0, OT),
        (10.0, 60.0, 6.0, 1.0, OT),
        # Not faster along the target's course, but abaft its beam and closing: still overtaking (Rule 13(b)).
        (30.0, 330.0, 5.0, 5.0, OT),
        (292.4, 0.0, 6.0, 3.0, CSO),  # alpha = 112.4°: the target sees the own ship on its starboard side
        (67.6, 0.0, 6.0, 3.0, CGW),
    ],
)
def test_truth_table_at_the_boundary_angles(beta_deg, ct_deg, own_speed, target_speed, expected):
    assert _classify_pair(beta_deg, ct_deg, own_speed, target_speed) == expected


@pytest.mark.parametrize(("side_deg", "expected"), [(1.0, CGW), (-1.0, CSO)])
def test_converging_at_30_deg_on_a_collision_course(side_deg, expected):
    # Equal speeds meeting at (6 km, 0) after 1200 s; the target's course differs by 30° from the own ship's, so it
    # comes from 75° on the starboard (C_T = 330°) or port (C_T = 030°) bow. Default gate: TCPA 1200 s, DCPA 0.
    course = math.radians(-30.0 * side_deg)
    start = np.array([6000.0, 0.0]) - 6000.0 * np.array([math.cos(course), math.sin(course)])
    pos, courses, vel, risk = _scene([[0.0, 0.0], start], [0.0, math.degrees(course)], np.array([5.0, 5.0]))
    assert risk.tcpa_s[0, 1] == pytest.approx(1200.0) and risk.dcpa_m[0, 1] < 1.0
    enc = classify_encounters(pos, courses, vel, risk)
    assert (enc[0, 1], enc[1, 0]) == (expected, MIRROR[expected])
    assert ROLE_OF[Encounter(enc[0, 1])] == (Role.GIVE_WAY if side_deg > 0 else Role.STAND_ON)


def test_gate_tcpa_dcpa_and_close_range():
    default = ColregsThresholds()
    # Head-on 2 km apart, closing: TCPA 200 s, DCPA 0 -> situation.
    assert _classify_pair(0.0, 180.0, thresholds=default) == HO
    # 20 km apart: TCPA 2000 s > 1500 s -> no situation yet.
    assert _classify_pair(0.0, 180.0, range_m=20000.0, thresholds=default) == E.NONE
    # Reciprocal courses with a bearing offset: 2 km and 10° (DCPA 347 m), 8 km and 4° (DCPA 558 m): head-on.
    assert _classify_pair(10.0, 180.0, thresholds=default) == HO
    assert _classify_pair(4.0, 180.0, range_m=8000.0, thresholds=default) == HO
    # Crossing with DCPA > max_dcpa_m: no situation, unless within close range (926 m).
    b = math.radians(60.0)
    pos, courses, vel, risk = _scene(
        [[0.0, 0.0], [800.0 * math.cos(b), 800.0 * math.sin(b)]], [0.0, 250.0], np.array([1.0, 1.0])
    )
    assert risk.tcpa_s[0, 1] > 0.0 and risk.dcpa_m[0, 1] > 1.0 and risk.distance_m[0, 1] < 926.0
    assert classify_encounters(pos, courses, vel, risk, ColregsThresholds(max_dcpa_m=1.0))[0, 1] == CGW
    assert classify_encounters(pos, courses, vel, risk, ColregsThresholds(max_dcpa_m=1.0, close_range_m=0.0))[0, 1] == E.NONE
    # Diverging (TCPA < 0) pairs never get a situation.
    pos, courses, vel, risk = _scene([[0.0, 0.0], [500.0, 0.0]], [180.0, 0.0], np.array([5.0, 5.0]))
    assert risk.tcpa_s[0, 1] < 0.0
    assert not classify_encounters(pos, courses, vel, risk, OPEN_GATE).any()
    # Same course and speed, 500 m astern within close range: no relative motion (TCPA 0) is not overtaking.
    pos, courses, vel, risk = _scene([[0.0, 0.0], [500.0, 0.0]], [0.0, 0.0], np.array([5.0, 5.0]))
    assert risk.tcpa_s[0, 1] == 0.0
    assert not classify_encounters(pos, courses, vel, risk).any()


def test_course_from_velocity_heading_when_stopped():
    # Own ship heading north but drifting east (course 90°); target 2 km to the east heading west: by course
    # this is head-on, by heading it would be a crossing.
    pos = np.array([[0.0, 0.0], [0.0, 2000.0]])
    heading = np.array([0.0, -math.pi / 2])
    vel = np.array([[0.0, 3.0], [0.0, -3.0]])
    risk = pairwise_risk(pos, vel, heading, [100.0, 100.0], [20.0, 20.0])
    assert classify_encounters(pos, heading, vel, risk)[0, 1] == HO
    # A stopped target (below course_min_speed_m_s) is classified by its heading: 1 km ahead, heading north,
    # approached from astern -> overtaking.
    pos = np.array([[0.0, 0.0], [1000.0, 0.0]])
    heading = np.array([0.0, 0.0])
    vel = np.array([[5.0, 0.0], [0.0, 0.1]])
    risk = pairwise_risk(pos, vel, heading, [100.0, 100.0], [20.0, 20.0])
    enc = classify_encounters(pos, heading, vel, risk)
    assert enc[0, 1] == OT and enc[1, 0] == OTN


def _signed_deg(angle_deg: float) -> float:
    return (angle_deg + 180.0) % 360.0 - 180.0


def _sector_table(beta: float, alpha: float, ct: float) -> Encounter:
    """The default sectors (ColregsThresholds docstring) of a closing pair at risk, angles in degrees, as a plain table."""
    beta, alpha = _signed_deg(beta), _signed_deg(alpha)
    if abs(ct - 180.0) <= 15.0 and (abs(beta) <= 20.0 or abs(alpha) <= 20.0):
        return HO
    if abs(alpha) > 112.5 and abs(beta) <= 112.5:
        return OT
    if abs(beta) > 112.5 and abs(alpha) <= 112.5:
        return OTN
    # Side of the other ship, seen by each: +1 starboard, -1 port, 0 dead ahead or abaft the beam.
    own_side = 0.0 if abs(beta) > 112.5 else math.copysign(1.0, beta) * (beta != 0.0)
    target_side = 0.0 if abs(alpha) > 112.5 else math.copysign(1.0, alpha) * (alpha != 0.0)
    if own_side != target_side:
        return CGW if own_side > target_side else CSO
    sin_ct = math.sin(math.radians(ct))
    return CGW if sin_ct < 0.0 else CSO if sin_ct > 0.0 else E.NONE


def test_matches_the_sector_table_and_every_closing_pair_gets_a_role():
    rng = np.random.default_rng(11)
    seen = set()
    for _ in range(600):
        pos = rng.uniform(-3000.0, 3000.0, (2, 2))
        courses_deg = rng.uniform(0.0, 360.0, 2)
        speeds = rng.uniform(0.5, 8.0, 2)
        pos, courses, vel, risk = _scene(pos, courses_deg, speeds)
        enc = classify_encounters(pos, courses, vel, risk, OPEN_GATE)
        bearing = math.degrees(math.atan2(*(pos[1] - pos[0])[::-1]))
        beta = (bearing - courses_deg[0]) % 360.0
        alpha = (bearing + 180.0 - courses_deg[1]) % 360.0
        ct = (courses_deg[1] - courses_deg[0]) % 360.0
        expected = _sector_table(beta, alpha, ct) if risk.tcpa_s[0, 1] > 0.0 else E.NONE
        assert enc[0, 1] == expected
        assert (expected != E.NONE) == (risk.tcpa_s[0, 1] > 0.0)  # every closing pair gets a role
        seen.add(expected)
    assert seen == set(Encounter)


def test_classification_is_symmetric_on_random_scenes():
    rng = np.random.default_rng(5)
    counts = np.zeros(len(Encounter), dtype=int)
    mirror = np.array([MIRROR[e] for e in Encounter])
    for thresholds in (ColregsThresholds(), OPEN_GATE):
        for _ in range(30):
            n = 30
            pos = rng.uniform(-8000.0, 8000.0, (n, 2))
            heading = rng.uniform(-np.pi, np.pi, n)
            speed = rng.uniform(0.0, 9.0, n)
            course = heading + rng.normal(0.0, 0.05, n)
            vel = np.stack((speed * np.cos(course), speed * np.sin(course)), axis=1)
            risk = pairwise_risk(pos, vel, heading, np.full(n, 100.0), np.full(n, 20.0))
            enc = classify_encounters(pos, heading, vel, risk, thresholds)
            assert enc.shape == (n, n)
            np.testing.assert_array_equal(enc, mirror[enc.T])
            assert np.all(np.diag(enc) == E.NONE)
            counts += np.bincount(enc.ravel(), minlength=len(Encounter))
    assert np.all(counts > 0), counts


# Role of the own ship towards every target of every Imazu case at t = 0, derived by hand from the case geometry
# (course@bearing, imazu.py and test_imazu.PUBLISHED): every target is on a collision course (DCPA 0, TCPA 1200 s).
IMAZU_ENCOUNTERS = {
    1: (HO,),  # 180@0: dead ahead, reciprocal
    2: (CGW,),  # 270@45: target to starboard
    3: (OT,),  # slow 000@0: own ship right astern of it, closing
    4: (CSO,),  # 045@292.5: target to port, own ship on its starboard bow (alpha 67.5°)
    5: (HO, CGW),
    6: (CGW, CGW),  # 350@85, 315@67.5: to starboard, courses only 10° / 45° apart
    7: (OT, CGW),
    8: (HO, CSO),  # 090@315: to port
    9: (CGW, CGW),  # 330@75 to starboard
    10: (CGW, CSO),  # 015@277.5 to port (alpha 82.5°)
    11: (CSO, CGW),
    12: (HO, CGW, CGW),
    13: (HO, CSO, CSO),  # 010@275, 045@292.5 to port
    14: (CGW, CGW, CGW),
    15: (OT, CGW, CGW),
    16: (CSO, CSO, CGW),
    17: (OT, CSO, CGW),
    18: (CGW, CGW, CGW),  # 225@22.5: 45° off reciprocal, so a crossing from starboard, not head-on
    19: (CSO, CGW, CGW),
    20: (OT, CGW, CGW),
    21: (CGW, CSO, CGW),
    22: (OT, CGW, CGW),  # case 15's geometry
}


@pytest.mark.parametrize("case", IMAZU_CASE_IDS)
def test_role_of_the_own_ship_towards_every_imazu_target_at_the_start(case):
    vessels = imazu_scenario(case).vessels
    pos = np.array([v.waypoints_m[0] for v in vessels])
    leg = np.array([v.waypoints_m[1] - v.waypoints_m[0] for v in vessels])
    heading = np.arctan2(leg[:, 1], leg[:, 0])
    speed = np.array([v.speed_m_s for v in vessels])
    vel = speed[:, None] * np.stack((np.cos(heading), np.sin(heading)), axis=1)
    n = len(vessels)
    risk = pairwise_risk(pos, vel, heading, np.full(n, SUPPLY_VESSEL.length_m), np.full(n, SUPPLY_VESSEL.beam_m))
    enc = classify_encounters(pos, heading, vel, risk)
    assert tuple(Encounter(e) for e in enc[0, 1:]) == IMAZU_ENCOUNTERS[case]
    assert all(ROLE_TABLE[enc[0, 1:]] != int(Role.NONE))


def test_roles():
    assert ROLE_OF[HO] == ROLE_OF[CGW] == ROLE_OF[OT] == Role.GIVE_WAY
    assert ROLE_OF[CSO] == ROLE_OF[OTN] == Role.STAND_ON
    assert ROLE_OF[E.NONE] == Role.NONE
    with pytest.raises(TypeError):
        ROLE_OF[E.NONE] = Role.GIVE_WAY  # type: ignore[index]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"head_on_bearing_deg": 0.0},
        {"head_on_bearing_deg": 120.0},
        {"overtaking_bearing_deg": 180.0},
        {"head_on_course_diff_deg": -1.0},
        {"head_on_course_diff_deg": 90.0},
        {"course_min_speed_m_s": math.nan},
        {"max_tcpa_s": 0.0},
        {"max_dcpa_m": math.nan},
        {"close_range_m": -1.0},
    ],
)
def test_thresholds_validation(kwargs):
    with pytest.raises(ValueError, match="ColregsThresholds"):
        ColregsThresholds(**kwargs)


def test_classify_rejects_bad_shapes():
    pos, courses, vel, risk = _scene([[0.0, 0.0], [1000.0, 0.0]], [0.0, 180.0], np.array([5.0, 5.0]))
    with pytest.raises(ValueError, match="position_m"):
        classify_encounters(pos[:1], courses, vel, risk)
    with pytest.raises(ValueError, match="heading_rad"):
        classify_encounters(pos, courses[:, None], vel, risk)
    _, _, _, risk3 = _scene([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [0.0, 0.0, 0.0], np.ones(3))
    with pytest.raises(ValueError, match="risk"):
        classify_encounters(pos, courses, vel, risk3)


def test_scene_classification_equals_the_pairwise_one():
    # Every pair of a many-vessel scene is classified as it would be alone (each result entry is assembled from the
    # two give-way views of its pair).
    rng = np.random.default_rng(9)
    for _ in range(20):
        n = 7
        pos = rng.uniform(-4000.0, 4000.0, (n, 2))
        courses = rng.uniform(0.0, 360.0, n)
        speeds = rng.uniform(0.1, 8.0, n)
        pos, courses, vel, risk = _scene(pos, courses, speeds)
        enc = classify_encounters(pos, courses, vel, risk, OPEN_GATE)
        for i in range(n):
            for j in range(i + 1, n):
                pair = [i, j]
                _, _, _, pair_risk = _scene(pos[pair], np.degrees(courses[pair]), speeds[pair])
                alone = classify_encounters(pos[pair], courses[pair], vel[pair], pair_risk, OPEN_GATE)
                assert (enc[i, j], enc[j, i]) == (alone[0, 1], alone[1, 0])


# ----------------------------------------------------------------------------- monitor

#: ``schedule(t, heading, speed, planned)`` edits headings, speeds and planned courses [rad] in place
Schedule = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]


class Run(NamedTuple):
    monitor: ColregsMonitor
    penalty: np.ndarray  # (steps, N)
    latched: np.ndarray  # (steps, N, N)
    encounters: np.ndarray  # (steps, N, N) classify_encounters of each step
    heading: np.ndarray  # (steps, N) [rad]
    times: np.ndarray  # (steps,) [s]


def _simulate(
    positions, courses_deg, speeds, schedule: Schedule | None = None, duration_s=1800.0, dt_s=10.0, **monitor_kwargs
) -> Run:
    """Straight-line kinematics; the planned courses start as the initial courses (straight paths)."""
    pos = np.array(positions, dtype=float)
    heading = np.radians(courses_deg).astype(float)
    planned = heading.copy()
    speed = np.array(speeds, dtype=float)
    n = len(heading)
    monitor = ColregsMonitor(n, **monitor_kwargs)
    monitor.reset(heading, speed)
    penalties, latched, encounters, headings, times = [], [], [], [], []
    for t in np.arange(0.0, duration_s + dt_s / 2, dt_s):
        if schedule is not None:
            schedule(t, heading, speed, planned)
        vel = np.stack((speed * np.cos(heading), speed * np.sin(heading)), axis=1)
        risk = pairwise_risk(pos, vel, heading, np.full(n, 100.0), np.full(n, 20.0))
        enc = classify_encounters(pos, heading, vel, risk)
        penalty = monitor.update(enc, risk, heading, speed, float(t), planned)
        assert penalty.shape == (n,) and np.all((penalty >= 0.0) & (penalty <= 1.0))
        penalties.append(penalty)
        latched.append(monitor.latched.copy())
        encounters.append(enc)
        headings.append(heading.copy())
        times.append(t)
        pos += vel * dt_s
    return Run(monitor, *(np.array(values) for values in (penalties, latched, encounters, headings, times)))


# Crossing on a collision course: own ship 0 heading north, target 1 coming from 45° on the starboard bow
# heading west, both at 5 m/s, CPA (DCPA 0) after 1200 s: crossing give-way for 0, stand-on for 1.
CROSSING = ([[0.0, 0.0], [6000.0, 6000.0]], [0.0, 270.0], [5.0, 5.0])


def _turn(vessel: int, at_s: float, to_deg: float) -> Schedule:
    def schedule(t, heading, speed, planned):
        if t >= at_s:
            heading[vessel] = math.radians(to_deg)

    return schedule


def test_give_way_turning_40_deg_to_starboard_early_is_compliant():
    run = _simulate(*CROSSING, _turn(0, 60.0, 40.0))
    assert run.latched[0, 0, 1] == CGW and run.latched[0, 1, 0] == CSO
    assert np.all(run.penalty == 0.0)
    s = run.monitor.summary()
    assert s["n_crossing_give_way"] == s["n_crossing_stand_on"] == 1.0
    assert s["n_give_way_compliant"] == 1.0 and s["give_way_compliance_rate"] == 1.0
    assert s["n_port_turns"] == s["n_give_way_failed_to_act"] == s["n_give_way_late"] == 0.0
    assert s["stand_on_compliance_rate"] == 1.0
    # The encounter stayed latched after the turn (DCPA opened beyond 1 NM) and was released after the CPA.
    assert (run.latched[:, 0, 1] == CGW).sum() > 10
    assert run.latched[-1, 0, 1] == E.NONE and not np.isnan(s["mean_encounter_duration_s"])
    assert s["mean_action_tcpa_s"] > 600.0


def test_give_way_slowing_down_counts_as_action():
    def slow(t, heading, speed, planned):
        if t >= 60.0:
            speed[0] = 1.0

    run = _simulate(*CROSSING, slow)
    s = run.monitor.summary()
    assert s["n_give_way_compliant"] == 1.0 and s["n_give_way_failed_to_act"] == 0.0
    assert np.all(run.penalty[:, 0] == 0.0)


def test_give_way_turning_to_port_is_penalised():
    run = _simulate(*CROSSING, _turn(0, 60.0, -40.0))
    assert np.all(run.penalty[run.times < 60.0, 0] == 0.0)
    assert np.all(run.penalty[(run.times >= 60.0) & (run.times < 300.0), 0] == 1.0)
    s = run.monitor.summary()
    assert s["n_port_turns"] == 1.0 and s["n_give_way_compliant"] == 0.0
    assert s["give_way_compliance_rate"] == 0.0


def test_give_way_doing_nothing_fails_to_act():
    run = _simulate(*CROSSING)
    tcpa = 1200.0 - run.times  # unchanged collision course
    # Early deadline 600 s: late (0.5) until the failure threshold (300 s), then failed (1.0) until the CPA.
    assert np.all(run.penalty[tcpa > 600.0, 0] == 0.0)
    assert np.all(run.penalty[(tcpa < 600.0) & (tcpa > 300.0), 0] == 0.5)
    assert np.all(run.penalty[(tcpa < 300.0) & (tcpa >= 0.0), 0] == 1.0)
    assert np.all(run.penalty[:, 1] == 0.0)  # the stand-on ship kept course and speed
    s = run.monitor.summary()
    assert s["n_give_way_failed_to_act"] == 1.0 and s["give_way_compliance_rate"] == 0.0
    assert s["stand_on_compliance_rate"] == 1.0


def test_stand_on_changing_course_before_give_way_failed_is_penalised():
    run = _simulate(*CROSSING, _turn(1, 100.0, 290.0))
    assert np.all(run.penalty[run.times < 100.0, 1] == 0.0)
    assert run.penalty[run.times == 100.0, 1] == 1.0
    s = run.monitor.summary()
    assert s["n_stand_on_violations"] == 1.0 and s["stand_on_compliance_rate"] == 0.0


def test_stand_on_may_act_after_give_way_failed_but_not_to_port():
    # Give-way ship 0 does nothing; it fails at TCPA 300 s (t = 900 s). Turning to starboard then is allowed.
    run = _simulate(*CROSSING, _turn(1, 950.0, 300.0))
    assert np.all(run.penalty[:, 1] == 0.0)
    assert run.monitor.summary()["stand_on_compliance_rate"] == 1.0
    # A port turn for a vessel on her own port side (Rule 17(c)) is penalised.
    run = _simulate(*CROSSING, _turn(1, 950.0, 240.0))
    assert np.all(run.penalty[run.times == 950.0, 1] == 1.0)
    s = run.monitor.summary()
    assert s["n_stand_on_port_turns"] == 1.0 and s["n_stand_on_violations"] == 0.0


def test_head_on_both_turning_to_starboard_is_compliant_for_both():
    def both(t, heading, speed, planned):
        if t >= 60.0:
            heading[:] = np.radians([35.0, 215.0])

    run = _simulate([[0.0, 0.0], [10000.0, 0.0]], [0.0, 180.0], [5.0, 5.0], both)
    assert run.latched[0, 0, 1] == run.latched[0, 1, 0] == HO
    assert np.all(run.penalty == 0.0)
    s = run.monitor.summary()
    assert s["n_head_on"] == 2.0 and s["n_give_way_compliant"] == 2.0
    assert run.monitor.summary(vessels=[1])["n_head_on"] == 1.0
    assert math.isnan(s["stand_on_compliance_rate"])


def test_overtaking_may_pass_on_either_side_and_overtaken_stands_on():
    # Own 8 m/s, 3 km behind a 3 m/s target on the same course; the overtaker turns 35° to port early.
    run = _simulate([[0.0, 0.0], [3000.0, 50.0]], [0.0, 0.0], [8.0, 3.0], _turn(0, 60.0, -35.0))
    assert run.latched[0, 0, 1] == OT and run.latched[0, 1, 0] == OTN
    assert np.all(run.penalty == 0.0)
    s = run.monitor.summary()
    assert s["n_overtaking"] == s["n_overtaken"] == 1.0 and s["give_way_compliance_rate"] == 1.0


# Overtaking: own ship 0 at 8 m/s comes up from right astern of the 3 m/s target 1, which is 2 km ahead and
# 600 m to port; abeam (the CPA) after 400 s.
OVERTAKING = ([[0.0, 0.0], [2000.0, -600.0]], [0.0, 0.0], [8.0, 3.0])


def test_overtaking_duty_holds_after_the_cpa_until_past_and_clear():
    run = _simulate(*OVERTAKING, duration_s=900.0)
    # Past and clear (Rule 13(d)): range opening, outside both domains and the target more than 22.5° abaft the
    # own beam, i.e. 600 m x tan(22.5°) = 249 m ahead of it: from t = 400 + 250 / 5 = 450 s on. The CPA alone
    # (t = 400 s) does not release it.
    held = run.times < 450.0
    assert np.all(run.latched[held, 0, 1] == OT) and np.all(run.latched[held, 1, 0] == OTN)
    assert np.all(run.latched[~held] == E.NONE)
    s = run.monitor.summary()
    assert s["n_overtaking"] == s["n_overtaken"] == 1.0 and s["n_encounters"] == 2.0
    # The overtaker never acted: late, then failed, until the CPA; after it nothing is left to act on.
    assert np.all(run.penalty[(run.times > 100.0) & (run.times < 400.0), 0] == 1.0)
    assert np.all(run.penalty[run.times > 400.0, 0] == 0.0)
    assert np.all(run.penalty[:, 1] == 0.0)  # the overtaken ship stood on


def test_an_overtaking_ship_cutting_across_the_bow_does_not_become_a_stand_on_crossing_vessel():
    # 20 s after the CPA (100 m ahead, 600 m to starboard of the target) the overtaker turns 40° to port, across the
    # target's bow. Seen afresh that is a crossing with the target giving way (the overtaker on its starboard side);
    # the latched overtaking duty holds instead (Rule 13(d)).
    run = _simulate(*OVERTAKING, _turn(0, 420.0, -40.0), duration_s=900.0)
    after_turn = (run.times >= 420.0) & (run.latched[:, 0, 1] != E.NONE)
    assert after_turn.sum() > 5 and np.any(run.encounters[after_turn, 0, 1] == CSO)
    assert np.all(run.latched[after_turn, 0, 1] == OT)
    assert set(run.latched[:, 0, 1].tolist()) == {int(OT), int(E.NONE)}
    assert run.monitor.summary()["n_encounters"] == 2.0


def _follow(vessel: int, bend_at_s: float, bend_deg: float, rate_deg: float = 5.0) -> Schedule:
    """The vessel's path bends by ``bend_deg`` at ``bend_at_s``; it steers for its planned course at ``rate_deg`` per
    step, starting one step after the plan changed (a rate of 0 keeps the old heading)."""

    def schedule(t, heading, speed, planned):
        step = math.radians(rate_deg)
        heading[vessel] += np.clip(wrap_angle_rad(planned[vessel] - heading[vessel]), -step, step)
        if t >= bend_at_s:
            planned[vessel] = math.radians(CROSSING[1][vessel] + bend_deg)

    return schedule


@pytest.mark.parametrize("bend_deg", [-30.0, 30.0])
def test_following_a_bent_path_is_no_manoeuvre(bend_deg):
    # The give-way ship's path bends 30° at t = 200 s (TCPA 1000 s) and the ship follows it, lagging behind: measured
    # from its heading at the start of the encounter, the port bend would be a port turn and the starboard bend an
    # action. Against the planned course neither is, and the ship that does nothing else fails to act.
    run = _simulate(*CROSSING, _follow(0, 200.0, bend_deg))
    assert math.degrees(run.heading[-1, 0]) == pytest.approx(bend_deg)  # it did follow the bend
    s = run.monitor.summary([0])
    assert s["n_crossing_give_way"] == 1.0 and s["n_port_turns"] == 0.0
    assert s["n_give_way_compliant"] == s["n_give_way_late"] == 0.0
    # The stand-on ship following a bent path keeps its course as planned.
    run = _simulate(*CROSSING, _follow(1, 200.0, bend_deg))
    assert run.monitor.summary([1])["n_stand_on_violations"] == 0.0 and np.all(run.penalty[:, 1] == 0.0)


def test_not_following_a_bend_to_starboard_is_a_port_turn():
    # Keeping the old heading while the planned course turns 30° to starboard puts the give-way ship 30° to port of
    # its plan.
    run = _simulate(*CROSSING, _follow(0, 200.0, 30.0, rate_deg=0.0))
    assert run.monitor.summary()["n_port_turns"] == 1.0
    assert np.all(run.penalty[run.times == 210.0, 0] == 1.0)


def test_summary_of_an_empty_episode_and_reset():
    monitor = ColregsMonitor(3)
    s = monitor.summary()
    assert s["n_encounters"] == 0.0 and math.isnan(s["give_way_compliance_rate"])
    monitor = _simulate(*CROSSING).monitor
    assert monitor.summary()["n_encounters"] == 2.0
    monitor.reset(np.zeros(2), np.ones(2))
    assert monitor.summary()["n_encounters"] == 0.0 and not monitor.latched.any()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_vessels": 0},
        {"n_vessels": 2.5},
        {"early_action_tcpa_s": 0.0},
        {"give_way_failed_tcpa_s": 700.0},
        {"give_way_failed_tcpa_s": -1.0},
        {"reaction_time_s": -1.0},
        {"min_course_change_deg": 0.0},
        {"min_course_change_deg": 180.0},
        {"min_speed_reduction_fraction": 0.0},
        {"min_speed_reduction_fraction": 1.5},
        {"port_turn_tolerance_deg": -5.0},
        {"stand_on_course_tolerance_deg": 200.0},
        {"stand_on_speed_tolerance_fraction": -0.1},
        {"release_distance_m": 0.0},
        {"late_action_penalty": 2.0},
    ],
)
def test_monitor_parameter_validation(kwargs):
    args = {"n_vessels": 2, **kwargs}
    with pytest.raises(ValueError, match="ColregsMonitor"):
        ColregsMonitor(**args)


def test_monitor_rejects_bad_shapes_and_time():
    monitor = ColregsMonitor(2)
    pos, courses, vel, risk = _scene([[0.0, 0.0], [1000.0, 0.0]], [0.0, 180.0], np.array([5.0, 5.0]))
    enc = classify_encounters(pos, courses, vel, risk)
    speed = np.array([5.0, 5.0])
    with pytest.raises(ValueError, match="shape"):
        monitor.reset(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="encounters"):
        monitor.update(enc[:1], risk, courses, speed, 0.0, courses)
    with pytest.raises(ValueError, match="heading_rad"):
        monitor.update(enc, risk, courses[:1], speed, 0.0, courses)
    with pytest.raises(ValueError, match="planned_course_rad"):
        monitor.update(enc, risk, courses, speed, 0.0, courses[:, None])
    monitor.update(enc, risk, courses, speed, 10.0, courses)
    with pytest.raises(ValueError, match="time_s"):
        monitor.update(enc, risk, courses, speed, 5.0, courses)


def test_released_pair_starts_again_only_at_the_next_update():
    # A latched pair is released when the range opens beyond release_distance_m; an encounter reported in that
    # same update does not latch until the next one.
    n = 2
    monitor = ColregsMonitor(n, release_distance_m=5000.0)
    monitor.reset(np.zeros(n), np.full(n, 5.0))
    enc = np.array([[E.NONE, CGW], [CSO, E.NONE]])

    def risk_at(distance_m):
        full = np.full((n, n), distance_m)
        np.fill_diagonal(full, np.inf)
        return pairwise_risk([[0.0, 0.0], [distance_m, 0.0]], np.zeros((n, 2)), np.zeros(n), [100.0] * n, [20.0] * n)._replace(
            distance_m=full, tcpa_s=np.full((n, n), 600.0)
        )

    def update(distance_m, time_s):
        monitor.update(enc, risk_at(distance_m), np.zeros(n), np.full(n, 5.0), time_s, np.zeros(n))

    update(3000.0, 0.0)
    assert monitor.latched[0, 1] == CGW
    update(6000.0, 10.0)
    assert not monitor.latched.any() and monitor.summary()["n_encounters"] == 2.0
    update(3000.0, 20.0)
    assert monitor.latched[0, 1] == CGW and monitor.summary()["n_encounters"] == 4.0


def _same_summary(a: dict[str, float], b: dict[str, float]) -> bool:
    pairs = zip(a.values(), b.values(), strict=True)
    return a.keys() == b.keys() and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in pairs)


@pytest.mark.parametrize("turn_deg", [40.0, -40.0, None])
def test_summaries_are_each_vessels_summary_in_one_pass(turn_deg: float | None) -> None:
    run = _simulate(*CROSSING, None if turn_deg is None else _turn(0, 60.0, turn_deg))
    monitor = run.monitor
    assert len(monitor.summaries()) == 2
    for vessel, summary in enumerate(monitor.summaries()):
        assert _same_summary(summary, monitor.summary([vessel]))
    assert monitor.summaries()[0]["n_crossing_give_way"] == 1.0 and monitor.summaries()[1]["n_crossing_stand_on"] == 1.0
