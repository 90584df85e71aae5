"""Scenario description: vessels on preset paths, their roles, recorded tracks and scripted manoeuvres, optional land.

A :class:`Scenario` lists vessels, each with a preset way-point path in NED metres (x north, y east) and a cruise
speed. A vessel starts at its first way-point heading along its first segment. *Controlled* vessels are driven
by an agent (or a baseline); *scripted* vessels are driven by the simulator's target-ship logic, optionally
ignoring COLREGs or executing scripted :class:`Manoeuvre` s (adverse scenarios); *replayed* vessels follow their
:class:`RecordedTrack` (AIS). Scenarios come from the encounter generator (:mod:`eadrl.envs.maritime.generator`),
the Imazu cases (:mod:`eadrl.envs.maritime.imazu`) and scenario files (:mod:`eadrl.ais.scenario_file`).
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.maritime.geometry import bearing_rad, wrap_angle_rad
from eadrl.envs.maritime.land import LandMap

Role = Literal["controlled", "scripted", "replayed"]
ROLES: tuple[Role, ...] = ("controlled", "scripted", "replayed")

#: Smallest start distance between two vessels when their lengths are unknown [m]; with lengths the bound is
#: the larger of this and half the sum of the two lengths (hulls would touch end-on).
MIN_START_SEPARATION_M = 50.0


@dataclass(frozen=True)
class Manoeuvre:
    """A scripted change of a scripted vessel's motion (adverse scenarios).

    At ``time_s`` the vessel's commanded course becomes its course at that moment plus ``heading_change_rad``
    (positive = to starboard, clockwise) and, if ``speed_m_s`` is given, its commanded speed becomes that value.
    From then on the vessel holds the new course and speed instead of following its path.

    :param time_s: simulation time of the change, >= 0 [s]
    :param heading_change_rad: course change, in [-pi, pi] [rad]
    :param speed_m_s: new speed, >= 0, or None to keep the speed [m/s]
    """

    time_s: float
    heading_change_rad: float = 0.0
    speed_m_s: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_s) and self.time_s >= 0.0):
            raise ValueError(f"Manoeuvre time_s: expected a finite value >= 0 [s], got {self.time_s}")
        if not (math.isfinite(self.heading_change_rad) and abs(self.heading_change_rad) <= math.pi):
            raise ValueError(
                f"Manoeuvre heading_change_rad: expected a value in [-pi, pi] [rad], got {self.heading_change_rad}"
            )
        if self.speed_m_s is not None and not (math.isfinite(self.speed_m_s) and self.speed_m_s >= 0.0):
            raise ValueError(f"Manoeuvre speed_m_s: expected None or a finite value >= 0 [m/s], got {self.speed_m_s}")


@dataclass(frozen=True, eq=False)
class RecordedTrack:
    """A recorded trajectory (e.g. cleaned, projected AIS) that a *replayed* vessel follows exactly.

    Samples need not be regular: the simulator interpolates positions linearly and headings along the shorter
    arc (across the 359/0 wrap). Before the first and after the last sample the vessel is not in the scene.

    :param time_s: (T,) sample times on the scenario clock, strictly increasing, T >= 2 [s]
    :param position_m: (T, 2) NED positions [m]
    :param heading_rad: (T,) headings, clockwise from north [rad] (the course where AIS has no heading)
    :param speed_m_s: (T,) speeds over ground [m/s]
    """

    time_s: NDArray[np.float64]
    position_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]
    speed_m_s: NDArray[np.float64]

    def __post_init__(self) -> None:
        arrays = {}
        for field, shape in (("time_s", (-1,)), ("position_m", (-1, 2)), ("heading_rad", (-1,)), ("speed_m_s", (-1,))):
            value = np.array(getattr(self, field), dtype=np.float64)
            if value.ndim != len(shape) or (len(shape) == 2 and value.shape[1] != 2):
                raise ValueError(
                    f"RecordedTrack {field}: expected shape {('T', 2) if len(shape) == 2 else ('T',)}, got {value.shape}"
                )
            if not np.all(np.isfinite(value)):
                raise ValueError(f"RecordedTrack {field}: values must be finite (fill or drop missing samples first)")
            value.setflags(write=False)
            arrays[field] = value
        lengths = {field: len(value) for field, value in arrays.items()}
        if len(set(lengths.values())) != 1 or lengths["time_s"] < 2:
            raise ValueError(f"RecordedTrack: expected T >= 2 samples in every field, got {lengths}")
        if np.any(np.diff(arrays["time_s"]) <= 0.0):
            raise ValueError("RecordedTrack time_s: sample times must be strictly increasing")
        if np.any(arrays["speed_m_s"] < 0.0):
            raise ValueError("RecordedTrack speed_m_s: speeds must be >= 0")
        for field, value in arrays.items():
            object.__setattr__(self, field, value)

    def sample(
        self, time_s: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """Position (M, 2), heading (M,), speed (M,) at ``time_s`` (M,) and whether each time lies inside the track."""
        times = np.asarray(time_s, dtype=np.float64)
        north = np.interp(times, self.time_s, self.position_m[:, 0])
        east = np.interp(times, self.time_s, self.position_m[:, 1])
        heading = wrap_angle_rad(np.interp(times, self.time_s, np.unwrap(self.heading_rad)))
        speed = np.interp(times, self.time_s, self.speed_m_s)
        inside = (times >= self.time_s[0]) & (times <= self.time_s[-1])
        return np.column_stack((north, east)), heading, speed, inside


def _positive_or_none(value: float | None) -> bool:
    return value is None or (math.isfinite(value) and value > 0.0)


@dataclass(frozen=True, eq=False)
class VesselSpec:
    """One vessel of a scenario.

    :param name: unique name within the scenario
    :param waypoints_m: (K, 2) NED preset path [m], K >= 2, no zero-length segment; the vessel starts at
        ``waypoints_m[0]`` heading along the first segment (stored as a read-only float copy)
    :param speed_m_s: cruise / reference speed, > 0 [m/s]
    :param role: ``"controlled"`` (agent or baseline), ``"scripted"`` (simulator target logic) or ``"replayed"``
        (moves along ``track`` exactly, e.g. AIS)
    :param colregs_compliant: scripted vessels only; False = ignores COLREGs (keeps course and speed even when
        it is the give-way vessel). Must be True for controlled vessels.
    :param manoeuvres: scripted vessels only; scripted changes, in strictly increasing time
    :param length_m: length overall [m]; None = the vessel model's
    :param beam_m: beam [m]; None = the vessel model's
    :param track: the recorded trajectory of a replayed vessel (required for, and only for, that role)
    """

    name: str
    waypoints_m: NDArray[np.float64]
    speed_m_s: float
    role: Role = "controlled"
    colregs_compliant: bool = True
    manoeuvres: tuple[Manoeuvre, ...] = ()
    length_m: float | None = None
    beam_m: float | None = None
    track: RecordedTrack | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"VesselSpec name: expected a non-empty string, got {self.name!r}")
        label = f"vessel {self.name!r}"
        try:
            waypoints = np.array(self.waypoints_m, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(f"{label}: waypoints_m: expected a (K, 2) array of numbers [m] ({error})") from error
        if waypoints.ndim != 2 or waypoints.shape[1] != 2 or waypoints.shape[0] < 2:
            raise ValueError(f"{label}: waypoints_m: expected shape (K, 2) with K >= 2, got shape {waypoints.shape}")
        if not np.all(np.isfinite(waypoints)):
            raise ValueError(f"{label}: waypoints_m: way-points must be finite")
        zero = np.flatnonzero(np.hypot(*np.diff(waypoints, axis=0).T) == 0.0)
        if zero.size:
            raise ValueError(f"{label}: waypoints_m: zero-length segment(s) at index {zero.tolist()}")
        waypoints.setflags(write=False)
        object.__setattr__(self, "waypoints_m", waypoints)
        if not (math.isfinite(self.speed_m_s) and self.speed_m_s > 0.0):
            raise ValueError(f"{label}: speed_m_s: expected a finite value > 0 [m/s], got {self.speed_m_s}")
        self._check_role(label)
        for field in ("length_m", "beam_m"):
            if not _positive_or_none(getattr(self, field)):
                raise ValueError(f"{label}: {field}: expected None or a finite value > 0 [m], got {getattr(self, field)}")

    def _check_role(self, label: str) -> None:
        """Validate the role and the settings that belong to one role only."""
        if self.role not in ROLES:
            raise ValueError(f"{label}: role: expected one of {ROLES}, got {self.role!r}")
        if not isinstance(self.colregs_compliant, bool):
            raise ValueError(f"{label}: colregs_compliant: expected a bool, got {self.colregs_compliant!r}")
        manoeuvres = tuple(self.manoeuvres)
        if not all(isinstance(item, Manoeuvre) for item in manoeuvres):
            raise ValueError(f"{label}: manoeuvres: expected Manoeuvre objects, got {manoeuvres!r}")
        times = [item.time_s for item in manoeuvres]
        if any(later <= earlier for earlier, later in itertools.pairwise(times)):
            raise ValueError(f"{label}: manoeuvres: times must be strictly increasing, got {times}")
        object.__setattr__(self, "manoeuvres", manoeuvres)
        if self.role == "controlled" and (manoeuvres or not self.colregs_compliant):
            raise ValueError(f"{label}: manoeuvres and colregs_compliant=False apply to scripted vessels only")
        if (self.role == "replayed") != (self.track is not None):
            raise ValueError(f"{label}: a recorded track is required for, and only for, role 'replayed'")
        if self.track is not None and not isinstance(self.track, RecordedTrack):
            raise ValueError(f"{label}: track: expected a RecordedTrack, got {type(self.track).__name__}")

    def with_role(
        self,
        role: Role,
        colregs_compliant: bool = True,
        manoeuvres: tuple[Manoeuvre, ...] = (),
        track: RecordedTrack | None = None,
    ) -> VesselSpec:
        """A copy with another role and role settings, checked as the constructor checks them (the path, speed and
        sizes, already checked, are shared)."""
        vessel = copy.copy(self)
        for name, value in (
            ("role", role),
            ("colregs_compliant", colregs_compliant),
            ("manoeuvres", manoeuvres),
            ("track", track),
        ):
            object.__setattr__(vessel, name, value)
        vessel._check_role(f"vessel {self.name!r}")
        return vessel

    @property
    def start_m(self) -> NDArray[np.float64]:
        """(2,) start position, the first way-point [m]."""
        return self.waypoints_m[0]

    @property
    def initial_heading_rad(self) -> float:
        """Heading along the first segment, clockwise from north [rad]."""
        return float(bearing_rad(self.waypoints_m[0], self.waypoints_m[1]))

    def _key(self) -> tuple[object, ...]:
        return (
            self.name,
            self.waypoints_m.shape,
            self.waypoints_m.tobytes(),
            self.speed_m_s,
            self.role,
            self.colregs_compliant,
            self.manoeuvres,
            self.length_m,
            self.beam_m,
            id(self.track),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, VesselSpec):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


@dataclass(frozen=True)
class Scenario:
    """A set of vessels on preset paths, a time limit and optional land.

    :param name: scenario name, e.g. ``"crossing_starboard"``, ``"adverse/ignores_colregs"``, ``"imazu/05"``
    :param vessels: at least one vessel with unique names and at least one controlled vessel; no two vessels
        start closer than :data:`MIN_START_SEPARATION_M` (or half their summed lengths), none starts on land
    :param duration_s: episode time limit, > 0 [s]
    :param land: land polygons, or None for open sea
    :param description: free text
    """

    name: str
    vessels: tuple[VesselSpec, ...]
    duration_s: float
    land: LandMap | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Scenario name: expected a non-empty string, got {self.name!r}")
        vessels = tuple(self.vessels)
        object.__setattr__(self, "vessels", vessels)
        label = f"scenario {self.name!r}"
        if not vessels:
            raise ValueError(f"{label}: expected at least one vessel")
        if not all(isinstance(vessel, VesselSpec) for vessel in vessels):
            raise ValueError(f"{label}: vessels must be VesselSpec objects")
        names = [vessel.name for vessel in vessels]
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            raise ValueError(f"{label}: vessel names must be unique, repeated: {duplicates}")
        if not any(vessel.role == "controlled" for vessel in vessels):
            raise ValueError(f"{label}: expected at least one controlled vessel, all {len(vessels)} are scripted")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise ValueError(f"{label}: duration_s: expected a finite value > 0 [s], got {self.duration_s}")
        if self.land is not None and not isinstance(self.land, LandMap):
            raise ValueError(f"{label}: land: expected a LandMap or None, got {type(self.land).__name__}")
        starts = np.array([vessel.start_m for vessel in vessels])
        lengths = np.array([vessel.length_m or 0.0 for vessel in vessels])
        distance = np.hypot(*(starts[:, None, :] - starts[None, :, :]).transpose(2, 0, 1))
        required = np.maximum(MIN_START_SEPARATION_M, 0.5 * (lengths[:, None] + lengths[None, :]))
        close = np.argwhere(np.triu(distance < required, k=1))
        if close.size:
            i, j = close[0]
            raise ValueError(
                f"{label}: vessels {names[i]!r} and {names[j]!r} start {distance[i, j]:.1f} m apart, "
                f"expected more than {required[i, j]:.1f} m"
            )
        if self.land is not None:
            on_land = np.flatnonzero(self.land.contains(starts))
            if on_land.size:
                raise ValueError(f"{label}: vessel(s) {[names[i] for i in on_land]} start on land")

    @property
    def controlled_indices(self) -> tuple[int, ...]:
        """Indices of the controlled vessels, in scenario order."""
        return tuple(index for index, vessel in enumerate(self.vessels) if vessel.role == "controlled")

    def with_roles(self, controlled: Literal["first", "all"]) -> Scenario:
        """A copy with reassigned roles.

        ``"first"``: vessel 0 controlled, replayed vessels stay replayed, the rest scripted (their COLREGs flag and
        manoeuvres kept; a vessel that was controlled becomes a COLREGs-compliant scripted vessel). ``"all"``:
        every vessel controlled (the multi-vessel env); scripted-only settings (``colregs_compliant=False``,
        manoeuvres) and recorded tracks are dropped, each vessel keeping its path.

        :param controlled: ``"first"`` or ``"all"``
        :return: the re-roled scenario
        """
        if controlled == "first":
            vessels = tuple(
                _as_controlled(vessel)
                if index == 0
                else vessel
                if vessel.role in ("replayed", "scripted")
                else vessel.with_role("scripted", vessel.colregs_compliant, vessel.manoeuvres, vessel.track)
                for index, vessel in enumerate(self.vessels)
            )
        elif controlled == "all":
            vessels = tuple(_as_controlled(vessel) for vessel in self.vessels)
        else:
            raise ValueError(f"with_roles: controlled: expected 'first' or 'all', got {controlled!r}")
        if all(new is old for new, old in zip(vessels, self.vessels, strict=True)):
            return self  # frozen: the same roles give an equal scenario
        # Only the roles changed, and vessel 0 is controlled now: the checked names, starts and duration stay valid.
        scenario = copy.copy(self)
        object.__setattr__(scenario, "vessels", vessels)
        return scenario


def _as_controlled(vessel: VesselSpec) -> VesselSpec:
    """``vessel`` as a controlled vessel: COLREGs-compliant, no manoeuvres, no track (the same object if it is one)."""
    if vessel.role == "controlled" and vessel.colregs_compliant and vessel.manoeuvres == () and vessel.track is None:
        return vessel
    return vessel.with_role("controlled")
