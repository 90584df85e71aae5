"""The episode videos (``eadrl.video``): film, frames, GIF, MP4 through ffmpeg, and the roles they show."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageSequence

from eadrl.envs.maritime.colregs import Encounter
from eadrl.envs.maritime.envs import SeaParallelEnv
from eadrl.video import SeaFilm, frame_indices, role_text, sea_frames, vessel_roles, write_sea_video, write_video


def film_of(n_vessels: int, seed: int, steps: int) -> SeaFilm:
    """A film of the first ``steps`` steps of a LOS (zero action) episode of the parallel sea env."""
    env = SeaParallelEnv(config={"n_vessels": n_vessels})
    film = SeaFilm()
    env.reset(seed=seed)
    film(env.task)
    for _ in range(steps):
        env.step({agent: np.zeros(2, dtype=np.float32) for agent in env.agents})
        film(env.task)
        np.testing.assert_array_equal(film.snapshots[-1].encounters, env.task.colregs.latched)
    return film


@pytest.fixture(scope="module")
def short_film() -> SeaFilm:
    return film_of(2, seed=1, steps=12)


def n_frames(image: Image.Image) -> int:
    """The frames of an animated image, as a reader counts them."""
    return sum(1 for _ in ImageSequence.Iterator(image))


def fake_ffmpeg(folder: Path, script: str, monkeypatch: pytest.MonkeyPatch, shebang: str = "#!/bin/sh") -> None:
    """Put an ``ffmpeg`` shell script first on PATH."""
    folder.mkdir()
    binary = folder / "ffmpeg"
    binary.write_text(f"{shebang}\n{script}")
    binary.chmod(binary.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("PATH", f"{folder}{os.pathsep}{os.environ['PATH']}")


def test_frame_indices_take_every_kth_and_the_last() -> None:
    assert frame_indices(13) == list(range(13))
    assert frame_indices(13, 5) == [0, 5, 10, 12]
    assert frame_indices(11, 5) == [0, 5, 10]
    with pytest.raises(ValueError, match="every"):
        frame_indices(3, 0)


def test_short_episode_gives_one_frame_per_step_and_a_gif_of_them(short_film: SeaFilm, tmp_path: Path) -> None:
    assert len(short_film.snapshots) == 13  # the reset and 12 steps
    assert [s.step for s in short_film.snapshots] == list(range(13))
    assert short_film.scene is not None and short_film.scene.vessel_names == ("vessel_0", "vessel_1")
    frames = list(sea_frames(short_film, size_px=240))
    assert len(frames) == 13
    assert all(f.shape == (240, 240, 3) and f.dtype == np.uint8 for f in frames)
    assert not np.array_equal(frames[0], frames[-1])  # the scene moves (and the time stamp changes)
    video = write_sea_video(short_film, tmp_path / "out" / "episode.gif", size_px=240, mp4=False)
    assert (video.gif, video.mp4, video.n_frames, video.width, video.height) == (
        tmp_path / "out" / "episode.gif", None, 13, 240, 240,
    )  # fmt: skip
    with Image.open(video.gif) as gif:
        assert gif.format == "GIF" and n_frames(gif) == 13 and gif.size == (240, 240)
        assert gif.info["duration"] == 100  # 10 frames a second
    thinned = write_sea_video(short_film, tmp_path / "thinned.gif", every=5, size_px=200, mp4=False)
    with Image.open(thinned.gif) as gif:
        assert thinned.n_frames == n_frames(gif) == 4 and gif.size == (200, 200)  # steps 0, 5, 10 and the last, 12
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "thinned.gif"]  # no temporary files left


def test_roles_name_the_duty_the_target_and_the_situation() -> None:
    encounters = np.zeros((3, 3), dtype=np.int64)
    encounters[0, 1], encounters[1, 0] = Encounter.CROSSING_GIVE_WAY, Encounter.CROSSING_STAND_ON
    encounters[1, 2] = encounters[2, 1] = Encounter.HEAD_ON
    roles = vessel_roles(encounters, ["A", "B", "C"])
    assert [role_text(r) for r in roles] == [
        "give way to B (crossing)",
        "stand on for A (crossing); give way to C (head-on)",
        "give way to B (head-on)",
    ]
    assert role_text(vessel_roles(np.zeros((1, 1), dtype=np.int64), ["A"])[0]) == "no encounter"


def test_the_film_holds_the_roles_the_monitor_latched() -> None:
    film = film_of(5, seed=0, steps=60)  # five vessels converge: encounters latch within the first minutes
    latched = [s.encounters for s in film.snapshots if s.encounters.any()]
    assert latched
    roles = vessel_roles(latched[-1], film.scene.vessel_names if film.scene else ())
    assert any("give way to" in role_text(r) for r in roles) and any("stand on for" in role_text(r) for r in roles)


def test_run_episode_films_every_vessel_of_an_ais_replay(tmp_path: Path) -> None:
    from eadrl.ais.envs import AISReplayEnv
    from eadrl.evaluation.policy import make_policy
    from eadrl.evaluation.runner import run_episode
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), GOOD)  # alpha controlled, two replayed
    film = SeaFilm()
    result = run_episode(AISReplayEnv(scenario_file=scenario), make_policy("los"), seed=0, on_step=film)
    assert film.scene is not None and film.scene.vessel_names == ("alpha", "bravo", "charlie")
    assert film.scene.controlled.tolist() == [True, False, False]
    assert len(film.snapshots) == len(result.steps) + 1  # the reset and every step of the one controlled vessel
    replayed = ~film.scene.controlled
    moved = np.linalg.norm(film.snapshots[-1].position_m - film.snapshots[0].position_m, axis=1)
    assert (moved[replayed] > 10.0).all()  # the replayed vessels move along their AIS tracks in the film


def test_mp4_goes_through_ffmpeg_on_path(short_film: SeaFilm, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fake_ffmpeg(tmp_path / "bin", 'for last; do :; done\ncat > "$last"\n', monkeypatch)  # keeps the raw frames
    video = write_sea_video(short_film, tmp_path / "episode.mp4", every=4, size_px=200)
    assert video.gif == tmp_path / "episode.gif" and video.mp4 == tmp_path / "episode.mp4"
    assert video.n_frames == 4  # steps 0, 4, 8, 12
    assert video.mp4.stat().st_size == 4 * 200 * 200 * 3  # every frame reached ffmpeg as raw RGB
    with Image.open(video.gif) as gif:
        assert n_frames(gif) == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin", "episode.gif", "episode.mp4"]


@pytest.mark.parametrize(
    ("shebang", "reason"),
    [
        ("#!/bin/sh", r"ffmpeg exited with status 1: no encoder here"),  # stops reading at once
        ("#!/no/such/shell", r"ffmpeg did not start: .*No such file"),
    ],
)
def test_a_failing_ffmpeg_leaves_the_gif_and_a_warning(
    shebang: str, reason: str, short_film: SeaFilm, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake_ffmpeg(tmp_path / "bin", "echo 'no encoder here' >&2\nexit 1\n", monkeypatch, shebang)
    with pytest.warns(UserWarning, match=rf"episode\.mp4: not written \(.*{reason}"):
        video = write_sea_video(short_film, tmp_path / "episode.gif", every=6, size_px=200)
    assert video.mp4 is None and video.n_frames == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin", "episode.gif"]  # no MP4, no temporary file


def test_bad_frames_and_paths_are_refused(tmp_path: Path) -> None:
    frame = np.zeros((8, 8, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match=r"ending in \.gif or \.mp4"):
        write_video([frame], tmp_path / "episode.png")
    with pytest.raises(ValueError, match="one size"):
        write_video([frame, np.zeros((8, 6, 3), dtype=np.uint8)], tmp_path / "episode.gif", mp4=False)
    with pytest.raises(ValueError, match=r"\(H, W, 3\) uint8"):
        write_video([frame.astype(np.float32)], tmp_path / "episode.gif", mp4=False)
    with pytest.raises(ValueError, match="no frames"):
        write_video([], tmp_path / "episode.gif", mp4=False)
    with pytest.raises(ValueError, match="empty"):
        next(sea_frames(SeaFilm()))
    assert list(tmp_path.iterdir()) == []
