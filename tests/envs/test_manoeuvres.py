"""Classic manoeuvres declared by the envs: the dataclass's validation, the declarations and what they do."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import eadrl  # noqa: F401  (registers the ids)
from eadrl.envs import ENV_IDS
from eadrl.envs.common.features import ClassicManoeuvres
from eadrl.envs.common.vec_env import SharedPolicyVecEnv
from eadrl.envs.maritime.envs import SeaEncounterEnv, SeaParallelEnv
from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.scenario import Scenario, VesselSpec
from eadrl.envs.road import ROAD_ENV_IDS
from eadrl.envs.road.config import META_ACTIONS

TWO = ("a", "b")


def lone(speed_m_s: float = 7.0) -> Scenario:
    """One vessel in open water on a 20 km path due north."""
    return Scenario("lone", (VesselSpec("own", np.array([(0.0, 0.0), (20000.0, 0.0)]), speed_m_s),), duration_s=4000.0)


def run_manoeuvre(env: SeaEncounterEnv, name: str, steps: int, speed_m_s: float = 7.0) -> None:
    """Reset ``env`` on :func:`lone` (seed 0) and hold manoeuvre ``name`` for ``steps`` decisions."""
    manoeuvres = env.classic_manoeuvres
    assert manoeuvres is not None
    action = manoeuvres.actions[manoeuvres.names.index(name)]
    env.reset(seed=0, options={"scenario": lone(speed_m_s)})
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)


# ---------------------------------------------------------------------- the dataclass


@pytest.mark.parametrize(
    ("names", "actions", "descriptions", "message"),
    [
        (("a",), [[0.0]], (), "need at least 2, got 1"),
        (("a", ""), [[0.0], [1.0]], (), "names must be non-empty strings"),
        (("a", "a", "b"), [[0.0], [1.0], [0.5]], (), r"duplicate names \['a'\]"),
        (TWO, [0.0, 1.0], (), r"2-D array \(M, A\) with A >= 1, got shape \(2,\)"),
        (TWO, np.zeros((2, 0)), (), r"got shape \(2, 0\)"),
        (TWO, [[0.0], [1.0], [0.5]], (), "2 names but 3 action rows"),
        (TWO, [[0.0], [np.nan]], (), r"non-finite action of \['b'\]"),
        (TWO, [["x"], ["y"]], (), "must be a 2-D float array"),
        (TWO, [[0.0], [1.0]], ("only one",), r"2 names but 1 descriptions \(none or one each\)"),
    ],
)
def test_bad_manoeuvres_are_rejected(
    names: tuple[str, ...], actions: object, descriptions: tuple[str, ...], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        ClassicManoeuvres(names, actions, descriptions)  # type: ignore[arg-type]


def test_actions_are_a_read_only_float32_copy() -> None:
    source = np.array([[0.0, 0.5], [-1.0, 1.0]])
    manoeuvres = ClassicManoeuvres(["keep", "turn"], source)  # type: ignore[arg-type]
    source[0, 0] = 9.0
    assert manoeuvres.actions.dtype == np.float32 and manoeuvres.actions[0, 0] == 0.0
    assert manoeuvres.names == ("keep", "turn") and len(manoeuvres) == 2
    with pytest.raises(ValueError, match="read-only"):
        manoeuvres.actions[0, 0] = 1.0


def test_check_names_the_manoeuvre_and_the_bound() -> None:
    box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    ClassicManoeuvres(TWO, np.array([[0.0, -1.0], [1.0, 1.0]])).check(box)  # the bounds themselves are inside
    with pytest.raises(ValueError, match=r"actions have 3 entries, the action space has shape \(2,\)"):
        ClassicManoeuvres(TWO, np.zeros((2, 3))).check(box)
    with pytest.raises(ValueError, match=r"classic manoeuvre 'b': entry 1 = 1\.5 is above the high bound 1"):
        ClassicManoeuvres(TWO, np.array([[0.0, 0.0], [0.0, 1.5]])).check(box)
    with pytest.raises(ValueError, match="classic manoeuvre 'a': entry 0 = -2 is below the low bound -1"):
        ClassicManoeuvres(TWO, np.array([[-2.0, 0.0], [0.0, 0.0]])).check(box)
    discrete = spaces.Discrete(5)
    ClassicManoeuvres(TWO, np.array([[0.0], [4.0]])).check(discrete)
    with pytest.raises(ValueError, match="classic manoeuvre 'b': entry 0 = 5 is above the high bound 4"):
        ClassicManoeuvres(TWO, np.array([[0.0], [5.0]])).check(discrete)
    with pytest.raises(ValueError, match=r"classic manoeuvre 'b': 1\.5 is not an index of Discrete"):
        ClassicManoeuvres(TWO, np.array([[0.0], [1.5]])).check(discrete)
    with pytest.raises(ValueError, match="need a Box or Discrete action space"):
        ClassicManoeuvres(TWO, np.array([[0.0], [1.0]])).check(spaces.MultiBinary(1))  # type: ignore[arg-type]


# ---------------------------------------------------------------------- the declarations


def test_every_declared_set_lies_in_its_env_action_space() -> None:
    declared = set()
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        try:
            manoeuvres = env.unwrapped.classic_manoeuvres
            if manoeuvres is not None:
                manoeuvres.check(env.action_space)
                declared.add(env_id)
        finally:
            env.close()
    # the centralised multi-vessel envs and the continuous road envs declare none
    assert declared == {"eadrl/SeaEncounter-v0", "eadrl/SeaImazu-v0", "eadrl/SeaAISReplay-v0", "eadrl/RoadHighwayMeta-v0"}


@pytest.mark.parametrize("action_mode", ["lane", "meta"])
def test_every_road_env_declares_the_same_set_in_the_lane_and_meta_modes(action_mode: str) -> None:
    for env_id in ROAD_ENV_IDS:
        env = gym.make(env_id, config={"action_mode": action_mode})
        try:
            manoeuvres = env.unwrapped.classic_manoeuvres
            assert manoeuvres.names == ("keep_lane", "change_left", "change_right", "speed_up", "brake")
            manoeuvres.check(env.action_space)
            if action_mode == "meta":  # the env's meta action indices
                assert [META_ACTIONS[int(k)] for k in manoeuvres.actions[:, 0]] == list(META_ACTIONS)
        finally:
            env.close()


def test_parallel_sea_env_declares_one_agents_manoeuvres() -> None:
    parallel = SeaParallelEnv()
    manoeuvres = parallel.classic_manoeuvres
    assert manoeuvres is not None
    manoeuvres.check(parallel.action_space(parallel.possible_agents[0]))
    vec_env = SharedPolicyVecEnv(parallel)
    assert vec_env.get_attr("classic_manoeuvres", indices=[0])[0] is manoeuvres
    assert gym.make("eadrl/SeaMultiVessel-v0").unwrapped.classic_manoeuvres is None  # a joint action of 5 vessels


def test_sea_declaration_follows_the_action_map() -> None:
    manoeuvres = SeaEncounterEnv().classic_manoeuvres
    assert manoeuvres.names == (
        "hold_course", "starboard_10", "starboard_20", "starboard_35", "port_20", "slow_down", "stop",
    )  # fmt: skip
    # the cubic map at 60 deg: a[0] = cbrt(offset / 60 deg)
    np.testing.assert_allclose(
        manoeuvres.actions[:, 0], np.cbrt([0.0, 10 / 60, 20 / 60, 35 / 60, -20 / 60, 0.0, 0.0]), atol=1e-6
    )
    np.testing.assert_array_equal(manoeuvres.actions[:, 1], [0.0, 0.0, 0.0, 0.0, 0.0, -0.5, -1.0])
    narrow = SeaEncounterEnv(config={"max_heading_offset_deg": 30.0, "heading_action_map": "linear"}).classic_manoeuvres
    np.testing.assert_allclose(narrow.actions[1:5, 0], [1 / 3, 2 / 3, 1.0, -2 / 3], atol=1e-6)
    assert narrow.descriptions[3].startswith(
        "30 deg to starboard of the LOS course (35 deg clipped to max_heading_offset_deg)"
    )
    assert "clipped" not in narrow.descriptions[2]


# ---------------------------------------------------------------------- what they do at sea


def test_sea_turns_go_to_their_side_of_the_los_course_by_their_angle() -> None:
    env = SeaEncounterEnv()
    early_deg, settled_deg = {}, {}
    for name in ("hold_course", "starboard_10", "starboard_20", "starboard_35", "port_20"):
        run_manoeuvre(env, name, 6)  # 30 s: heading off the path (due north), turning
        early_deg[name] = np.rad2deg(wrap_angle_rad(env.task.dynamics.state[0, 2]))
        run_manoeuvre(env, name, 60)  # 300 s: settled on the LOS course plus the offset (positive = starboard)
        settled_deg[name] = np.rad2deg(wrap_angle_rad(env.task.dynamics.state[0, 2] - env.task.errors.los_heading_rad[0]))
    assert 0.0 == pytest.approx(early_deg["hold_course"], abs=1e-6)
    assert 0.0 < early_deg["starboard_10"] < early_deg["starboard_20"] < early_deg["starboard_35"]
    assert early_deg["port_20"] == pytest.approx(-early_deg["starboard_20"], abs=0.1)
    for name, offset_deg in {"hold_course": 0.0, "starboard_10": 10.0, "starboard_20": 20.0, "starboard_35": 35.0}.items():
        assert settled_deg[name] == pytest.approx(offset_deg, abs=1.0)
    assert settled_deg["port_20"] == pytest.approx(-20.0, abs=1.0)


def test_sea_slow_down_and_stop() -> None:
    # defaults: the speed reference drops by 1.25 and 2.5 m/s from the 7 m/s cruise speed
    env = SeaEncounterEnv()
    speeds = {}
    for name in ("hold_course", "slow_down", "stop"):
        run_manoeuvre(env, name, 60)
        speeds[name] = float(env.task.dynamics.speed_m_s[0])
    assert speeds["hold_course"] == pytest.approx(7.0, abs=0.05)
    assert speeds["slow_down"] == pytest.approx(7.0 - 1.25, abs=0.05)
    assert speeds["stop"] == pytest.approx(7.0 - 2.5, abs=0.05)
    # a speed range as large as the cruise speed: slow down halves it, stop brings the vessel to rest
    env = SeaEncounterEnv(config={"max_speed_change_m_s": 6.0, "min_speed_m_s": 0.0})
    run_manoeuvre(env, "slow_down", 60, speed_m_s=6.0)
    assert env.task.dynamics.speed_m_s[0] == pytest.approx(3.0, abs=0.05)
    run_manoeuvre(env, "stop", 100, speed_m_s=6.0)
    assert env.task.dynamics.speed_m_s[0] < 0.1


# ---------------------------------------------------------------------- what they do on the road


def test_road_lane_manoeuvres_keep_change_brake_and_speed_up() -> None:
    env = gym.make("eadrl/RoadHighway-v0", config={"action_mode": "lane", "traffic_scale": 0.0})
    try:
        task = env.unwrapped.task
        manoeuvres = env.unwrapped.classic_manoeuvres
        action = dict(zip(manoeuvres.names, manoeuvres.actions, strict=True))
        env.reset(seed=0)
        start = task.lane_index  # SUMO's lane 0 is the rightmost of the three
        for _ in range(30):  # 3 s
            _, _, _, _, info = env.step(action["keep_lane"])
        assert task.lane_index == start and abs(info["trace"]["lateral_offset_m"]) < 0.05
        first, then = ("change_left", "change_right") if start < 2 else ("change_right", "change_left")
        for name in (first, then):
            lane = task.lane_index
            for _ in range(60):  # until over the lane line (about 2 s), then centre in the new lane
                if task.lane_index != lane:
                    break
                env.step(action[name])
            for _ in range(40):
                _, _, _, _, info = env.step(action["keep_lane"])
            assert task.lane_index == lane + (1 if name == "change_left" else -1)
            assert abs(info["trace"]["lateral_offset_m"]) < 0.2
        speed = task.speed_m_s
        for _ in range(10):  # 1 s at 0.5 of 8 m/s^2
            env.step(action["brake"])
        assert task.speed_m_s == pytest.approx(speed - 4.0, abs=0.1)
        speed = task.speed_m_s
        for _ in range(10):  # 1 s at 0.5 of 3 m/s^2
            env.step(action["speed_up"])
        assert task.speed_m_s == pytest.approx(speed + 1.5, abs=0.1)
        assert task.lane_index == start
    finally:
        env.close()
