"""One SUMO simulation per env: libsumo in-process (the default), or TraCI over a socket (for ``sumo-gui``).

libsumo runs one simulation per process and a second ``libsumo.start`` silently *replaces* the first (the first
env would go on reading the second one's vehicles). :class:`SumoSession` therefore keeps a process-wide owner: a
second libsumo session in the same process raises :class:`SumoInstanceError`. Parallel envs run in separate
processes (``SubprocVecEnv``); the owner is per process id, so a forked worker starts its own simulation.

The TraCI backend talks to a ``sumo`` or ``sumo-gui`` process over a socket (about 1 s to start, several times
slower per call), has no such limit, and is what ``render_mode="human"`` uses to open ``sumo-gui``.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.metadata
import itertools
import os
import weakref
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from eadrl.envs.road.networks import sumo_binary, sumo_home

BACKENDS: tuple[str, ...] = ("libsumo", "traci")
#: SUMO options of every run (road.md sec. 7): collisions only on contact, kept in the simulation (``warn``) so the
#: task sees them, also on junctions; no teleporting of stuck vehicles; vehicles that cannot enter within 10 s
#: dropped; lane changes that take 3 s (SUMO's continuous lane changing, lateral speed up to the type's maxSpeedLat)
#: instead of a jump of a lane width in one step
SUMO_OPTIONS: tuple[str, ...] = tuple(
    "--collision.action warn --collision.mingap-factor 0 --collision.check-junctions true --time-to-teleport -1 "
    "--max-depart-delay 10 --no-step-log true --duration-log.disable true --lanechange.duration 3".split()
)
#: simulated time between two saved warm states [s]
WARM_STATE_SPACING_S = 20.0

_owner: weakref.ref[SumoSession] | None = None
_owner_pid = -1
_libsumo_pid = -1  # process in which libsumo currently has a simulation
_labels = itertools.count()


class SumoInstanceError(RuntimeError):
    """A second libsumo simulation was requested in a process that already runs one."""


def _libsumo() -> ModuleType:
    sumo_home()
    import libsumo

    return libsumo


def sumo_errors() -> tuple[type[Exception], ...]:
    """The exception classes SUMO's Python APIs raise (libsumo's and TraCI's)."""
    import traci.exceptions

    libsumo = _libsumo()
    return (libsumo.TraCIException, libsumo.FatalTraCIError, traci.exceptions.TraCIException, traci.exceptions.FatalTraCIError)


def has_display() -> bool:
    """Whether a graphical display is available for ``sumo-gui``."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class SumoSession:
    """Owns one SUMO simulation and hands out its API (``session.api.vehicle.getSpeed(...)``).

    :param backend: ``"libsumo"`` (in-process, headless) or ``"traci"`` (socket; needed for the GUI)
    :param gui: open ``sumo-gui`` (TraCI backend and a display needed)
    :raises ValueError: unknown backend, or the GUI asked of libsumo
    :raises RuntimeError: the GUI asked for without a display
    """

    def __init__(self, backend: str = "libsumo", gui: bool = False) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"SUMO backend must be one of {BACKENDS}, got {backend!r}")
        if gui and backend != "traci":
            raise ValueError("sumo-gui needs the TraCI backend (backend='traci'); libsumo runs headless")
        if gui and not has_display():
            raise RuntimeError("sumo-gui needs a display (DISPLAY or WAYLAND_DISPLAY is unset); use render_mode='rgb_array'")
        self.backend = backend
        self.gui = gui
        self.api: Any = None
        self._label = f"eadrl-{next(_labels)}"

    def _claim(self) -> None:
        global _owner, _owner_pid
        current = _owner() if _owner is not None and _owner_pid == os.getpid() else None
        if current is not None and current is not self:
            raise SumoInstanceError(
                "a libsumo simulation is already open in this process (libsumo runs one simulation per process and a "
                "second one would silently replace it): close the other road env first, run envs in separate processes "
                "(SubprocVecEnv), or use backend='traci'"
            )
        _owner, _owner_pid = weakref.ref(self), os.getpid()

    @property
    def running(self) -> bool:
        return self.api is not None

    def load(self, args: list[str]) -> None:
        """Start the simulation with SUMO command-line ``args`` (no binary), or reload it in place if running.

        :raises SumoInstanceError: another libsumo simulation is open in this process
        :raises RuntimeError: SUMO rejected the arguments or files (its own message is printed to stderr)
        """
        global _libsumo_pid
        if self.backend == "libsumo" and self.api is None:
            self._claim()
        try:
            if self.backend == "libsumo":
                libsumo = _libsumo()
                if self.api is None and _libsumo_pid == os.getpid():
                    libsumo.close()  # a simulation left by a session that was garbage-collected without close()
                if self.api is None:
                    libsumo.start([sumo_binary("sumo"), *args])
                    _libsumo_pid = os.getpid()
                    self.api = libsumo
                else:
                    libsumo.load(args)
            else:
                import traci

                if self.api is None:
                    extra = ["--start", "--quit-on-end"] if self.gui else []
                    traci.start([sumo_binary("sumo-gui" if self.gui else "sumo"), *args, *extra], label=self._label)
                    self.api = traci.getConnection(self._label)
                else:
                    self.api.load(args)
        except sumo_errors() as error:
            self.api = None
            self._release()
            raise RuntimeError(f"SUMO could not load the simulation: {error} (arguments: {' '.join(args)})") from error

    def close(self) -> None:
        """End the simulation and give up the process's libsumo ownership."""
        global _libsumo_pid
        if self.api is not None:
            self.api.close()
            if self.backend == "libsumo":
                _libsumo_pid = -1
            self.api = None
        self._release()

    def _release(self) -> None:
        """Give up the process's libsumo ownership (if this session holds it)."""
        global _owner
        if self.backend == "libsumo" and _owner is not None and _owner() is self:
            _owner = None

    def __del__(self) -> None:
        if getattr(self, "backend", "") == "traci" and getattr(self, "api", None) is not None:
            try:
                self.api.close()
            except Exception:
                pass


def sumo_version() -> str:
    """Version of the installed ``eclipse-sumo`` wheel (part of the warm-state cache key)."""
    try:
        return importlib.metadata.version("eclipse-sumo")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def cache_root(configured: str) -> Path:
    """Folder of the warm-state cache: ``configured``, else ``$EADRL_CACHE_DIR/road``, else ``~/.cache/eadrl/road``."""
    if configured:
        return Path(configured)
    if os.environ.get("EADRL_CACHE_DIR"):
        return Path(os.environ["EADRL_CACHE_DIR"]) / "road"
    return Path.home() / ".cache" / "eadrl" / "road"


def warm_state_paths(files: Sequence[Path], settings: tuple[Any, ...], cache_dir: str, n_states: int) -> list[Path]:
    """Cache paths of ``n_states`` warm states, keyed by the files' bytes, SUMO's version and ``settings``."""
    key = hashlib.sha256()
    for file in files:
        key.update(Path(file).read_bytes())
    key.update(repr((sumo_version(), *settings)).encode())
    directory = cache_root(cache_dir) / key.hexdigest()[:20]
    return [directory / f"warm_{k}.xml.gz" for k in range(n_states)]


def save_warm_states(session: SumoSession, args: list[str], paths: Sequence[Path], first_s: float) -> int:
    """Run SUMO from ``args`` and save a state at ``first_s`` and every :data:`WARM_STATE_SPACING_S` after into
    ``paths`` (atomically: parallel workers may build the same states).

    :return: the number of vehicles running when the first state was saved
    """
    paths[0].parent.mkdir(parents=True, exist_ok=True)
    session.load(args)
    api = session.api
    running = 0
    for k, path in enumerate(paths):
        until = first_s + WARM_STATE_SPACING_S * k
        while api.simulation.getTime() < until - 1e-9:
            api.simulationStep()
        if k == 0:
            running = api.vehicle.getIDCount()
        partial = path.with_name(f"{path.name}.{os.getpid()}.tmp.xml.gz")
        api.simulation.saveState(str(partial))
        os.replace(partial, path)
    return running


@atexit.register
def _close_libsumo() -> None:
    """Close a libsumo simulation still running at interpreter exit."""
    if _libsumo_pid == os.getpid():
        _libsumo().close()
