"""API checks over every env: PettingZoo's ``parallel_api_test`` on every parallel env, gymnasium's and SB3's
``check_env`` on every registered id (here: that each id is in one of the parametrised checks), and
``render_mode="rgb_array"`` frames that gymnasium's ``RecordVideo`` can take on every id (RecordVideo itself on a
sea and a road id; where moviepy, which it encodes with, is missing, through a stub that keeps the frames).

``check_env`` itself runs in ``tests/envs/maritime/test_envs.py`` (the sea and AIS ids, render modes included) and
``tests/envs/road/test_envs.py`` (the road ids; ``skip_render_check``, because it would make a second env of the id
with each render mode, ``human`` opening sumo-gui). The road envs' rgb_array frames are checked here instead.
"""

from __future__ import annotations

import sys
import types
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.passive_env_checker import env_render_passive_checker
from gymnasium.wrappers import RenderCollection

import eadrl.ais.envs
import eadrl.envs.maritime.envs
from eadrl.envs import ENV_IDS
from eadrl.envs.common.parallel import ParallelNavigationEnv
from eadrl.envs.road import ROAD_ENV_IDS
from tests.envs.maritime.test_envs import SEA_IDS

REGISTERED_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("eadrl/"))
#: the modules that define the package's parallel envs (a new one there is found by subclass)
PARALLEL_MODULES = (eadrl.envs.maritime.envs, eadrl.ais.envs)
#: small settings where an env takes them: the checks stay fast
PARALLEL_CONFIGS: dict[str, dict[str, object]] = {"SeaParallelEnv": {"n_vessels": 3}}


def parallel_envs() -> list[type[ParallelNavigationEnv]]:
    """Every concrete parallel env class of :data:`PARALLEL_MODULES`."""
    found: list[type[ParallelNavigationEnv]] = []
    pending = list(ParallelNavigationEnv.__subclasses__())
    while pending:
        cls = pending.pop()
        pending.extend(cls.__subclasses__())
        if any(cls.__module__ == module.__name__ for module in PARALLEL_MODULES):
            found.append(cls)
    return sorted(found, key=lambda cls: cls.__name__)


def test_every_registered_id_is_api_checked() -> None:
    # The two parametrised check_env tests cover SEA_IDS and ROAD_ENV_IDS: an id registered outside them would be missed.
    assert REGISTERED_IDS == sorted(ENV_IDS)
    assert set(REGISTERED_IDS) == set(SEA_IDS) | set(ROAD_ENV_IDS)


def test_the_parallel_envs_are_found() -> None:
    assert [cls.__name__ for cls in parallel_envs()] == ["AISParallelEnv", "SeaParallelEnv"]


@pytest.mark.parametrize("env_class", parallel_envs(), ids=lambda cls: cls.__name__)
def test_pettingzoo_parallel_api_test(env_class: type[ParallelNavigationEnv]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # importing pettingzoo.test loads deprecated modules
        from pettingzoo.test import parallel_api_test
    env = env_class(config=PARALLEL_CONFIGS.get(env_class.__name__))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # parallel_api_test reports API problems as warnings
        parallel_api_test(env, num_cycles=30)
    env.close()


def _still_action(env: gym.Env) -> object:
    """An action that keeps the vehicle on its way: zero for a Box (policy action 0), "keep" for meta actions."""
    space = env.action_space
    return 0 if isinstance(space, gym.spaces.Discrete) else np.zeros(space.shape or (), dtype=np.float32)


@pytest.fixture
def rgb_env(request: pytest.FixtureRequest) -> Iterator[gym.Env]:
    """``gym.make(id, render_mode="rgb_array")``, closed after the test (one libsumo simulation per process)."""
    env = gym.make(request.param, render_mode="rgb_array")
    yield env
    env.close()


@pytest.mark.parametrize("rgb_env", REGISTERED_IDS, indirect=True)
def test_rgb_array_frames_for_record_video(rgb_env: gym.Env) -> None:
    # RecordVideo renders after the reset and after every step; RenderCollection does the same and keeps the frames.
    assert "rgb_array" in rgb_env.metadata["render_modes"] and rgb_env.metadata["render_fps"] > 0
    env = RenderCollection(rgb_env)
    env.reset(seed=0)
    env_render_passive_checker(rgb_env)
    env.step(_still_action(env))
    frames = env.render()
    assert isinstance(frames, list) and len(frames) == 2  # the reset's and the step's
    for frame in frames:
        assert isinstance(frame, np.ndarray)
        assert frame.shape == (640, 640, 3) and frame.dtype == np.uint8
    assert np.asarray(frames[0]).std() > 0  # something drawn


class _StubClip:
    """moviepy's ``ImageSequenceClip`` where moviepy is not installed: keeps what RecordVideo gives it."""

    made: ClassVar[list[_StubClip]] = []

    def __init__(self, frames: list[np.ndarray], fps: float) -> None:
        self.frames, self.fps = list(frames), fps
        _StubClip.made.append(self)

    def write_videofile(self, path: str, logger: object = None) -> None:
        Path(path).write_bytes(b"stub video")


@pytest.fixture
def moviepy_or_stub(monkeypatch: pytest.MonkeyPatch) -> type[_StubClip] | None:
    """None where moviepy is installed; else a stub moviepy in ``sys.modules`` and its clip class."""
    try:
        import moviepy  # noqa: F401

        return None
    except ImportError:
        pass
    _StubClip.made = []
    names = ("moviepy", "moviepy.video", "moviepy.video.io", "moviepy.video.io.ImageSequenceClip")
    for name in names:
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    sys.modules[names[-1]].ImageSequenceClip = _StubClip  # type: ignore[attr-defined]
    return _StubClip


@pytest.mark.parametrize("rgb_env", ["eadrl/SeaEncounter-v0", "eadrl/RoadHighway-v0"], indirect=True)
def test_record_video_records_an_episode(rgb_env: gym.Env, moviepy_or_stub: type[_StubClip] | None, tmp_path: Path) -> None:
    from gymnasium.wrappers import RecordVideo

    folder = tmp_path / "videos"  # a new folder: RecordVideo warns of one that exists
    env = RecordVideo(rgb_env, str(folder), episode_trigger=lambda _: True, disable_logger=True)
    env.reset(seed=0)
    env.step(_still_action(env))
    env.close()
    assert [path.name for path in folder.iterdir()] == ["rl-video-episode-0.mp4"]
    if moviepy_or_stub is not None:  # without moviepy: the frames RecordVideo would have encoded
        (clip,) = moviepy_or_stub.made
        assert len(clip.frames) == 2 and clip.fps == rgb_env.metadata["render_fps"]
        assert all(frame.shape == (640, 640, 3) and frame.dtype == np.uint8 for frame in clip.frames)
