"""Readers of the AIS CSV exports users have: MarineCadastre (legacy and 2024+), the Danish Maritime Authority, and
any CSV through a column mapping.

Headers and conventions (project reference §12.5):

* **MarineCadastre legacy** daily files (US, 2015-2023): ``MMSI,BaseDateTime,LAT,LON,SOG,COG,Heading,VesselName,
  IMO,CallSign,VesselType,Status,Length,Width,Draft,Cargo[,TransceiverClass]``, ``BaseDateTime`` naive ISO 8601
  in UTC.
* **MarineCadastre 2024+** ("csv2"): snake case, ``mmsi,base_date_time,longitude,latitude,sog,cog,heading,
  vessel_name,imo,call_sign,vessel_type,status,length,width,draft,cargo,transceiver`` — longitude *before*
  latitude, so columns are always taken by name.
* **DMA**: ``# Timestamp,Type of mobile,MMSI,Latitude,Longitude,Navigational status,ROT,SOG,COG,Heading,IMO,
  Callsign,Name,Ship type,...,Width,Length,...``; day-first times ``31/12/2015 23:59:59``; navigational status
  and ship type as text. Only rows whose ``Type of mobile`` is a vessel (``Class A``, ``Class B``) are kept. The
  antenna distances ``A, B, C, D`` (ITU order: to bow, stern, port, starboard) are read when the header has them.

MarineCadastre files carry the length and width only, not where the antenna sits: their positions stay antenna
positions (:func:`eadrl.ais.cleaning.clean_positions` counts them as not shifted). A mapped CSV may map the fields
``to_bow_m``, ``to_stern_m``, ``to_port_m``, ``to_starboard_m``.

Compressed files (``.zip``, ``.gz``, ``.bz2``, ``.xz``; ``.zst`` with the ``zstandard`` package) are read
through pandas' compression inference. A file line is reported for every problem: data row ``i`` (0-based) is
line ``i + 2``, the header being line 1 (files without blank lines or quoted line breaks).

Checked on every row (a problem names the file, line and column): numbers parse; the MMSI is an integer of at most
9 digits (1 to 999 999 999: leading zeros are part of the code, e.g. base station ``002190047``; the cleaning keeps
vessels' 9-digit MMSIs only); a numeric navigational status is 0-15; the time parses and lies in the window of
:mod:`eadrl.ais.records` (2000-01-01 to 2100-01-01 UTC). A file pandas cannot parse at all (an unclosed quote
swallows the rest of the file; bytes that are not UTF-8) raises :class:`~eadrl.ais.errors.AISFormatError` with the
line, even when problems are collected.
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import re
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from eadrl.ais.errors import AISFormatError
from eadrl.ais.records import (
    EARLIEST_UNIX_S,
    LATEST_UNIX_S,
    RECORD_COLUMNS,
    TIME_WINDOW,
    build_records,
    mask_sentinels,
    times_in_window,
)

#: Schema fields a CSV column can map to (see :mod:`eadrl.ais.records`).
CSV_FIELDS: tuple[str, ...] = (
    "mmsi", "time", "lat", "lon", "sog_kn", "cog_deg", "heading_deg", "nav_status", "name", "ship_type", "length_m", "beam_m",
    "to_bow_m", "to_stern_m", "to_port_m", "to_starboard_m",
)  # fmt: skip
REQUIRED_FIELDS: tuple[str, ...] = ("mmsi", "time", "lat", "lon")
#: Time formats besides strftime patterns: ISO 8601 (naive = UTC), Unix seconds, Unix milliseconds.
SPECIAL_TIME_FORMATS: tuple[str, ...] = ("ISO8601", "unix_s", "unix_ms")
#: The largest MMSI (9 digits).
MAX_MMSI = 999_999_999
#: Navigational status codes 0-15 (ITU-R M.1371; 15 = not defined).
MAX_NAV_STATUS = 15
# pandas' message of an unclosed quote; its "row" counts file lines from 0. (With ``usecols``, as here, pandas
# tolerates lines with extra fields; its other parser errors name no line.)
_UNCLOSED_QUOTE = re.compile(r"EOF inside string starting at row (\d+)")
_OPENERS: dict[str, Callable[..., Any]] = {".gz": gzip.open, ".bz2": bz2.open, ".xz": lzma.open}

# DMA navigational status texts (ITU-R M.1371 codes); compared lower-case with non-letters removed. Spelling
# variants of real exports are included; "Unknown value" / "Undefined" mean "not available".
_DMA_NAV_STATUS: dict[str, int | None] = {
    "under way using engine": 0,
    "at anchor": 1,
    "not under command": 2,
    "restricted maneuverability": 3,
    "restricted manoeuverability": 3,
    "restricted manoeuvrability": 3,
    "constrained by her draught": 4,
    "moored": 5,
    "aground": 6,
    "engaged in fishing": 7,
    "under way sailing": 8,
    "reserved for future amendment hsc": 9,
    "reserved for future amendment wig": 10,
    "power driven vessel towing astern": 11,
    "power driven vessel pushing ahead or towing alongside": 12,
    "reserved for future use": 13,
    "ais sart active mob ais epirb ais": 14,
    "ais sart": 14,
    "unknown value": None,
    "unknown": None,
    "undefined": None,
}
# DMA ship type texts -> the first ITU code of the group (ITU-R M.1371 Table 53).
_DMA_SHIP_TYPE: dict[str, int | None] = {
    "wig": 20, "fishing": 30, "towing": 31, "towing long wide": 32, "dredging": 33, "diving": 34, "military": 35,
    "sailing": 36, "pleasure": 37, "hsc": 40, "passenger": 60, "cargo": 70, "tanker": 80, "other": 90, "pilot": 50,
    "sar": 51, "tug": 52, "port tender": 53, "anti pollution": 54, "law enforcement": 55, "medical": 58,
    "not party to conflict": 59, "spare 1": None, "spare 2": None, "reserved": None, "undefined": None,
}  # fmt: skip


def _normalise_text(text: str) -> str:
    return " ".join(re.sub(r"[^a-z0-9]+", " ", text.lower()).split())


@dataclass(frozen=True)
class CsvDialect:
    """How the columns of one CSV layout map onto the record table.

    :param name: the dialect's name (in error messages)
    :param columns: schema field (:data:`CSV_FIELDS`) -> column name in the file; must include
        :data:`REQUIRED_FIELDS`; every mapped column must be in the header
    :param sep: field separator
    :param time_format: ``"ISO8601"``, ``"unix_s"``, ``"unix_ms"`` or a strftime pattern (e.g. ``"%d/%m/%Y
        %H:%M:%S"``); times without a zone are UTC
    :param speed_scale: factor from the file's speed unit to knots (0.1 for "knots x 10" exports)
    :param text_codes: fields given as text (``"nav_status"``, ``"ship_type"``: DMA words)
    :param vessel_column: a column whose value must start with ``vessel_prefix`` for the row to be kept
        (DMA ``Type of mobile``), or None
    :param vessel_prefix: see ``vessel_column``
    :param optional: fields whose columns may be absent from the header (then all missing)
    """

    name: str
    columns: Mapping[str, str]
    sep: str = ","
    time_format: str = "ISO8601"
    speed_scale: float = 1.0
    text_codes: tuple[str, ...] = ()
    vessel_column: str | None = None
    vessel_prefix: str = "Class"
    optional: tuple[str, ...] = ()
    _numeric: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.columns) - set(CSV_FIELDS))
        if unknown:
            raise ValueError(f"CsvDialect {self.name!r}: unknown field(s) {unknown}; valid: {', '.join(CSV_FIELDS)}")
        missing = [f for f in REQUIRED_FIELDS if f not in self.columns]
        if missing:
            raise ValueError(f"CsvDialect {self.name!r}: columns for {missing} are required")
        if not all(isinstance(c, str) and c for c in self.columns.values()):
            raise ValueError(f"CsvDialect {self.name!r}: column names must be non-empty strings, got {dict(self.columns)}")
        if not (np.isfinite(self.speed_scale) and self.speed_scale > 0.0):
            raise ValueError(f"CsvDialect {self.name!r}: speed_scale must be > 0, got {self.speed_scale}")
        bad_optional = sorted(set(self.optional) - (set(self.columns) - set(REQUIRED_FIELDS)))
        if bad_optional:
            raise ValueError(f"CsvDialect {self.name!r}: optional fields must be mapped and not required, got {bad_optional}")
        bad_text = sorted(set(self.text_codes) - {"nav_status", "ship_type"})
        if bad_text:
            raise ValueError(f"CsvDialect {self.name!r}: text_codes may hold 'nav_status' and 'ship_type', got {bad_text}")
        numeric = tuple(f for f in self.columns if f not in ("time", "name", *self.text_codes))
        object.__setattr__(self, "_numeric", numeric)

    def required_columns(self) -> list[str]:
        """The column names the header must have (the mapped ones that are not optional)."""
        return [column for name, column in self.columns.items() if name not in self.optional]

    def time_expected(self) -> str:
        what = {
            "ISO8601": "an ISO 8601 time such as 2022-03-02T02:00:00",
            "unix_s": "Unix seconds",
            "unix_ms": "Unix milliseconds",
        }.get(self.time_format, f"a time in the format {self.time_format!r}")
        return f"{what}, {TIME_WINDOW}"


MARINECADASTRE = CsvDialect(
    "marinecadastre",
    {
        "mmsi": "MMSI", "time": "BaseDateTime", "lat": "LAT", "lon": "LON", "sog_kn": "SOG", "cog_deg": "COG",
        "heading_deg": "Heading", "name": "VesselName", "ship_type": "VesselType", "nav_status": "Status",
        "length_m": "Length", "beam_m": "Width",
    },
)  # fmt: skip
MARINECADASTRE_2024 = CsvDialect(
    "marinecadastre_2024",
    {
        "mmsi": "mmsi", "time": "base_date_time", "lat": "latitude", "lon": "longitude", "sog_kn": "sog",
        "cog_deg": "cog", "heading_deg": "heading", "name": "vessel_name", "ship_type": "vessel_type",
        "nav_status": "status", "length_m": "length", "beam_m": "width",
    },
)  # fmt: skip
DMA = CsvDialect(
    "dma",
    {
        "time": "# Timestamp", "mmsi": "MMSI", "lat": "Latitude", "lon": "Longitude", "nav_status": "Navigational status",
        "sog_kn": "SOG", "cog_deg": "COG", "heading_deg": "Heading", "name": "Name", "ship_type": "Ship type",
        "length_m": "Length", "beam_m": "Width", "to_bow_m": "A", "to_stern_m": "B", "to_port_m": "C",
        "to_starboard_m": "D",
    },
    time_format="%d/%m/%Y %H:%M:%S",
    text_codes=("nav_status", "ship_type"),
    vessel_column="Type of mobile",
    optional=("to_bow_m", "to_stern_m", "to_port_m", "to_starboard_m"),
)  # fmt: skip
#: The named dialects, by name.
DIALECTS: dict[str, CsvDialect] = {d.name: d for d in (MARINECADASTRE, MARINECADASTRE_2024, DMA)}


class _Problems:
    """Raise at the first problem, or collect them (``problems`` list) and drop the bad rows."""

    def __init__(self, path: Path, problems: list[AISFormatError] | None) -> None:
        self.path, self.problems = path, problems

    def report(self, field: str, expected: str, rows: np.ndarray, values: np.ndarray) -> None:
        for row, value in zip(rows.tolist(), values.tolist(), strict=True):
            error = AISFormatError(self.path, field, expected, line=row + 2, got=value)
            if self.problems is None:
                raise error
            self.problems.append(error)

    def flag(self, table: pd.DataFrame, column: str, expected: str, wrong: np.ndarray, bad: np.ndarray) -> None:
        """Report the rows ``wrong`` and not yet ``bad`` (their cells as read), and mark them bad."""
        wrong = wrong & ~bad
        if wrong.any():
            rows = np.flatnonzero(wrong)
            self.report(column, expected, rows, table[column].to_numpy()[rows])
            bad |= wrong


def _integers(values: NDArray[np.float64], low: int, high: int) -> NDArray[np.bool_]:
    """Whether each value is a whole number from ``low`` to ``high`` (False for NaN)."""
    return (values == np.round(values)) & (values >= low) & (values <= high)


def _undecodable_line(path: Path) -> int | None:
    """The 1-based line of the first bytes that are not UTF-8 (None for ``.zip`` / ``.zst`` files)."""
    if path.suffix in (".zip", ".zst"):
        return None
    opener = _OPENERS.get(path.suffix, Path.open)
    with opener(path, "rb") as handle:
        for number, raw in enumerate(handle, start=1):
            try:
                raw.decode("utf-8")
            except UnicodeDecodeError:
                return number
    return None


def _read_csv(path: Path, **kwargs: Any) -> pd.DataFrame:
    """``pandas.read_csv`` with its parser errors raised as :class:`AISFormatError` naming the file line."""
    try:
        return pd.read_csv(path, **kwargs)
    except pd.errors.ParserError as error:
        got = str(error).removeprefix("Error tokenizing data. C error: ").strip()
        found = _UNCLOSED_QUOTE.search(got)
        line = None if found is None else int(found.group(1)) + 1
        if found is not None:
            got = "a quote never closed (the file ends inside the field)"
        raise AISFormatError(path, "CSV", "well-formed CSV, every quote closed on its line", line=line, got=got) from error
    except UnicodeDecodeError as error:
        raise AISFormatError(path, "encoding", "UTF-8 text", line=_undecodable_line(path), got=str(error)) from error


def read_header(path: str | Path, sep: str = ",") -> list[str]:
    """The column names of a CSV file (stripped of surrounding spaces)."""
    try:
        header = _read_csv(Path(path), sep=sep, nrows=0, skipinitialspace=True)
    except pd.errors.EmptyDataError as error:
        raise AISFormatError(path, "header", "a CSV header line", line=1, got="an empty file") from error
    return [str(c).strip() for c in header.columns]


def _read_columns(path: Path, dialect: CsvDialect, usecols: list[str]) -> pd.DataFrame:
    """The used columns, numeric ones typed when they all parse, else everything as text."""
    kwargs: dict[str, Any] = {"sep": dialect.sep, "usecols": usecols, "skipinitialspace": True, "compression": "infer"}
    numeric_columns = {dialect.columns[f] for f in dialect._numeric}
    try:
        dtypes = {c: ("float64" if c in numeric_columns else "object") for c in usecols}
        return _read_csv(path, dtype=dtypes, **kwargs)
    except AISFormatError:
        raise
    except ValueError:  # a numeric column with text in it: read as text, cells checked by _numbers
        return _read_csv(path, dtype=str, keep_default_na=False, **kwargs)


def _numbers(table: pd.DataFrame, column: str, field: str, report: _Problems, bad: np.ndarray) -> np.ndarray:
    """A column as floats; unparsable cells are reported and flagged in ``bad`` (NaN)."""
    values = table[column]
    if values.dtype == np.float64:
        return values.to_numpy(dtype=np.float64, copy=True)
    text = values.astype(str).str.strip()
    numbers = pd.to_numeric(text, errors="coerce").to_numpy(dtype=np.float64)
    wrong = np.isnan(numbers) & (text != "").to_numpy() & ~text.str.lower().isin(["nan", "na", "n/a"]).to_numpy()
    if wrong.any():
        rows = np.flatnonzero(wrong)
        report.report(column, f"a number ({field})", rows, text.to_numpy()[rows])
        bad |= wrong
    return numbers


def _times(table: pd.DataFrame, dialect: CsvDialect, report: _Problems, bad: np.ndarray) -> pd.DatetimeIndex:
    """The time column; cells that do not parse or lie outside the accepted window are reported (NaT)."""
    column = dialect.columns["time"]
    text = table[column].fillna("").astype(str)
    if dialect.time_format in ("unix_s", "unix_ms"):
        numbers: NDArray[np.float64] = pd.to_numeric(text, errors="coerce").to_numpy(dtype=np.float64)
        unit: Literal["s", "ms"] = "s" if dialect.time_format == "unix_s" else "ms"
        seconds = numbers if unit == "s" else numbers / 1000.0
        inside = (seconds >= EARLIEST_UNIX_S) & (seconds < LATEST_UNIX_S)  # NaN and inf outside: no overflow
        times = pd.DatetimeIndex(pd.to_datetime(np.where(inside, numbers, np.nan), unit=unit, utc=True))
    else:
        times = pd.DatetimeIndex(pd.to_datetime(text, format=dialect.time_format, errors="coerce", utc=True))
    wrong = ~times_in_window(times)
    if wrong.any():
        rows = np.flatnonzero(wrong)
        report.report(column, dialect.time_expected(), rows, text.to_numpy()[rows])
        bad |= wrong
    return times


def _text_codes(table: pd.DataFrame, column: str, lookup: Mapping[str, int | None], path: Path) -> np.ndarray:
    """Codes of a text column (DMA words); unknown words become missing with one warning."""
    inverse, uniques = pd.factorize(table[column].fillna("").astype(str))
    codes = np.full(len(uniques), np.nan)
    unknown = []
    for k, word in enumerate(uniques.tolist()):
        key = _normalise_text(word)
        if key in lookup:
            value = lookup[key]
            codes[k] = np.nan if value is None else float(value)
        elif key:
            unknown.append(word)
    if unknown:
        warnings.warn(
            f"{path}: {column}: unknown text value(s) {unknown[:5]} read as missing; expected one of {sorted(lookup)}",
            stacklevel=3,
        )
    return codes[inverse]


def read_csv_dialect(path: str | Path, dialect: CsvDialect, *, problems: list[AISFormatError] | None = None) -> pd.DataFrame:
    """Read a CSV file of the given dialect into the record table (:mod:`eadrl.ais.records`).

    :param path: the file
    :param dialect: the column layout
    :param problems: None (default) raises at the first problem; a list collects every problem instead and the
        bad rows are left out
    :return: the records, in file order (non-vessel rows of dialects with a ``vessel_column`` left out)
    :raises AISFormatError: a missing column (line 1), a cell that is not a number, a time that does not parse or
        lies outside 2000-2100, a missing MMSI or one that is not an integer of at most 9 digits, a navigational
        status outside 0-15, a file pandas cannot parse (raised even when problems are collected)
    """
    path = Path(path)
    header = read_header(path, dialect.sep)
    wanted = {name: c for name, c in dialect.columns.items() if name not in dialect.optional or c in header}
    extra = [dialect.vessel_column] if dialect.vessel_column else []
    required = [*dialect.required_columns(), *extra]
    missing = [c for c in required if c not in header]
    if missing:
        raise AISFormatError(
            path,
            ", ".join(missing),
            f"the {dialect.name} header with columns {required} (separator {dialect.sep!r})",
            line=1,
            got=header,
        )
    table = _read_columns(path, dialect, sorted({*wanted.values(), *extra}))
    report = _Problems(path, problems)
    n = len(table)
    bad = np.zeros(n, dtype=bool)
    columns: dict[str, Any] = {}
    for name in (f for f in dialect._numeric if f in wanted):
        columns[name] = _numbers(table, wanted[name], name, report, bad)
    mmsi = columns.pop("mmsi")
    report.flag(
        table, wanted["mmsi"], "an integer MMSI of at most 9 digits (1 to 999999999)", ~_integers(mmsi, 1, MAX_MMSI), bad
    )
    if "nav_status" in columns:  # a numeric status (text codes are read below)
        status = columns["nav_status"]
        wrong = ~np.isnan(status) & ~_integers(status, 0, MAX_NAV_STATUS)
        report.flag(table, wanted["nav_status"], "a navigational status 0-15 (ITU-R M.1371) or blank", wrong, bad)
    times = _times(table, dialect, report, bad)
    for name, lookup in (("nav_status", _DMA_NAV_STATUS), ("ship_type", _DMA_SHIP_TYPE)):
        if name in dialect.text_codes and name in wanted:
            columns[name] = _text_codes(table, wanted[name], lookup, path)
    if "name" in wanted:
        codes, uniques = pd.factorize(table[wanted["name"]], use_na_sentinel=True)
        cleaned = np.array([str(u).strip(" @") or None for u in uniques] + [None], dtype=object)
        columns["name"] = cleaned[codes]  # the sentinel -1 picks the trailing None
    if "sog_kn" in columns and dialect.speed_scale != 1.0:
        columns["sog_kn"] = columns["sog_kn"] * dialect.speed_scale
    keep = ~bad
    if dialect.vessel_column:
        keep &= table[dialect.vessel_column].fillna("").astype(str).str.startswith(dialect.vessel_prefix).to_numpy()
    columns = {name: value[keep] for name, value in columns.items()}
    mask_sentinels(columns)
    columns["mmsi"] = mmsi[keep].astype(np.int64)
    columns["time"] = times[keep]
    columns["line"] = np.flatnonzero(keep) + 2
    return build_records({k: v for k, v in columns.items() if k in RECORD_COLUMNS}, path)


def read_marinecadastre(path: str | Path, *, problems: list[AISFormatError] | None = None) -> pd.DataFrame:
    """Read a MarineCadastre CSV, legacy (``MMSI,BaseDateTime,...``) or 2024+ (``mmsi,base_date_time,...``) header."""
    header = read_header(path)
    dialect = MARINECADASTRE_2024 if "base_date_time" in header else MARINECADASTRE
    return read_csv_dialect(path, dialect, problems=problems)


def read_dma(path: str | Path, *, problems: list[AISFormatError] | None = None) -> pd.DataFrame:
    """Read a Danish Maritime Authority CSV (day-first times, text status and ship type)."""
    return read_csv_dialect(path, DMA, problems=problems)


def read_csv_mapped(
    path: str | Path,
    columns: Mapping[str, str],
    *,
    sep: str = ",",
    time_format: str = "ISO8601",
    speed_scale: float = 1.0,
    problems: list[AISFormatError] | None = None,
) -> pd.DataFrame:
    """Read any AIS CSV through a column mapping.

    Example, a ``;`` export with speed in knots x 10::

        read_csv_mapped("ais.csv", {"mmsi": "MMSI", "time": "TIMESTAMP_UTC", "lat": "LAT", "lon": "LON",
                                    "sog_kn": "SPEED_KNOTSX10", "heading_deg": "HEADING"}, sep=";", speed_scale=0.1)

    :param path: the file
    :param columns: schema field -> column name (:class:`CsvDialect`)
    :param sep: field separator
    :param time_format: see :class:`CsvDialect`
    :param speed_scale: factor from the file's speed unit to knots
    :param problems: see :func:`read_csv_dialect`
    :return: the records
    """
    dialect = CsvDialect("mapped", dict(columns), sep=sep, time_format=time_format, speed_scale=speed_scale)
    return read_csv_dialect(path, dialect, problems=problems)
