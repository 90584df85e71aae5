"""Scenario files: an AIS source, a time window and vessel roles, validated, built into a :class:`Scenario`.

A scenario file is YAML (keys and defaults below). Paths are relative to the file. Every problem raises
:class:`~eadrl.ais.errors.AISFormatError` naming the file, the line, the key (``vessels[2].mmsi``) and what was
expected; problems in the AIS data name the AIS file and its line instead.

.. code-block:: yaml

    name: singapore_ebg                 # required
    description: free text              # optional
    ais:
      path: singapore_ebg.nmea          # required
      format: nmea                      # nmea | marinecadastre | dma | csv | auto (by content: CSV header / NMEA lines)
      # format csv only: columns (schema field -> column), sep, time_format, speed_scale (see eadrl.ais.csv_formats)
      on_error: raise                   # raise | skip (skip drops broken lines and warns with the count)
      times: line                       # NMEA only: line (every message timed by its lines) | base_station | rate
      # times base_station: messages without a time take it from the file's type 4 base-station UTC reports;
      # times rate: line k is assumed received at rate_start + (k - 1) / rate_hz (keys rate_start, rate_hz);
      # both warn (see eadrl.ais.nmea)
    time_window:                        # required, ISO 8601 (a time without zone is UTC)
      start: 2022-03-02T01:30:00Z
      end: 2022-03-02T02:00:00Z
    origin: {lat_deg: 1.2568, lon_deg: 103.949267}   # optional; default: centre of the selected positions
    crs: auto                           # auto (UTM zone from the data) or e.g. EPSG:32648
    resample_step_s: 5.0                # track sampling step; the env's decision interval is a good choice
    simplify_tolerance_m: 30.0          # Douglas-Peucker tolerance of the preset paths (shapely simplify)
    duration_s: 2160                    # optional; default 1.2 x the window
    cleaning: {max_sog_kn: 50, max_implied_speed_kn: 50, jump_tolerance_m: 50, max_gap_s: 1800}   # optional
    # cleaning also takes hull_centre: true (default) | false -- move the antenna positions to the hull centre
    ego: IntV3                          # optional; the vessel the single-agent replay env controls
    vessels:                            # required, at least one
      - name: IntV1                     # required, unique
        mmsi: 563990001                 # required, must be in the AIS file with positions in the window
        role: controlled                # controlled | replayed
        length_m: 183                   # optional; default: the AIS static data (type 5 / 24 / export columns)
        beam_m: 32                      # optional; likewise

Tracks are of the hull centre (midship on the centreline), the point the simulator moves: the AIS positions are
the antenna's and are moved by the antenna distances of the vessel's static messages (types 5, 19, 24 part B; DMA
columns A-D) along its heading (:mod:`eadrl.ais.cleaning`); a vessel without them keeps its antenna positions
(:attr:`VesselInfo.centre_offset_m` is then None).

A **replayed** vessel moves along its recorded track exactly; a **controlled** vessel starts where its track
starts, and its preset path is the track simplified to way-points, from its first position to its last, at its
mean speed over ground (track length / time). The scenario clock starts at the window start, so a controlled
vessel must be recorded from then on (within one resampling step).
"""

from __future__ import annotations

import contextlib
import datetime
import lzma
import math
import re
import warnings
import zipfile
import zlib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import yaml
from numpy.typing import NDArray
from pyproj import CRS
from pyproj.exceptions import CRSError
from shapely.geometry import LineString

from eadrl.ais.cleaning import CleaningConfig, ResampledTrack, clean_positions, resample_segment
from eadrl.ais.csv_formats import DIALECTS, CsvDialect, read_csv_mapped, read_dma, read_header, read_marinecadastre
from eadrl.ais.errors import AISFormatError
from eadrl.ais.nmea import TIME_SOURCES, TimeSource, open_nmea, read_nmea
from eadrl.ais.projection import LocalFrame
from eadrl.ais.records import TIME_WINDOW, antenna_offsets, unix_in_window, vessel_static
from eadrl.envs.maritime.scenario import RecordedTrack, Role, Scenario, VesselSpec

AIS_FORMATS: tuple[str, ...] = ("auto", "nmea", "marinecadastre", "dma", "csv")
#: ``format: auto`` looks for NMEA sentences in this many non-blank lines at the start of a file.
SNIFF_LINES = 100
#: suffixes of the compressed AIS files the readers decompress
_COMPRESSED_SUFFIXES = (".gz", ".bz2", ".xz", ".zip", ".zst")
_NMEA_SENTENCE = re.compile(rb"[!$][A-Z]{2}VD[MO],|\$PGHP,")
FILE_ROLES: tuple[Role, ...] = ("controlled", "replayed")
#: default episode length as a multiple of the window (time to finish after a give-way manoeuvre)
DEFAULT_DURATION_FACTOR = 1.2
#: a replayed vessel that does not move gets a 1 m path along its heading (VesselSpec needs one segment)
_STATIONARY_PATH_M = 1.0

_TOP_KEYS = (
    "name", "description", "ais", "time_window", "origin", "crs", "resample_step_s", "simplify_tolerance_m",
    "duration_s", "cleaning", "ego", "vessels",
)  # fmt: skip
_AIS_KEYS = ("path", "format", "on_error", "columns", "sep", "time_format", "speed_scale", "times", "rate_start", "rate_hz")
_NMEA_KEYS = ("times", "rate_start", "rate_hz")
_VESSEL_KEYS = ("name", "mmsi", "role", "length_m", "beam_m")


def _line_map(node: yaml.Node, prefix: str, lines: dict[str, int]) -> None:
    """Record the 1-based line of every key path (``ais.path``, ``vessels[2].mmsi``) of a composed YAML node."""
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            path = f"{prefix}.{key_node.value}" if prefix else str(key_node.value)
            lines[path] = key_node.start_mark.line + 1
            _line_map(value_node, path, lines)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            path = f"{prefix}[{index}]"
            lines[path] = item.start_mark.line + 1
            _line_map(item, path, lines)


class _Keys:
    """Typed access to the parsed YAML, with errors naming the file, line and key."""

    def __init__(self, path: Path, lines: Mapping[str, int]) -> None:
        self.path, self.lines = path, lines

    def error(self, key: str, expected: str, got: object = None) -> AISFormatError:
        line = self.lines.get(key)
        parent = key
        while line is None and ("." in parent or "[" in parent):
            parent = parent[: max(parent.rfind("."), parent.rfind("["))]
            line = self.lines.get(parent)
        return AISFormatError(self.path, key, expected, line=line, got=got)

    def mapping(self, data: Any, key: str, allowed: Iterable[str]) -> dict[str, Any]:
        if not isinstance(data, dict):
            raise self.error(key or "(top level)", "a mapping of keys", type(data).__name__)
        allowed = tuple(allowed)
        unknown = [k for k in data if k not in allowed]
        if unknown:
            name = f"{key}.{unknown[0]}" if key else str(unknown[0])
            raise self.error(name, f"one of the keys {list(allowed)}", unknown[0])
        return data

    def require(self, data: Mapping[str, Any], key: str, prefix: str) -> Any:
        if key not in data or data[key] is None:
            raise self.error(f"{prefix}.{key}" if prefix else key, "a value (required key)", "nothing")
        return data[key]

    def number(self, value: Any, key: str, low: float | None = None, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.error(key, "a finite number", value)
        if positive and value <= 0:
            raise self.error(key, "a number > 0", value)
        if low is not None and value < low:
            raise self.error(key, f"a number >= {low}", value)
        return float(value)

    def text(self, value: Any, key: str, choices: Iterable[str] | None = None) -> str:
        if not isinstance(value, str) or not value:
            raise self.error(key, "a non-empty string", value)
        if choices is not None and value not in tuple(choices):
            raise self.error(key, f"one of {list(choices)}", value)
        return value

    def time(self, value: Any, key: str) -> pd.Timestamp:
        expected = "an ISO 8601 time such as 2022-03-02T02:00:00Z"
        if not isinstance(value, str | datetime.date):  # YAML reads unquoted times as datetimes
            raise self.error(key, expected, value)
        try:
            stamp = pd.Timestamp(value)
        except (TypeError, ValueError) as error:
            raise self.error(key, expected, value) from error
        if pd.isna(stamp):
            raise self.error(key, expected, value)
        return stamp.tz_localize("UTC") if stamp.tzinfo is None else stamp.tz_convert("UTC")


@dataclass(frozen=True)
class AISSource:
    """The AIS file of a scenario and how to read it."""

    path: Path
    format: str
    on_error: Literal["raise", "skip"]
    csv_options: Mapping[str, Any]
    nmea_options: Mapping[str, Any]


@dataclass(frozen=True)
class VesselEntry:
    """One vessel of a scenario file."""

    name: str
    mmsi: int
    role: Role
    length_m: float | None
    beam_m: float | None
    key: str  # "vessels[i]", for error messages


@dataclass(frozen=True)
class ScenarioFile:
    """A validated scenario file (nothing read from the AIS file yet); see the module docstring for the keys."""

    path: Path
    name: str
    description: str
    ais: AISSource
    start: pd.Timestamp
    end: pd.Timestamp
    origin_lat_lon_deg: tuple[float, float] | None
    crs: str | None
    resample_step_s: float
    simplify_tolerance_m: float
    duration_s: float
    cleaning: CleaningConfig
    ego: str
    vessels: tuple[VesselEntry, ...]
    lines: Mapping[str, int]

    def error(self, key: str, expected: str, got: object = None) -> AISFormatError:
        """An error located at ``key`` of this file."""
        return _Keys(self.path, self.lines).error(key, expected, got)


def _parse_yaml(path: Path) -> tuple[Any, dict[str, int]]:
    """The parsed YAML and the line of every key path."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise AISFormatError(path, "file", "a readable scenario file", got=str(error)) from error
    except UnicodeDecodeError as error:
        line = path.read_bytes()[: error.start].count(b"\n") + 1
        raise AISFormatError(
            path, "file", "a UTF-8 text (YAML) scenario file", line=line, got=f"byte 0x{error.object[error.start]:02x}"
        ) from None
    try:
        data = yaml.safe_load(text)
        root = yaml.compose(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        raise AISFormatError(
            path, "YAML", "valid YAML", line=None if mark is None else mark.line + 1, got=str(error).splitlines()[0]
        ) from error
    lines: dict[str, int] = {}
    if root is not None:
        _line_map(root, "", lines)
    return data, lines


def _ais_source(keys: _Keys, data: Mapping[str, Any]) -> AISSource:
    ais = keys.mapping(keys.require(data, "ais", ""), "ais", _AIS_KEYS)
    path = keys.path.parent / keys.text(keys.require(ais, "path", "ais"), "ais.path")
    if not path.is_file():
        raise keys.error("ais.path", "an existing AIS file (relative to the scenario file)", str(path))
    ais_format = keys.text(ais.get("format", "auto"), "ais.format", AIS_FORMATS)
    on_error = keys.text(ais.get("on_error", "raise"), "ais.on_error", ("raise", "skip"))
    csv_options: dict[str, Any] = {k: ais[k] for k in ("columns", "sep", "time_format", "speed_scale") if k in ais}
    if csv_options and ais_format != "csv":
        raise keys.error(f"ais.{next(iter(csv_options))}", "no CSV options unless ais.format is 'csv'", ais_format)
    if ais_format == "csv":
        columns = keys.require(ais, "columns", "ais")
        if not isinstance(columns, dict):
            raise keys.error("ais.columns", "a mapping of schema field -> column name", columns)
        try:
            CsvDialect("ais.columns", columns, **{k: v for k, v in csv_options.items() if k != "columns"})
        except (TypeError, ValueError) as error:
            raise keys.error("ais.columns", "a valid column mapping", str(error)) from error
    nmea_options = _nmea_options(keys, ais, path, ais_format)
    return AISSource(path, ais_format, "skip" if on_error == "skip" else "raise", csv_options, nmea_options)


def _nmea_options(keys: _Keys, ais: Mapping[str, Any], path: Path, ais_format: str) -> dict[str, Any]:
    """``times``, ``rate_start``, ``rate_hz`` of an NMEA source, validated."""
    given = [k for k in _NMEA_KEYS if k in ais]
    if not given:
        return {}
    resolved = detect_format(path) if ais_format == "auto" else ais_format
    if resolved != "nmea":
        raise keys.error(f"ais.{given[0]}", "no times options unless the AIS file is NMEA", f"a {resolved} file")
    times = keys.text(ais.get("times", "line"), "ais.times", TIME_SOURCES)
    rate_keys = [k for k in ("rate_start", "rate_hz") if k in ais]
    if times != "rate":
        if rate_keys:
            raise keys.error(f"ais.{rate_keys[0]}", "no rate_start / rate_hz unless ais.times is 'rate'", times)
        return {"times": times}
    start = keys.time(keys.require(ais, "rate_start", "ais"), "ais.rate_start")
    if not unix_in_window(start.timestamp()):
        raise keys.error("ais.rate_start", f"a time {TIME_WINDOW}", start.isoformat())
    rate_hz = keys.number(keys.require(ais, "rate_hz", "ais"), "ais.rate_hz", positive=True)
    return {"times": times, "rate_start": start, "rate_hz": rate_hz}


def _origin_and_crs(keys: _Keys, data: Mapping[str, Any]) -> tuple[tuple[float, float] | None, str | None]:
    origin: tuple[float, float] | None = None
    if data.get("origin") is not None:
        values = keys.mapping(data["origin"], "origin", ("lat_deg", "lon_deg"))
        lat = keys.number(keys.require(values, "lat_deg", "origin"), "origin.lat_deg")
        lon = keys.number(keys.require(values, "lon_deg", "origin"), "origin.lon_deg")
        if abs(lat) > 90.0 or abs(lon) > 180.0:
            raise keys.error("origin", "lat_deg in [-90, 90] and lon_deg in [-180, 180]", values)
        origin = (lat, lon)
    crs = keys.text(data.get("crs", "auto"), "crs")
    if crs == "auto":
        return origin, None
    try:
        projected = CRS.from_user_input(crs).is_projected
    except CRSError as error:
        raise keys.error("crs", "'auto' or a projected CRS such as EPSG:32648", crs) from error
    if not projected:
        raise keys.error("crs", "'auto' or a projected CRS in metres such as EPSG:32648", crs)
    return origin, crs


def _vessels(keys: _Keys, data: Mapping[str, Any]) -> tuple[VesselEntry, ...]:
    raw = keys.require(data, "vessels", "")
    if not isinstance(raw, list) or not raw:
        raise keys.error("vessels", "a list of at least one vessel", raw)
    vessels = []
    for index, item in enumerate(raw):
        key = f"vessels[{index}]"
        item = keys.mapping(item, key, _VESSEL_KEYS)
        name = keys.text(keys.require(item, "name", key), f"{key}.name")
        mmsi = keys.require(item, "mmsi", key)
        if isinstance(mmsi, bool) or not isinstance(mmsi, int) or not 100_000_000 <= mmsi <= 999_999_999:
            raise keys.error(f"{key}.mmsi", "a 9-digit MMSI", mmsi)
        role: Role = (
            "controlled" if keys.text(item.get("role", "replayed"), f"{key}.role", FILE_ROLES) == "controlled" else "replayed"
        )
        dims = [
            None if item.get(dim) is None else keys.number(item[dim], f"{key}.{dim}", positive=True)
            for dim in ("length_m", "beam_m")
        ]
        vessels.append(VesselEntry(name, mmsi, role, dims[0], dims[1], key))
    for field in ("name", "mmsi"):
        seen: dict[Any, str] = {}
        for vessel in vessels:
            value = getattr(vessel, field)
            if value in seen:
                raise keys.error(f"{vessel.key}.{field}", f"a {field} not used by {seen[value]}", value)
            seen[value] = vessel.key
    return tuple(vessels)


def read_scenario_file(path: str | Path) -> ScenarioFile:
    """Parse and validate a scenario file (the AIS file is only checked to exist).

    :param path: the YAML file
    :return: the validated contents
    :raises AISFormatError: invalid YAML, an unknown or missing key, a value of the wrong type or range
    """
    path = Path(path)
    data, lines = _parse_yaml(path)
    keys = _Keys(path, lines)
    data = keys.mapping(data, "", _TOP_KEYS)
    name = keys.text(keys.require(data, "name", ""), "name")
    description = data.get("description") or ""
    if not isinstance(description, str):
        raise keys.error("description", "a string", description)
    source = _ais_source(keys, data)
    window = keys.mapping(keys.require(data, "time_window", ""), "time_window", ("start", "end"))
    start = keys.time(keys.require(window, "start", "time_window"), "time_window.start")
    end = keys.time(keys.require(window, "end", "time_window"), "time_window.end")
    if end <= start:
        raise keys.error("time_window.end", f"a time after time_window.start ({start.isoformat()})", end.isoformat())
    origin, crs = _origin_and_crs(keys, data)
    step = keys.number(data.get("resample_step_s", 5.0), "resample_step_s", positive=True)
    tolerance = keys.number(data.get("simplify_tolerance_m", 30.0), "simplify_tolerance_m", low=0.0)
    default_duration = DEFAULT_DURATION_FACTOR * (end - start).total_seconds()
    duration = keys.number(data.get("duration_s", default_duration), "duration_s", positive=True)
    cleaning_data = keys.mapping(data.get("cleaning") or {}, "cleaning", CleaningConfig.__dataclass_fields__)
    try:
        cleaning = CleaningConfig(**cleaning_data)
    except (TypeError, ValueError) as error:
        raise keys.error("cleaning", "valid cleaning thresholds", str(error)) from error
    vessels = _vessels(keys, data)
    controlled = [v.name for v in vessels if v.role == "controlled"]
    ego = keys.text(data.get("ego", (controlled or [vessels[0].name])[0]), "ego", [v.name for v in vessels])
    return ScenarioFile(
        path=path,
        name=name,
        description=description,
        ais=source,
        start=start,
        end=end,
        origin_lat_lon_deg=origin,
        crs=crs,
        resample_step_s=step,
        simplify_tolerance_m=tolerance,
        duration_s=duration,
        cleaning=cleaning,
        ego=ego,
        vessels=vessels,
        lines=lines,
    )


def _first_lines(path: Path) -> list[bytes]:
    """The first :data:`SNIFF_LINES` non-blank lines of a file (``.gz`` decompressed), stripped."""
    lines: list[bytes] = []
    with open_nmea(path) as handle:
        for raw in handle:
            if raw.strip():
                lines.append(raw.strip())
            if len(lines) == SNIFF_LINES:
                break
    return lines


def detect_format(path: str | Path) -> str:
    """The AIS format of a file from its content, whatever its name: ``marinecadastre`` or ``dma`` by the CSV header
    (the first non-blank line), else ``nmea`` if one of the first :data:`SNIFF_LINES` non-blank lines holds an AIS
    sentence (``!AIVDM``, any talker, ``VDO`` too) or a Gatehouse ``$PGHP`` wrapper — ``#`` comments may come first.

    :raises AISFormatError: none of the known layouts
    """
    path = Path(path)
    try:
        header = read_header(path)
    except AISFormatError:  # not CSV (or empty): maybe NMEA
        header = []
    if "BaseDateTime" in header or "base_date_time" in header:
        return "marinecadastre"
    if all(column in header for column in DIALECTS["dma"].required_columns()):
        return "dma"
    lines = _first_lines(path)
    if any(_NMEA_SENTENCE.search(line) for line in lines):
        return "nmea"
    raise AISFormatError(
        path,
        "format",
        "NMEA AIS sentences, or a MarineCadastre or DMA CSV header (else set ais.format: csv with ais.columns)",
        line=1,
        got=lines[0][:120].decode("ascii", "replace") if lines else "an empty file",
    )


@contextlib.contextmanager
def _corrupt_compression_located(path: Path) -> Iterator[None]:
    """Raise what a truncated or corrupt compressed file raises while it is read as an :class:`AISFormatError` of it."""
    try:
        yield
    except (EOFError, OSError, zlib.error, lzma.LZMAError, zipfile.BadZipFile) as error:
        # gzip.BadGzipFile and bz2's "Invalid data stream" are OSErrors; a missing file is not a corrupt one.
        if path.suffix not in _COMPRESSED_SUFFIXES or isinstance(error, FileNotFoundError | PermissionError):
            raise
        kind = (
            type(error).__name__
            if type(error).__module__ == "builtins"
            else f"{type(error).__module__}.{type(error).__name__}"
        )
        raise AISFormatError(path, "file", f"a complete, readable {path.suffix} file", got=f"{kind}: {error}") from error


def read_ais(
    path: str | Path,
    format: str = "auto",
    *,
    problems: list[AISFormatError] | None = None,
    times: TimeSource = "line",
    rate_start: str | datetime.datetime | None = None,
    rate_hz: float | None = None,
    **csv_options: Any,
) -> pd.DataFrame:
    """Read an AIS file of any supported format into the record table (:mod:`eadrl.ais.records`).

    :param path: the file
    :param format: one of :data:`AIS_FORMATS`
    :param problems: None raises at the first problem; a list collects them (bad lines left out)
    :param times: NMEA only: where the times of messages without one come from (:func:`~eadrl.ais.nmea.read_nmea`)
    :param rate_start: NMEA with ``times="rate"``: the time of line 1
    :param rate_hz: NMEA with ``times="rate"``: lines per second [Hz]
    :param csv_options: for ``format="csv"``: ``columns`` and optionally ``sep``, ``time_format``, ``speed_scale``
        (:func:`~eadrl.ais.csv_formats.read_csv_mapped`)
    :return: the records
    :raises AISFormatError: a bad line or field, an unknown layout, a truncated or corrupt compressed file
    """
    with _corrupt_compression_located(Path(path)):
        if format not in AIS_FORMATS:
            raise ValueError(f"read_ais format: expected one of {AIS_FORMATS}, got {format!r}")
        if format == "auto":
            format = detect_format(path)
        if format == "nmea":
            return read_nmea(path, problems=problems, times=times, rate_start=rate_start, rate_hz=rate_hz)
        if times != "line" or rate_start is not None or rate_hz is not None:
            raise ValueError(f"read_ais times, rate_start, rate_hz: NMEA files only, got a {format} file ({path})")
        if format == "marinecadastre":
            return read_marinecadastre(path, problems=problems)
        if format == "dma":
            return read_dma(path, problems=problems)
        if "columns" not in csv_options:
            raise ValueError("read_ais format 'csv': expected a 'columns' mapping (schema field -> column name)")
        return read_csv_mapped(path, problems=problems, **csv_options)


@dataclass(frozen=True)
class VesselInfo:
    """Static data of a scenario vessel (from AIS, or the scenario file's overrides).

    ``centre_offset_m`` is where the hull centre lies from the AIS antenna, (forward, starboard) [m], as the tracks
    apply it (a missing component is 0); None where AIS has no antenna distances or ``cleaning.hull_centre`` is off.
    """

    name: str
    mmsi: int
    ais_name: str | None
    ship_type: int | None
    length_m: float | None
    beam_m: float | None
    centre_offset_m: tuple[float, float] | None = None


@dataclass(frozen=True)
class Replay:
    """A scenario file read with its AIS data: one recorded track per vessel on the scenario clock.

    :param spec: the scenario file
    :param frame: the local frame of the tracks
    :param tracks: vessel name -> its resampled, cleaned track (every vessel, whatever its role)
    :param info: vessel name -> static data
    """

    spec: ScenarioFile
    frame: LocalFrame
    tracks: Mapping[str, ResampledTrack]
    info: Mapping[str, VesselInfo]

    def recorded_track(self, name: str) -> RecordedTrack:
        """The track of vessel ``name`` as the simulator replays it."""
        track = self.tracks[name]
        return RecordedTrack(track.time_s, track.position_m, track.heading_rad, track.speed_m_s)

    def preset_path_m(self, name: str) -> NDArray[np.float64]:
        """(K, 2) way-points: the vessel's track simplified (shapely, ``simplify_tolerance_m``), first to last fix."""
        position = self.tracks[name].position_m
        line = LineString(position).simplify(self.spec.simplify_tolerance_m, preserve_topology=False)
        points = np.asarray(line.coords, dtype=np.float64)
        keep = np.ones(len(points), dtype=bool)
        keep[1:] = np.hypot(*np.diff(points, axis=0).T) > 0.0
        return points[keep]

    def scenario(self, controlled: Iterable[str] | None = None) -> Scenario:
        """The scenario, with the file's roles or with ``controlled`` (names) controlled and the rest replayed.

        :param controlled: names of the vessels to control, or None for the roles in the file
        :raises AISFormatError: a controlled vessel that is not recorded from the window start or does not move
        :raises ValueError: an unknown name in ``controlled``
        """
        spec = self.spec
        names = [v.name for v in spec.vessels]
        if controlled is None:
            roles = {v.name: v.role for v in spec.vessels}
        else:
            chosen = list(controlled)
            unknown = [n for n in chosen if n not in names]
            if unknown or not chosen:
                raise ValueError(f"controlled: expected names among {names}, got {chosen}")
            roles = {n: ("controlled" if n in chosen else "replayed") for n in names}
        vessels = []
        for entry in spec.vessels:
            track = self.tracks[entry.name]
            info = self.info[entry.name]
            distance = float(np.hypot(*np.diff(track.position_m, axis=0).T).sum())
            span = float(track.time_s[-1] - track.time_s[0])
            speed = distance / span
            path = self.preset_path_m(entry.name)
            role = roles[entry.name]
            if role == "controlled":
                if track.time_s[0] > spec.resample_step_s + 1e-9:
                    raise spec.error(
                        f"{entry.key}.role",
                        f"a controlled vessel recorded from the window start {spec.start.isoformat()} (it starts at t = 0)",
                        f"first position {track.time_s[0]:.0f} s later",
                    )
                if len(path) < 2 or speed < 0.1:
                    raise spec.error(
                        f"{entry.key}.role",
                        "a controlled vessel that moves (it needs a preset path)",
                        f"{distance:.1f} m moved",
                    )
            elif len(path) < 2:
                heading = float(track.heading_rad[0])
                path = np.stack((path[0], path[0] + _STATIONARY_PATH_M * np.array([math.cos(heading), math.sin(heading)])))
            vessels.append(
                VesselSpec(
                    name=entry.name,
                    waypoints_m=path,
                    speed_m_s=max(speed, 0.1),
                    role=role,
                    length_m=info.length_m,
                    beam_m=info.beam_m,
                    track=self.recorded_track(entry.name) if role == "replayed" else None,
                )
            )
        return Scenario(name=spec.name, vessels=tuple(vessels), duration_s=spec.duration_s, description=spec.description)

    def closest_approach(self, step_s: float | None = None) -> tuple[str, str, float, float]:
        """The closest approach of the recorded tracks: (vessel, vessel, time [s], centre distance [m]).

        :param step_s: the time grid to check on; None = the resampling step
        """
        step = self.spec.resample_step_s if step_s is None else step_s
        end = max(float(t.time_s[-1]) for t in self.tracks.values())
        times = np.arange(0.0, end + 1e-9, step)
        names = list(self.tracks)
        position = np.full((len(names), len(times), 2), np.nan)
        for k, name in enumerate(names):
            recorded = self.recorded_track(name)
            xy, _, _, inside = recorded.sample(times)
            position[k, inside] = xy[inside]
        distance = np.hypot(*(position[:, None] - position[None, :]).transpose(3, 0, 1, 2))
        distance[np.isnan(distance)] = np.inf
        distance[np.arange(len(names)), np.arange(len(names))] = np.inf
        i, j, t = np.unravel_index(np.argmin(distance), distance.shape)
        return names[i], names[j], float(times[t]), float(distance[i, j, t])


def load_replay(path: str | Path) -> Replay:
    """Read a scenario file and its AIS data: clean, project and resample every vessel's track.

    :param path: the scenario file
    :return: the tracks and static data, ready to build scenarios (:meth:`Replay.scenario`)
    :raises AISFormatError: problems in the scenario file or the AIS file (named with line and field), an MMSI not in
        the AIS file, no positions of the selected vessels in the time window
    """
    spec = read_scenario_file(path)
    source = spec.ais
    problems: list[AISFormatError] | None = [] if source.on_error == "skip" else None
    records = read_ais(source.path, source.format, problems=problems, **source.nmea_options, **source.csv_options)
    if problems:
        warnings.warn(
            f"{source.path}: {len(problems)} broken line(s) left out (ais.on_error: skip); first: {problems[0]}", stacklevel=2
        )
    present = set(np.unique(records["mmsi"].to_numpy()).tolist())
    for entry in spec.vessels:
        if entry.mmsi not in present:
            raise spec.error(
                f"{entry.key}.mmsi",
                f"an MMSI present in {source.path.name} (it has {len(present)}, e.g. {sorted(present)[:5]})",
                entry.mmsi,
            )
    wanted = records[records["mmsi"].isin([v.mmsi for v in spec.vessels])]
    has_position = wanted["lat"].notna() & wanted["lon"].notna()
    in_window = has_position & (wanted["time"] >= spec.start) & (wanted["time"] <= spec.end)
    if not in_window.any():
        times = wanted.loc[has_position, "time"]
        got = "no positions" if times.empty else f"positions from {times.min().isoformat()} to {times.max().isoformat()}"
        raise AISFormatError(
            source.path,
            "time",
            f"positions of the scenario's vessels between {spec.start.isoformat()} and {spec.end.isoformat()} "
            f"(time_window of {spec.path.name})",
            got=got,
        )
    window_rows = wanted[in_window]
    lat, lon = window_rows["lat"].to_numpy(), window_rows["lon"].to_numpy()
    origin = spec.origin_lat_lon_deg or (0.5 * (lat.min() + lat.max()), 0.5 * (lon.min() + lon.max()))
    frame = LocalFrame(origin[0], origin[1], spec.crs)
    frame.warn_if_misfit(lat, lon, source=f"{spec.path}: crs{'' if spec.crs else ' auto'}")
    cleaned = clean_positions(wanted, frame, spec.cleaning)
    static = vessel_static(records)
    offsets = antenna_offsets(wanted)
    tracks: dict[str, ResampledTrack] = {}
    info: dict[str, VesselInfo] = {}
    for entry in spec.vessels:
        tracks[entry.name] = _vessel_track(spec, entry, cleaned, frame)
        row: dict[str, Any] = {column: static.at[entry.mmsi, column] for column in ("name", "ship_type", "length_m", "beam_m")}
        centre = offsets.loc[entry.mmsi, ["forward_m", "starboard_m"]].to_numpy(np.float64)
        known = spec.cleaning.hull_centre and bool(np.isfinite(centre).any())
        info[entry.name] = VesselInfo(
            name=entry.name,
            mmsi=entry.mmsi,
            ais_name=None if pd.isna(row["name"]) else str(row["name"]),
            ship_type=None if pd.isna(row["ship_type"]) else int(row["ship_type"]),
            length_m=entry.length_m if entry.length_m is not None else _optional(row["length_m"]),
            beam_m=entry.beam_m if entry.beam_m is not None else _optional(row["beam_m"]),
            centre_offset_m=(float(np.nan_to_num(centre[0])), float(np.nan_to_num(centre[1]))) if known else None,
        )
    return Replay(spec=spec, frame=frame, tracks=tracks, info=info)


def _optional(value: Any) -> float | None:
    return None if pd.isna(value) else float(value)


def _vessel_track(spec: ScenarioFile, entry: VesselEntry, cleaned: pd.DataFrame, frame: LocalFrame) -> ResampledTrack:
    """The resampled track of one vessel: its longest cleaned segment inside the window."""
    rows = cleaned[cleaned["mmsi"] == entry.mmsi]
    candidates = []
    for _, segment in rows.groupby("segment", sort=True):
        track = resample_segment(segment, spec.start, spec.resample_step_s, frame, end=spec.end)
        if track is not None:
            candidates.append(track)
    if not candidates:
        raise spec.error(
            f"{entry.key}.mmsi",
            f"a vessel with at least two cleaned positions {spec.resample_step_s:g} s apart inside the time window",
            f"{len(rows)} cleaned position(s) of MMSI {entry.mmsi} in {spec.ais.path.name}",
        )
    best = max(candidates, key=lambda t: t.time_s[-1] - t.time_s[0])
    if len(candidates) > 1:
        warnings.warn(
            f"{spec.path}: {entry.key} (MMSI {entry.mmsi}) has {len(candidates)} track segments in the window (gaps over "
            f"{spec.cleaning.max_gap_s:g} s or position jumps); replaying the longest, "
            f"{best.time_s[0]:.0f}-{best.time_s[-1]:.0f} s",
            stacklevel=3,
        )
    return best


def load_scenario(path: str | Path, controlled: Iterable[str] | None = None) -> Scenario:
    """Build the :class:`Scenario` of a scenario file (see :meth:`Replay.scenario` for ``controlled``)."""
    return load_replay(path).scenario(controlled)
