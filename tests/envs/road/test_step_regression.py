"""The road envs step for step against a recording of the code before the step was sped up (issue 13).

Every case runs a few hundred steps of a road env with a fixed action sequence (resets as episodes end included)
and turns each reset's and step's output (observation, reward, flags, the info dict with its reward terms, trace
row and episode metrics: crash type, TTCs, gaps, ...) into one canonical JSON line, exact to the bit and the type
(:func:`~tests.step_recording.canonical`). The recording keeps a 64-bit digest of every line;
the lines must hash alike.

The recording, ``tests/fixtures/road_step_regression.json.gz``, was made with the code of commit 78a421e (before
the road part of issue 13). Regenerate it only for an intended change of the envs' results::

    python -m tests.envs.road.test_step_regression --record

SUMO is deterministic per seed (the same lines in repeated runs and processes), but bit-exact floats depend on the
machine (numpy's SIMD kernels, glibc's FMA variants of sin / cos / atan, the SUMO build): the fixture keeps one
recording per platform signature, libsumo's version included, and the test is skipped on a machine with none
(record there, at a commit whose results are trusted, to check a change on it; ``--record`` replaces only this
machine's recording). To see *what* differs, print the lines of a case (``--print CASE``)
here and in a worktree of the recorded commit and diff the two.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import eadrl  # noqa: F401  (registers the ids)
from tests.step_recording import assert_lines_match, command_line, line, platform_signature, read_recording

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "road_step_regression.json.gz"
#: the training studies' road settings (hyperparams/env_configs/road_lane.yaml)
LANE_MODE = {"action_mode": "lane", "decision_interval_s": 0.2}


def signature() -> dict[str, Any]:
    """The sea's platform signature plus the SUMO build."""
    return {**platform_signature(), "libsumo": importlib.metadata.version("libsumo")}


def _rollout(env_id: str, config: dict[str, Any], seed: int, steps: int, action: Callable[[], Any]) -> Iterator[str]:
    """Lines of a reset and ``steps`` steps of ``env_id`` (reset again when an episode ends)."""
    env = gym.make(env_id, config=config)
    try:
        yield line(env.reset(seed=seed))
        for _ in range(steps):
            out = env.step(action())
            yield line(out)
            if out[2] or out[3]:
                yield line(env.reset())
    finally:
        env.close()


def _uniform(seed: int, low: tuple[float, ...], high: tuple[float, ...]) -> Callable[[], Any]:
    rng = np.random.default_rng(seed)
    return lambda: rng.uniform(low, high).astype(np.float32)


def _cases() -> dict[str, Callable[[], Iterator[str]]]:
    def highway_zero() -> Iterator[str]:  # straight on at constant speed: rear-end crashes into slower leaders
        yield from _rollout("eadrl/RoadHighway-v0", {}, 0, 1100, lambda: np.zeros(2, dtype=np.float32))

    def highway_random() -> Iterator[str]:  # random steering: off-road and side contacts, many resets
        yield from _rollout("eadrl/RoadHighway-v0", {}, 1, 300, _uniform(10, (-0.5, -0.3), (1.0, 0.3)))

    def adverse_lane() -> Iterator[str]:  # the studies' task: adverse scenarios on the test road, lane mode
        yield from _rollout("eadrl/RoadAdverse-v0", LANE_MODE, 2, 900, _uniform(11, (-0.6, -1.0), (1.0, 1.0)))

    def adverse_lane_throttle() -> Iterator[str]:  # fast driving through the bends and signals of the test road
        yield from _rollout("eadrl/RoadAdverse-v0", LANE_MODE, 3, 800, _uniform(12, (0.2, -0.4), (1.0, 0.4)))

    def intersection_left_lane() -> Iterator[str]:  # left turns at the signalised crossing, lane mode
        config = {**LANE_MODE, "route": "left"}
        yield from _rollout("eadrl/RoadIntersection-v0", config, 4, 800, _uniform(13, (-0.2, -0.6), (1.0, 0.6)))

    def intersection_straight() -> Iterator[str]:  # straight over the signalised crossing, continuous, no steering
        yield from _rollout("eadrl/RoadIntersection-v0", {}, 8, 800, lambda: np.array([0.4, 0.0], dtype=np.float32))

    def priority_lane() -> Iterator[str]:  # the unsignalised crossing, lane mode
        yield from _rollout("eadrl/RoadPriorityIntersection-v0", LANE_MODE, 5, 600, _uniform(14, (-0.3, -1.0), (1.0, 1.0)))

    def highway_meta() -> Iterator[str]:  # meta actions at 1 Hz: ten SUMO steps per decision
        rng = np.random.default_rng(15)
        yield from _rollout("eadrl/RoadHighwayMeta-v0", {}, 6, 120, lambda: int(rng.integers(5)))

    def sumo_driver_test_road() -> Iterator[str]:  # SUMO's drivers drive the ego through the whole test road
        yield from _rollout("eadrl/RoadTestRoad-v0", {"ego_driver": "sumo"}, 7, 2500, lambda: np.zeros(2, dtype=np.float32))

    return {name: case for name, case in locals().items() if callable(case)}


CASES = _cases()


@pytest.fixture(scope="module")
def recording() -> dict[str, list[str]]:
    """Per case, the digests of its lines (the test is skipped on a machine whose signature has no recording)."""
    return read_recording(FIXTURE, signature())


@pytest.mark.parametrize("case", sorted(CASES))
def test_steps_match_the_recording(case: str, recording: dict[str, list[str]]) -> None:
    assert_lines_match(case, CASES[case](), recording[case])


def test_the_recording_covers_every_case(recording: dict[str, list[str]]) -> None:
    assert sorted(recording) == sorted(CASES)


if __name__ == "__main__":
    command_line(CASES, FIXTURE, signature())
