"""Animated top views of a sea episode (``eadrl demo --video``, ``eadrl replay --video``) and a GIF/MP4 writer.

:class:`SeaFilm` records the scene after the reset and after every step (pass it as ``on_step`` to
:func:`eadrl.evaluation.runner.run_episode`): every vessel's position, heading and whether it is still in the
scene, and the COLREGs encounters the task's monitor has latched (the trace rows carry the controlled vessels'
poses but not the roles, nor the vessels that are replayed or scripted). :func:`sea_frames` draws it frame by frame
as the still top view does (:mod:`eadrl.envs.maritime.render`), on fixed axes that hold the whole episode: land,
planned paths, each vessel's track so far, hull, ship domain (Chun et al. 2021), name and COLREGs roles, with the
time in the title. :func:`write_video` writes frames as an animated GIF (Pillow) and, where an ``ffmpeg`` binary is
on PATH, also as an MP4; both atomically (:func:`eadrl.io.atomic_write`). Headless: matplotlib's Agg canvas.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import NDArray

from eadrl.envs.common.task import NavigationTask
from eadrl.envs.maritime.colregs import Encounter
from eadrl.envs.maritime.render import hull_outline_ne
from eadrl.envs.maritime.risk import ship_domain_radius_m
from eadrl.io import atomic_write

#: frames per second of the written videos (one frame per decision step by default)
DEFAULT_FPS = 10.0
#: suffixes ``--video`` takes: the GIF is always written, the MP4 beside it where ffmpeg is on PATH
VIDEO_SUFFIXES = (".gif", ".mp4")
_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive")
#: how a latched encounter reads from the own ship's side: (duty, situation)
_ROLE_WORDS: dict[int, tuple[str, str]] = {
    int(Encounter.HEAD_ON): ("give way to", "head-on"),
    int(Encounter.CROSSING_GIVE_WAY): ("give way to", "crossing"),
    int(Encounter.CROSSING_STAND_ON): ("stand on for", "crossing"),
    int(Encounter.OVERTAKING): ("give way to", "overtaking"),
    int(Encounter.OVERTAKEN): ("stand on for", "overtaken"),
}


@dataclass(frozen=True)
class SeaScene:
    """What stays fixed over a sea episode: vessels (all of them, controlled or not), their paths and the land."""

    name: str
    vessel_names: tuple[str, ...]
    controlled: NDArray[np.bool_]
    length_m: NDArray[np.float64]
    beam_m: NDArray[np.float64]
    paths_m: tuple[NDArray[np.float64], ...]  # (k, 2) north/east waypoints of each vessel
    land: tuple[NDArray[np.float64], ...]  # (k, 2) north/east outline of each land polygon


@dataclass(frozen=True)
class SeaSnapshot:
    """The scene at one moment: time, and per vessel pose, presence and latched COLREGs encounters."""

    step: int
    time_s: float
    position_m: NDArray[np.float64]  # (N, 2) north, east
    heading_rad: NDArray[np.float64]  # (N,)
    alive: NDArray[np.bool_]  # (N,) still in the scene
    encounters: NDArray[np.int64]  # (N, N) Encounter of own ship i towards target j (the monitor's latched ones)


class SeaFilm:
    """Record a sea episode for :func:`sea_frames`: call it with the task after the reset and after every step.

    A call at step 0 (a reset) starts the film afresh, so one film holds the latest episode.
    """

    def __init__(self) -> None:
        self.scene: SeaScene | None = None
        self.snapshots: list[SeaSnapshot] = []

    def __call__(self, task: NavigationTask) -> None:
        from eadrl.envs.maritime.task import MaritimeTask

        if not isinstance(task, MaritimeTask) or task.scenario is None:
            raise TypeError(f"SeaFilm records a sea task after its reset, got {type(task).__name__}")
        if self.scene is None or task.step_index == 0:
            agent_of = dict(zip(task.controlled.tolist(), task.agent_names, strict=True))
            land = () if task.land is None else tuple(np.asarray(p.exterior.xy).T.copy() for p in task.land.polygons)
            self.scene = SeaScene(
                name=task.scenario.name,
                vessel_names=tuple(agent_of.get(i, v.name) for i, v in enumerate(task.scenario.vessels)),
                controlled=task.is_controlled.copy(),
                length_m=task.length_m.copy(),
                beam_m=task.beam_m.copy(),
                paths_m=tuple(np.asarray(v.waypoints_m, dtype=np.float64).copy() for v in task.scenario.vessels),
                land=land,
            )
            self.snapshots = []
        state = task.dynamics.state
        self.snapshots.append(
            SeaSnapshot(
                step=int(task.step_index),
                time_s=float(task.time_s),
                position_m=state[:, 0:2].copy(),
                heading_rad=state[:, 2].copy(),
                alive=task.alive.copy(),
                encounters=np.array(task.colregs.latched, dtype=np.int64),
            )
        )


def frame_indices(n_snapshots: int, every: int = 1) -> list[int]:
    """The snapshots a video shows: every ``every``-th from the first, and always the last."""
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    indices = list(range(0, n_snapshots, every))
    if n_snapshots and indices[-1] != n_snapshots - 1:
        indices.append(n_snapshots - 1)
    return indices


def vessel_roles(encounters: NDArray[np.integer], names: Sequence[str]) -> list[dict[str, list[str]]]:
    """Per vessel, its latched encounters by duty: ``{"give way to": ["B (crossing)"], "stand on for": [...]}`` (only
    the duties it has, in the order of the targets)."""
    roles: list[dict[str, list[str]]] = []
    for i in range(len(names)):
        own: dict[str, list[str]] = {}
        for j in np.flatnonzero(encounters[i]).tolist():
            duty, situation = _ROLE_WORDS[int(encounters[i, j])]
            own.setdefault(duty, []).append(f"{names[j]} ({situation})")
        roles.append(own)
    return roles


def role_text(roles: dict[str, list[str]]) -> str:
    """One vessel's :func:`vessel_roles` as a line: ``"give way to B (crossing), C (head-on); stand on for A (crossing)"``."""
    return "; ".join(f"{duty} {', '.join(targets)}" for duty, targets in roles.items()) or "no encounter"


def _format_time(time_s: float) -> str:
    minutes, seconds = divmod(round(time_s), 60)
    return f"{minutes:d} min {seconds:02d} s"


def _extent(scene: SeaScene, snapshots: Sequence[SeaSnapshot]) -> tuple[float, float, float, float]:
    """(east min, east max, north min, north max): a square holding every position, path and domain of the episode."""
    points = np.concatenate([s.position_m for s in snapshots] + list(scene.paths_m))
    low, high = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (low + high)
    half = 0.5 * float((high - low).max())
    half += max(0.05 * half, 4.0 * float(scene.length_m.max()))  # room for the domains (3.5 L ahead) and labels
    return centre[1] - half, centre[1] + half, centre[0] - half, centre[0] + half


class _TextStamps:
    """Labels drawn once per distinct text and colour into an RGBA image, then stamped onto each frame: a frame's
    labels cost a copy each, not a font layout (text drawing is most of a frame's time otherwise)."""

    def __init__(self, dpi: float, fontsize: float) -> None:
        self.dpi, self.fontsize = dpi, fontsize
        self._images: dict[tuple[str, str], NDArray[np.uint8]] = {}

    def image(self, text: str, colour: str) -> NDArray[np.uint8]:
        """(h, w, 4) uint8 image of ``text``, transparent around the glyphs."""
        key = (text, colour)
        if key not in self._images:
            dpi = self.dpi
            sizing = Figure(dpi=dpi)
            extent = sizing.text(0, 0, text, fontsize=self.fontsize).get_window_extent(FigureCanvasAgg(sizing).get_renderer())
            width, height = math.ceil(extent.width) + 2, math.ceil(extent.height) + 2
            stamp = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
            stamp.patch.set_alpha(0.0)
            canvas = FigureCanvasAgg(stamp)
            stamp.text(1, 1, text, fontsize=self.fontsize, color=colour, ha="left", va="bottom", transform=None)
            canvas.draw()
            self._images[key] = np.asarray(canvas.buffer_rgba()).copy()
        return self._images[key]

    def stamp(self, frame: NDArray[np.uint8], text: str, colour: str, x_px: float, y_px: float) -> None:
        """Blend ``text`` into ``frame`` (an (H, W, 3) image) with its lower left corner at figure pixel (x, y) (from
        the bottom left, as matplotlib counts), clipped to the frame."""
        image = self.image(text, colour)
        h, w = image.shape[:2]
        top, left = frame.shape[0] - round(y_px) - h, round(x_px)
        rows = slice(max(top, 0), min(top + h, frame.shape[0]))
        columns = slice(max(left, 0), min(left + w, frame.shape[1]))
        if rows.start >= rows.stop or columns.start >= columns.stop:
            return
        source = image[rows.start - top : rows.stop - top, columns.start - left : columns.stop - left]
        alpha = source[..., 3:].astype(np.float32) / 255.0  # Agg's RGBA is straight (not premultiplied) alpha
        region = frame[rows, columns]
        region[...] = np.rint(region * (1.0 - alpha) + source[..., :3] * alpha).astype(np.uint8)


#: vessels listed with their roles below the top view (more: those with roles, then a count of the rest)
_PANEL_VESSELS = 8
_LINE_PX = 12  # line height of the 7-point labels at 100 dpi


def sea_frames(film: SeaFilm, every: int = 1, size_px: int = 640) -> Iterator[NDArray[np.uint8]]:
    """Draw the film's snapshots (those of :func:`frame_indices`) as (size_px, size_px, 3) uint8 frames.

    The top view on axes fixed for the whole episode, the time in the title; under it one line per vessel with its
    COLREGs roles (:func:`role_text`) towards the vessels still in the scene, in the vessel's colour.
    """
    scene, snapshots = film.scene, film.snapshots
    if scene is None or not snapshots:
        raise ValueError("the film is empty: record an episode first (SeaFilm as run_episode's on_step)")
    names, n = scene.vessel_names, len(scene.vessel_names)
    figure = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for outline in scene.land:
        axes.fill(outline[:, 1], outline[:, 0], color="tan", edgecolor="saddlebrown", linewidth=0.8)
    colours = [_COLOURS[i % len(_COLOURS)] for i in range(n)]
    for colour, path in zip(colours, scene.paths_m, strict=True):
        axes.plot(path[:, 1], path[:, 0], "--", color=colour, linewidth=0.7, alpha=0.5)
        axes.plot(path[-1, 1], path[-1, 0], "x", color=colour)
    east_low, east_high, north_low, north_high = _extent(scene, snapshots)
    axes.set_xlim(east_low, east_high)
    axes.set_ylim(north_low, north_high)
    axes.set_aspect("equal", adjustable="box")
    axes.set_xlabel("east [m]")
    axes.set_ylabel("north [m]")
    axes.grid(True, linewidth=0.3)
    figure.text(
        0.01, 0.005, "triangle: controlled, circle: not controlled, ring: ship domain, dashed: planned path, x: goal",
        fontsize=6, color="0.35",
    )  # fmt: skip
    panel_lines = min(n, _PANEL_VESSELS) + (n > _PANEL_VESSELS)
    panel_top_px = (panel_lines + 0.5) * _LINE_PX + 10
    axes.set_title(f"{scene.name}\nt = 0 min 00 s", fontsize=9)  # room for the title, drawn per frame
    figure.tight_layout(rect=(0.0, min(panel_top_px / size_px, 0.5), 1.0, 1.0))
    axes.set_title("")
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)  # the fixed part, drawn once: each frame draws over a copy
    theta = np.linspace(0.0, 2.0 * np.pi, 73)
    domains = [ship_domain_radius_m(theta, length, beam) for length, beam in zip(scene.length_m, scene.beam_m, strict=True)]
    tracks = np.stack([s.position_m for s in snapshots])  # (T, N, 2)
    stamps = _TextStamps(figure.dpi, fontsize=7)
    offset_px = 6.0 * figure.dpi / 72.0
    # One set of artists per vessel, made after the background was drawn and updated in place for each frame.
    vessels = []
    for i, colour in enumerate(colours):
        hull = Polygon(np.zeros((5, 2)), closed=True, facecolor=colour, edgecolor=colour, linewidth=0.8)
        axes.add_patch(hull)
        (track,) = axes.plot([], [], color=colour, linewidth=1.0)
        (domain,) = axes.plot([], [], color=colour)
        (marker,) = axes.plot([], [], color=colour)
        vessels.append((hull, track, domain, marker, "^" if scene.controlled[i] else "o"))
    for k in frame_indices(len(snapshots), every):
        snapshot = snapshots[k]
        # the monitor may keep an encounter latched with a vessel that left the scene: not shown
        roles = vessel_roles(snapshot.encounters * snapshot.alive[None, :], names)
        canvas.restore_region(background)
        labels: list[tuple[str, str, float, float]] = []
        for i, (hull, track, domain, marker, symbol) in enumerate(vessels):
            colour, position, heading = colours[i], snapshot.position_m[i], float(snapshot.heading_rad[i])
            track.set_data(tracks[: k + 1, i, 1], tracks[: k + 1, i, 0])
            hull.set_xy(hull_outline_ne(position, heading, float(scene.length_m[i]), float(scene.beam_m[i]))[:, ::-1])
            marker.set_data([position[1]], [position[0]])
            alive = bool(snapshot.alive[i])
            if alive:
                hull.set_facecolor(colour)
                domain.set_data(
                    position[1] + domains[i] * np.sin(heading + theta), position[0] + domains[i] * np.cos(heading + theta)
                )
                domain.set_linewidth(1.4 if roles[i] else 0.6)
                marker.set(marker=symbol, markersize=5, fillstyle="full")
                duties = ", ".join(duty.rsplit(" ", 1)[0] for duty in roles[i])  # "give way", "stand on"
                label = f"{names[i]} ({duties})" if duties else names[i]
            else:  # left the scene (arrived, collided, grounded): hollow where it stopped
                hull.set_facecolor("none")
                marker.set(marker="s", markersize=7, fillstyle="none")
                label = f"{names[i]} (out)"
            for artist in (track, hull, domain, marker) if alive else (track, hull, marker):
                axes.draw_artist(artist)
            # the label 6 points up and right of the vessel, as the still view's
            x_px, y_px = axes.transData.transform((position[1], position[0])) + offset_px
            labels.append((label, colour, float(x_px), float(y_px)))
        listed = list(range(n)) if n <= _PANEL_VESSELS else [i for i in range(n) if roles[i]]
        for line, i in enumerate(listed[:_PANEL_VESSELS]):
            text = f"{names[i]}: {role_text(roles[i]) if snapshot.alive[i] else 'out of the scene'}"
            labels.append((text, colours[i], 8.0, panel_top_px - (line + 1) * _LINE_PX))
        if len(listed) > _PANEL_VESSELS:
            labels.append((f"and {len(listed) - _PANEL_VESSELS} more vessels with roles", "0.3", 8.0, 10.0))
        axes.set_title(f"{scene.name}\nt = {_format_time(snapshot.time_s)} (step {snapshot.step})", fontsize=9)
        axes.draw_artist(axes.title)
        frame = np.asarray(canvas.buffer_rgba())[..., :3].copy()
        for label, colour, x_px, y_px in labels:
            stamps.stamp(frame, label, colour, x_px, y_px)
        yield frame


@dataclass(frozen=True)
class VideoFiles:
    """What :func:`write_video` wrote: the GIF, the MP4 (None without ffmpeg) and the frames' count and size."""

    gif: Path
    mp4: Path | None
    n_frames: int
    width: int
    height: int


def video_paths(path: str | Path) -> tuple[Path, Path]:
    """The GIF and MP4 paths of a ``--video`` path (suffix ``.gif`` or ``.mp4``; both share its stem).

    :raises ValueError: another suffix
    """
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"video: expected a file ending in {' or '.join(VIDEO_SUFFIXES)}, got {str(path)!r}")
    return path.with_suffix(".gif"), path.with_suffix(".mp4")


class _EncoderFailed(RuntimeError):
    """ffmpeg failed to write the MP4."""


class _Ffmpeg:
    """An ffmpeg process encoding raw RGB frames from its stdin into an MP4 file."""

    def __init__(self, binary: str, path: Path, fps: float) -> None:
        self.binary, self.path, self.fps = binary, path, fps
        self.process: subprocess.Popen[bytes] | None = None
        self.broken = False
        self.start_error = ""
        self._log: IO[bytes] = tempfile.TemporaryFile()

    def write(self, frame: NDArray[np.uint8]) -> None:
        if self.process is None:
            height, width = frame.shape[:2]
            command = [
                self.binary, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
                "-r", f"{self.fps:g}", "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p",
                "-movflags", "+faststart", str(self.path),
            ]  # fmt: skip
            try:
                self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log)
            except OSError as error:  # not executable, ...: finish() reports it
                self.broken, self.start_error = True, str(error)
        if self.broken or self.process is None:
            return
        assert self.process.stdin is not None
        try:
            self.process.stdin.write(np.ascontiguousarray(frame).tobytes())
        except BrokenPipeError:  # ffmpeg stopped reading (it failed): finish() reports it
            self.broken = True

    def finish(self) -> None:
        """Wait for ffmpeg to write the file. :raises _EncoderFailed: it failed or wrote nothing"""
        if self.process is None:
            raise _EncoderFailed(f"{self.binary} did not start: {self.start_error}" if self.start_error else "no frames")
        with contextlib.suppress(BrokenPipeError):
            assert self.process.stdin is not None
            self.process.stdin.close()
        code = self.process.wait()
        if code != 0 or self.broken or not self.path.is_file():
            self._log.seek(0)
            detail = self._log.read().decode(errors="replace").strip().splitlines()[-3:]
            raise _EncoderFailed(f"{self.binary} exited with status {code}" + (f": {' / '.join(detail)}" if detail else ""))

    def close(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._log.close()


def write_video(
    frames: Iterable[NDArray[np.uint8]], path: str | Path, fps: float = DEFAULT_FPS, mp4: bool | None = None
) -> VideoFiles:
    """Write ``frames`` ((H, W, 3) uint8, all of one size) as an animated GIF and, optionally, an MP4.

    The GIF's palette is the first frame's (up to 255 colours; the top views have few). Pillow merges consecutive
    identical frames into one of their summed duration, so a GIF reader counts those once. Frames are consumed one
    at a time (the MP4 is encoded as they come; the GIF keeps them as palette images, one byte a pixel).

    :param path: ``.gif`` or ``.mp4``: the GIF is written with the suffix ``.gif``, the MP4 with ``.mp4``
    :param fps: frames per second
    :param mp4: write the MP4 too; None: where an ``ffmpeg`` binary is on PATH. Should ffmpeg fail, a warning
        says so and only the GIF is written
    :raises ValueError: a bad suffix, no frames, frames of different sizes or not (H, W, 3) uint8
    """
    from PIL import Image

    if not (math.isfinite(fps) and fps > 0.0):
        raise ValueError(f"fps must be finite and > 0, got {fps}")
    gif_path, mp4_path = video_paths(path)
    gif_path.parent.mkdir(parents=True, exist_ok=True)
    binary = shutil.which("ffmpeg") if mp4 is not False else None
    if mp4 and binary is None:
        warnings.warn("no ffmpeg on PATH: writing the GIF only", stacklevel=2)
    images: list[Any] = []
    shape: tuple[int, ...] | None = None
    wrote_mp4 = False
    try:
        with contextlib.ExitStack() as stack:
            encoder = None
            if binary is not None:
                encoder = _Ffmpeg(binary, stack.enter_context(atomic_write(mp4_path)), fps)
                stack.callback(encoder.close)
            for frame in frames:
                frame = np.asarray(frame)
                if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
                    raise ValueError(f"frames must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}")
                if shape is None:
                    shape = frame.shape
                elif frame.shape != shape:
                    raise ValueError(f"frames must share one size: {shape} then {frame.shape}")
                image = Image.fromarray(frame)  # (H, W, 3) uint8: RGB
                if images:  # the first frame's palette, so that colours do not flicker from frame to frame
                    images.append(image.quantize(palette=images[0], dither=Image.Dither.NONE))
                else:
                    images.append(image.quantize(colors=255))
                if encoder is not None:
                    encoder.write(frame)
            if not images:
                raise ValueError("no frames to write")
            with atomic_write(gif_path) as temporary:
                images[0].save(
                    temporary, format="GIF", save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0
                )
            if encoder is not None:
                encoder.finish()  # raises inside the MP4's atomic_write: a failed MP4 leaves no file behind
                wrote_mp4 = True
    except _EncoderFailed as error:  # the GIF is written by then
        warnings.warn(f"{mp4_path}: not written ({error}); the GIF is {gif_path}", stacklevel=2)
    assert shape is not None
    return VideoFiles(gif_path, mp4_path if wrote_mp4 else None, len(images), width=shape[1], height=shape[0])


def write_sea_video(
    film: SeaFilm, path: str | Path, every: int = 1, fps: float = DEFAULT_FPS, size_px: int = 640, mp4: bool | None = None
) -> VideoFiles:
    """The film's top view as a GIF (and MP4, see :func:`write_video`): one frame per ``every`` recorded steps."""
    video_paths(path)  # a bad suffix fails before any drawing
    return write_video(sea_frames(film, every, size_px), path, fps, mp4)
