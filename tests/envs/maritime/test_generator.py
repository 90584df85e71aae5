"""The seeded encounter generator: the geometry of every kind, determinism and its settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eadrl.envs.maritime import compiled
from eadrl.envs.maritime import generator as generator_module
from eadrl.envs.maritime.generator import (
    _PAIR_KINDS,
    ADVERSE_KINDS,
    ENCOUNTER_KINDS,
    EncounterGenerator,
    GeneratorConfig,
    _draw_count,
    _Rejected,
    _Track,
)
from eadrl.envs.maritime.scenario import Scenario, VesselSpec

SEEDS = range(25)


# ---------------------------------------------------------------- independent geometry helpers of the tests
def motion(spec: VesselSpec) -> tuple[np.ndarray, float, float]:
    """(start, course, speed) of a vessel at t = 0."""
    delta = spec.waypoints_m[1] - spec.waypoints_m[0]
    return spec.waypoints_m[0], math.atan2(delta[1], delta[0]), spec.speed_m_s


def cpa(own: tuple[np.ndarray, float, float], target: tuple[np.ndarray, float, float]) -> tuple[float, float]:
    """(TCPA [s], DCPA [m]) on straight lines."""
    rel_p = target[0] - own[0]
    rel_v = target[2] * np.array([math.cos(target[1]), math.sin(target[1])]) - own[2] * np.array(
        [math.cos(own[1]), math.sin(own[1])]
    )
    tcpa = -float(rel_p @ rel_v) / float(rel_v @ rel_v)
    return tcpa, float(np.linalg.norm(rel_p + tcpa * rel_v))


def situation(own: tuple[np.ndarray, float, float], target: tuple[np.ndarray, float, float]) -> str:
    """Threshold set A of the project reference §8.3, from the own ship's point of view."""

    def deg(a: float) -> float:
        return math.degrees(a) % 360.0

    d = target[0] - own[0]
    beta = deg(math.atan2(d[1], d[0]) - own[1])
    alpha = deg(math.atan2(-d[1], -d[0]) - target[1])
    c_t = deg(target[1] - own[1])
    if (beta >= 355.0 or beta <= 5.0) and 175.0 <= c_t <= 185.0:
        return "head_on"
    if 5.0 <= beta <= 112.5 and 185.0 <= c_t <= 292.5:
        return "crossing_starboard"
    if 247.5 <= beta <= 355.0 and 67.5 <= c_t <= 175.0:
        return "crossing_port"
    if 112.5 <= alpha <= 247.5 and (c_t >= 292.5 or c_t <= 67.5) and own[2] * math.cos(target[1] - own[1]) > target[2]:
        return "overtaking"
    return "none"


def path_length(spec: VesselSpec) -> float:
    return float(np.linalg.norm(np.diff(spec.waypoints_m, axis=0), axis=1).sum())


# ---------------------------------------------------------------- description validation
GENERATOR = EncounterGenerator()
CONFIG = GeneratorConfig()


def check_common(scenario: Scenario) -> None:
    ego = scenario.vessels[0]
    assert ego.name == "ego" and ego.role == "controlled" and scenario.controlled_indices == (0,)
    assert all(v.role == "scripted" for v in scenario.vessels[1:])
    assert np.linalg.norm(ego.start_m) <= CONFIG.start_jitter_m + 1e-9
    assert CONFIG.own_speed_range_m_s[0] <= ego.speed_m_s <= CONFIG.own_speed_range_m_s[1]
    assert 2 <= len(ego.waypoints_m) <= 3
    assert scenario.duration_s >= CONFIG.duration_margin * path_length(ego) / ego.speed_m_s - 1e-6
    starts = np.array([v.start_m for v in scenario.vessels])
    gaps = np.linalg.norm(starts[:, None] - starts[None], axis=2)[np.triu_indices(len(starts), 1)]
    assert gaps.min() >= CONFIG.min_start_separation_m


def check_conflict(ego: VesselSpec, target: VesselSpec, max_dcpa_m: float) -> float:
    """Straight-line CPA in range and both paths running beyond it; returns TCPA."""
    tcpa, dcpa = cpa(motion(ego), motion(target))
    assert CONFIG.time_to_conflict_range_s[0] - 1e-6 <= tcpa <= CONFIG.time_to_conflict_range_s[1] + 1e-6
    assert dcpa <= max_dcpa_m + 1e-6
    first_leg = float(np.linalg.norm(ego.waypoints_m[1] - ego.waypoints_m[0]))
    assert first_leg >= ego.speed_m_s * tcpa + 0.5 * CONFIG.path_beyond_conflict_range_m[0] - 1e-6
    assert path_length(target) >= target.speed_m_s * tcpa + CONFIG.path_beyond_conflict_range_m[0] - 1e-6
    return tcpa


@pytest.mark.parametrize("kind", ["head_on", "crossing_starboard", "crossing_port", "overtaking"])
def test_pair_encounters_are_classified_as_their_kind(kind: str) -> None:
    for seed in SEEDS:
        scenario = GENERATOR.sample(np.random.default_rng(seed), kind)
        assert scenario.name == kind and len(scenario.vessels) == 2
        check_common(scenario)
        ego, target = scenario.vessels
        check_conflict(ego, target, CONFIG.dcpa_offset_range_m[1])
        assert situation(motion(ego), motion(target)) == kind
        assert target.colregs_compliant and target.manoeuvres == ()


def test_multi_mixes_kinds_and_counts() -> None:
    counts, kinds = set(), set()
    for seed in range(40):
        scenario = GENERATOR.sample(np.random.default_rng(seed), "multi")
        check_common(scenario)
        counts.add(len(scenario.vessels))
        ego = scenario.vessels[0]
        for target in scenario.vessels[1:]:
            check_conflict(ego, target, CONFIG.dcpa_offset_range_m[1])
            kinds.add(situation(motion(ego), motion(target)))
        for i, a in enumerate(scenario.vessels[1:], start=1):
            for b in scenario.vessels[i + 1 :]:
                tcpa, dcpa = cpa(motion(a), motion(b))
                assert not (0.0 <= tcpa <= 2 * CONFIG.time_to_conflict_range_s[1] and dcpa < CONFIG.min_target_target_dcpa_m)
    assert counts == {2, 3, 4, 5}
    assert kinds == {"head_on", "crossing_starboard", "crossing_port", "overtaking"}


def test_fixed_vessel_count() -> None:
    scenario = GENERATOR.sample(np.random.default_rng(1), "multi", n_vessels=4)
    assert len(scenario.vessels) == 4
    scenario = GENERATOR.sample(np.random.default_rng(1), "head_on", n_vessels=3)
    assert [v.name for v in scenario.vessels] == ["ego", "target_1", "target_2"]
    assert situation(motion(scenario.vessels[0]), motion(scenario.vessels[1])) == "head_on"
    scenario = GENERATOR.sample(np.random.default_rng(1), "ignores_colregs", n_vessels=3)
    assert [v.colregs_compliant for v in scenario.vessels[1:]] == [False, True]
    for bad in (1, 2.5, True):
        with pytest.raises(ValueError, match="n_vessels"):
            GENERATOR.sample(np.random.default_rng(1), "multi", n_vessels=bad)  # type: ignore[arg-type]


def test_ignores_colregs_target_is_the_give_way_vessel() -> None:
    roles = set()
    for seed in range(40):
        scenario = GENERATOR.sample(np.random.default_rng(seed), "ignores_colregs")
        assert scenario.name == "adverse/ignores_colregs"
        check_common(scenario)
        ego, target = scenario.vessels
        assert not target.colregs_compliant
        check_conflict(ego, target, CONFIG.dcpa_offset_range_m[1])
        # Give-way target: it crosses from the ego's port side, or it overtakes the ego.
        if situation(motion(ego), motion(target)) == "crossing_port":
            roles.add("crossing")
        else:
            assert situation(motion(target), motion(ego)) == "overtaking"
            roles.add("overtaking")
    assert roles == {"crossing", "overtaking"}


def test_sudden_course_change_turns_onto_a_collision_course() -> None:
    for seed in SEEDS:
        scenario = GENERATOR.sample(np.random.default_rng(seed), "adverse/sudden_course_change")
        assert scenario.name == "adverse/sudden_course_change"
        check_common(scenario)
        ego, target = scenario.vessels
        tcpa = check_conflict(ego, target, CONFIG.sudden_initial_dcpa_range_m[1])
        assert cpa(motion(ego), motion(target))[1] >= CONFIG.sudden_initial_dcpa_range_m[0] - 1e-6  # looks clear
        (turn,) = target.manoeuvres
        lead = tcpa - turn.time_s
        assert CONFIG.sudden_lead_time_range_s[0] - 1e-6 <= lead <= CONFIG.sudden_lead_time_range_s[1] + 1e-6
        low, high = np.deg2rad(CONFIG.sudden_turn_limits_deg)
        assert low <= abs(turn.heading_change_rad) <= high and turn.speed_m_s is None
        # State at the turn on the straight lines, then the new course: collision course ahead.
        ego_start, ego_course, ego_speed = motion(ego)
        tgt_start, tgt_course, tgt_speed = motion(target)
        ego_now = ego_start + ego_speed * turn.time_s * np.array([math.cos(ego_course), math.sin(ego_course)])
        tgt_now = tgt_start + tgt_speed * turn.time_s * np.array([math.cos(tgt_course), math.sin(tgt_course)])
        new_tcpa, new_dcpa = cpa((ego_now, ego_course, ego_speed), (tgt_now, tgt_course + turn.heading_change_rad, tgt_speed))
        assert new_tcpa > 0.0 and new_dcpa < 1.0


def test_slow_vessel_on_the_ego_path_ahead() -> None:
    for seed in SEEDS:
        scenario = GENERATOR.sample(np.random.default_rng(seed), "slow_vessel_on_path")
        check_common(scenario)
        ego, slow = scenario.vessels
        assert CONFIG.slow_vessel_speed_range_m_s[0] <= slow.speed_m_s <= CONFIG.slow_vessel_speed_range_m_s[1]
        start, course, _ = motion(ego)
        assert motion(slow)[1] == pytest.approx(course)
        offset = slow.start_m - start
        along = offset @ np.array([math.cos(course), math.sin(course)])
        across = offset @ np.array([-math.sin(course), math.cos(course)])
        assert along > 0.0 and abs(across) <= CONFIG.dcpa_offset_range_m[1] + 1e-6
        assert situation(motion(ego), motion(slow)) == "overtaking"
        check_conflict(ego, slow, CONFIG.dcpa_offset_range_m[1])


@pytest.mark.parametrize("kind", [*ENCOUNTER_KINDS, *ADVERSE_KINDS, None])
def test_same_seed_same_scenario(kind: str | None) -> None:
    for seed in range(5):
        a = GENERATOR.sample(np.random.default_rng(seed), kind)
        b = GENERATOR.sample(np.random.default_rng(seed), kind)
        assert a == b
        assert a.description == b.description
    assert GENERATOR.sample(np.random.default_rng(1), kind) != GENERATOR.sample(np.random.default_rng(2), kind)


def test_kind_none_follows_adverse_probability() -> None:
    rng = np.random.default_rng(0)
    never = EncounterGenerator(GeneratorConfig(adverse_probability=0.0))
    always = EncounterGenerator(GeneratorConfig(adverse_probability=1.0))
    assert {never.sample(rng).name for _ in range(60)} == set(ENCOUNTER_KINDS)
    assert {always.sample(rng).name for _ in range(30)} == {f"adverse/{k}" for k in ADVERSE_KINDS}


def test_unknown_kind_lists_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown encounter kind 'reversing'; valid kinds: head_on, .*slow_vessel_on_path"):
        GENERATOR.sample(np.random.default_rng(0), "reversing")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"own_speed_range_m_s": (8.0, 6.0)}, "own_speed_range_m_s"),
        ({"head_on_intersection_deg": (170.0, 180.0)}, "head_on_intersection_deg"),
        ({"multi_vessel_count_range": (1, 3)}, "multi_vessel_count_range"),
        ({"adverse_probability": 1.5}, "adverse_probability"),
        ({"sudden_lead_time_range_s": (60.0, 400.0)}, "sudden_lead_time_range_s"),
        ({"slow_vessel_speed_range_m_s": (1.0, 6.0)}, "slow_vessel_speed_range_m_s"),
        ({"max_attempts": 0}, "max_attempts"),
    ],
)
def test_generator_config_validation(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        GeneratorConfig(**kwargs)  # type: ignore[arg-type]


def _scenario_key(scenario: Scenario) -> tuple[object, ...]:
    vessels = [(v.name, v.waypoints_m.tobytes(), v.speed_m_s, v.colregs_compliant, v.manoeuvres) for v in scenario.vessels]
    return scenario.name, scenario.duration_s, scenario.description, vessels


@pytest.mark.parametrize("kind", [*ENCOUNTER_KINDS, *ADVERSE_KINDS])
def test_the_float_screen_changes_no_scenario(kind: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The screen only skips building targets that the exact check rejects: the same draws, the same scenarios."""
    generator = EncounterGenerator()
    rngs = [np.random.default_rng(seed) for seed in range(12)]
    screened = [(_scenario_key(generator.sample(rng, kind, n_vessels=6)), rng.random()) for rng in rngs]
    monkeypatch.setattr(EncounterGenerator, "_surely_incompatible", lambda *args: False)
    rngs = [np.random.default_rng(seed) for seed in range(12)]
    exact = [(_scenario_key(generator.sample(rng, kind, n_vessels=6)), rng.random()) for rng in rngs]
    assert screened == exact


@pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")
@pytest.mark.parametrize("kind", [*ENCOUNTER_KINDS, *ADVERSE_KINDS, None])
def test_the_compiled_screen_gives_the_same_scenarios_and_draws(kind: str | None, monkeypatch: pytest.MonkeyPatch) -> None:
    """``compiled=True`` draws and screens the candidates in the kernel: every scenario and the generator state after
    it are those of the Python path (kind None: the mix of kinds and vessel counts an env draws)."""
    calls = []
    kernel_function = generator_module.screen_targets
    monkeypatch.setattr(generator_module, "screen_targets", lambda *args: calls.append(1) or kernel_function(*args))
    python, kernel = EncounterGenerator(), EncounterGenerator(compiled=True)
    for seed in range(20):
        n_vessels = None if kind is None else 2 + seed % 5
        python_rng, kernel_rng = np.random.default_rng(seed), np.random.default_rng(seed)
        expected = python.sample(python_rng, kind, n_vessels)
        assert _scenario_key(kernel.sample(kernel_rng, kind, n_vessels)) == _scenario_key(expected), (kind, seed)
        assert kernel_rng.bit_generator.state == python_rng.bit_generator.state
    assert len(calls) >= 20  # the kernel drew the candidates


def test_the_compiled_screen_needs_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled, "AVAILABLE", False)
    with pytest.raises(ValueError, match=r"EncounterGenerator\(compiled=True\) needs numba"):
        EncounterGenerator(compiled=True)


def test_the_float_screen_rejects_only_what_the_exact_check_rejects() -> None:
    """Against placed vessels of generated scenes, every candidate the screen drops fails the exact check."""
    generator = EncounterGenerator()
    rng, scene_rng = np.random.default_rng(7), np.random.default_rng(8)
    screened_out = 0
    for _ in range(40):
        ego, *placed = (_Track(v.name, *motion(v)) for v in generator.sample(scene_rng, "multi", n_vessels=4).vessels)
        for _ in range(50):
            pair_kind = _PAIR_KINDS[int(rng.integers(len(_PAIR_KINDS)))]
            time_s, placement = generator._placement(ego, pair_kind, False, rng.random(_draw_count(pair_kind)).tolist())
            if generator._surely_incompatible(ego, placed, time_s, *placement):
                screened_out += 1
                target = generator._place_target(ego, pair_kind, time_s, *placement)
                with pytest.raises(_Rejected):
                    generator._check_compatible(target, ego, placed)
    assert screened_out > 500  # most candidates are screened out, as in sampling
