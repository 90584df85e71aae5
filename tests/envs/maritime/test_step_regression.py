"""The sea envs step for step against a recording of the code before the step was sped up (issue 13).

Every case runs a few hundred steps of a sea env (resets as episodes end included) and turns each reset's and
step's output (observations, rewards, flags, the info dicts with their trace rows and episode metrics) into one
canonical JSON line: floats by ``repr`` (exact), numpy values and arrays tagged with their type, dtype and shape,
dict keys in their order. The recording keeps a 64-bit digest (SHA-256, first 16 hex digits) of every line; the
lines must hash alike, i.e. the outputs must be equal bit for bit and type for type.

The recording, ``tests/fixtures/sea_step_regression.json.gz``, was made with the code of commit d2b5836 (before
issue 13). Regenerate it only for an intended change of the envs' results::

    python -m tests.envs.maritime.test_step_regression --record

Bit-exact results depend on the machine: numpy picks its SIMD kernels (exp, sin, ...) and OpenBLAS its matrix
kernels by CPU. The fixture keeps one recording per :func:`~tests.step_recording.platform_signature`, and the
test is skipped on a machine with none (record there, at a commit whose results are trusted, to check a change on
it; ``--record`` replaces only this machine's recording).

To see *what* differs, print the lines of a case (``--print CASE``) here and in a worktree of the recorded commit
and diff the two.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from shapely.geometry import Polygon

import eadrl  # noqa: F401  (registers the ids)
from eadrl.envs.maritime.envs import SeaEncounterEnv, SeaParallelEnv
from eadrl.envs.maritime.land import LandMap
from eadrl.envs.maritime.scenario import Manoeuvre, RecordedTrack, Scenario, VesselSpec
from tests.step_recording import assert_lines_match, command_line, line, platform_signature, read_recording

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "sea_step_regression.json.gz"


def _straight(
    name: str, start: tuple[float, float], end: tuple[float, float], speed: float = 7.0, **kwargs: Any
) -> VesselSpec:
    return VesselSpec(name, np.array([start, end], dtype=float), speed, **kwargs)


def _special_scenes() -> list[Scenario]:
    """Land, a scripted manoeuvre, a replayed vessel and a close crossing (collisions, grounding, releases)."""
    island = LandMap([Polygon([(1500.0, -200.0), (1500.0, 200.0), (1800.0, 200.0), (1800.0, -200.0)])])
    times = np.array([100.0, 350.0, 600.0])
    track = RecordedTrack(
        time_s=times,
        position_m=np.array([[2000.0, -1000.0], [2000.0, 250.0], [2000.0, 1500.0]]),
        heading_rad=np.deg2rad([359.0, 1.0, 3.0]),
        speed_m_s=np.array([5.0, 5.0, 5.0]),
    )
    return [
        Scenario("island", (_straight("own", (0.0, -300.0), (4000.0, 100.0)),), duration_s=1500.0, land=island),
        Scenario(
            "turn_and_replay",
            (
                _straight("own", (0.0, 0.0), (8000.0, 0.0)),
                _straight(
                    "target", (0.0, 3000.0), (8000.0, 3000.0), role="scripted", manoeuvres=(Manoeuvre(50.0, -np.pi / 4, 4.0),)
                ),
                VesselSpec("recorded", track.position_m[[0, -1]], 5.0, role="replayed", track=track),
            ),
            duration_s=1000.0,
        ),
        Scenario(
            "crossing",
            (
                _straight("own", (0.0, 0.0), (6000.0, 0.0)),
                _straight("target", (3000.0, 3000.0), (3000.0, -3000.0), role="scripted", colregs_compliant=False),
                _straight("slow", (6000.0, 200.0), (0.0, 200.0), speed=4.0, role="scripted"),
            ),
            duration_s=1200.0,
        ),
    ]


def _traffic_scene(rng: np.random.Generator, n_vessels: int) -> Scenario:
    """The random traffic scene of ``benchmarks/bench_sea.py`` (every vessel controlled)."""
    vessels: list[VesselSpec] = []
    while len(vessels) < n_vessels:
        centre = rng.uniform(-3000.0, 3000.0, 2)
        course = rng.uniform(-np.pi, np.pi)
        direction = np.array([np.cos(course), np.sin(course)])
        start = centre - 4000.0 * direction
        if all(np.hypot(*(start - v.waypoints_m[0])) > 300.0 for v in vessels):
            vessels.append(
                VesselSpec(f"v{len(vessels)}", np.stack((start, centre + 4000.0 * direction)), rng.uniform(5.5, 8.5))
            )
    return Scenario(f"traffic_{n_vessels}", tuple(vessels), duration_s=1800.0)


def _gym_rollout(
    env: gym.Env, seed: int, steps: int, action: Callable[[], Any], options: Callable[[int], dict | None] | None = None
) -> Iterator[str]:
    episode = 0
    yield line(env.reset(seed=seed, options=options(0) if options else None))
    for _ in range(steps):
        out = env.step(action())
        yield line(out)
        if out[2] or out[3]:
            episode += 1
            yield line(env.reset(options=options(episode) if options else None))


def _parallel_rollout(
    env: SeaParallelEnv, seed: int, steps: int, action: Callable[[str], Any], scenes: list[Scenario] | None = None
) -> Iterator[str]:
    episode = 0
    yield line(env.reset(seed=seed, options={"scenario": scenes[0]} if scenes else None))
    for _ in range(steps):
        out = env.step({agent: action(agent) for agent in env.agents})
        yield line(out)
        if not env.agents:
            episode += 1
            yield line(env.reset(options={"scenario": scenes[episode % len(scenes)]} if scenes else None))


def _uniform(rng: np.random.Generator, shape: tuple[int, ...]) -> Callable[..., Any]:
    return lambda *_: rng.uniform(-1.0, 1.0, shape).astype(np.float32)


def _cases() -> dict[str, Callable[[], Iterator[str]]]:
    def encounter_random() -> Iterator[str]:
        env = gym.make("eadrl/SeaEncounter-v0")
        yield from _gym_rollout(env, 0, 400, _uniform(np.random.default_rng(10), (2,)))

    def encounter_zero() -> Iterator[str]:
        env = gym.make("eadrl/SeaEncounter-v0")
        yield from _gym_rollout(env, 3, 400, lambda: np.zeros(2, dtype=np.float32))

    def encounter_drift_adverse() -> Iterator[str]:
        config = {
            "drift": {"current_knots": 1.5, "current_direction_deg": 70.0, "wind_knots": 25.0, "wind_from_deg": 200.0},
            "generator": {"adverse_probability": 0.8},
        }
        env = gym.make("eadrl/SeaEncounter-v0", config=config)
        yield from _gym_rollout(env, 5, 300, _uniform(np.random.default_rng(11), (2,)))

    def encounter_special_scenes() -> Iterator[str]:
        scenes = _special_scenes()
        rng = np.random.default_rng(12)
        perturbation = {"position_m": [[20.0, -30.0]], "heading_rad": [0.1]}
        yield from _gym_rollout(
            SeaEncounterEnv(),
            6,
            500,
            lambda: (rng.uniform(-0.3, 0.3, 2) + np.array([0.0, 0.2])).astype(np.float32),
            lambda k: {"scenario": scenes[k % len(scenes)], **({"start_perturbation": perturbation} if k % 2 else {})},
        )

    def encounter_lone_manoeuvres() -> Iterator[str]:
        # off_path and missed_destination: a lone vessel holding a turn (the generator's targets keep it on duty)
        scenes = [
            Scenario("lone_long", (_straight("own", (0.0, 0.0), (8000.0, 0.0)),), duration_s=2000.0),
            Scenario("lone_short", (_straight("own", (0.0, 0.0), (4000.0, 500.0), speed=6.0),), duration_s=1500.0),
        ]
        env = SeaEncounterEnv(config={"arrival_gate_lengths": 1.0, "off_path_lengths": 3.0})
        episode = [0]
        actions = (np.array([1.0, 0.0]), np.array([0.9, 0.0]), np.array([-0.95, -0.4]), np.array([0.6, 0.5]))

        def options(k: int) -> dict:
            episode[0] = k
            return {"scenario": scenes[k % 2]}

        yield from _gym_rollout(env, 7, 500, lambda: actions[episode[0] % len(actions)], options)

    def imazu() -> Iterator[str]:
        env = gym.make("eadrl/SeaImazu-v0")
        yield from _gym_rollout(env, 1, 300, _uniform(np.random.default_rng(13), (2,)))

    def multi_vessel() -> Iterator[str]:
        env = gym.make("eadrl/SeaMultiVessel-v0")
        yield from _gym_rollout(env, 0, 400, _uniform(np.random.default_rng(14), (10,)))

    def multi_vessel_zero() -> Iterator[str]:
        env = gym.make("eadrl/SeaMultiVessel-v0")
        yield from _gym_rollout(env, 2, 300, lambda: np.zeros(10, dtype=np.float32))

    def parallel_5() -> Iterator[str]:
        yield from _parallel_rollout(SeaParallelEnv(), 1, 400, _uniform(np.random.default_rng(15), (2,)))

    def parallel_traffic_20() -> Iterator[str]:
        rng = np.random.default_rng(0)
        scenes = [_traffic_scene(rng, 20) for _ in range(2)]
        env = SeaParallelEnv(config={"n_vessels": 20})
        yield from _parallel_rollout(env, 0, 250, lambda _: np.zeros(2, dtype=np.float32), scenes)

    def parallel_traffic_8_random() -> Iterator[str]:
        rng = np.random.default_rng(1)
        scenes = [_traffic_scene(rng, 8) for _ in range(2)]
        env = SeaParallelEnv(config={"n_vessels": 8, "heading_action_map": "linear"})
        yield from _parallel_rollout(env, 4, 250, _uniform(np.random.default_rng(16), (2,)), scenes)

    return {name: case for name, case in locals().items() if callable(case)}


CASES = _cases()


@pytest.fixture(scope="module")
def recording() -> dict[str, list[str]]:
    """Per case, the digests of its lines (the test is skipped on a machine whose signature has no recording)."""
    return read_recording(FIXTURE, platform_signature())


@pytest.mark.parametrize("case", sorted(CASES))
def test_steps_match_the_recording(case: str, recording: dict[str, list[str]]) -> None:
    assert_lines_match(case, CASES[case](), recording[case])


def test_the_recording_covers_every_case(recording: dict[str, list[str]]) -> None:
    assert sorted(recording) == sorted(CASES)


if __name__ == "__main__":
    command_line(CASES, FIXTURE, platform_signature())
