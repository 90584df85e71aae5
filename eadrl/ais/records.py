"""The common AIS record table that every reader returns.

One row per decoded message (NMEA) or per data row (CSV). Position reports fill the kinematic columns, static
messages (AIS types 5 and 24) the static columns, and rows that carry both (type 19, CSV exports) fill both. A
value that is "not available" in AIS (heading 511, COG 360, SOG 102.3, lat 91, lon 181, nav status 15, ship type
0, zero dimensions, an empty name) is a *missing* value here — NaN in float columns, ``<NA>`` in the nullable
integer and string columns — never a number.

Schema (:data:`RECORD_DTYPES`, in this column order):

================== ======================= ===================================================================
column             dtype                   meaning
================== ======================= ===================================================================
``mmsi``           int64                   Maritime Mobile Service Identity
``time``           datetime64[ns, UTC]     time of the message (receiver time for NMEA)
``lat``            float64                 latitude, WGS 84 [deg], NaN if missing
``lon``            float64                 longitude, WGS 84 [deg], NaN if missing
``sog_kn``         float64                 speed over ground [kn], NaN if missing
``cog_deg``        float64                 course over ground, clockwise from true north [deg], NaN if missing
``heading_deg``    float64                 true heading [deg], NaN if missing
``nav_status``     Int8                    navigational status 0-14 (ITU-R M.1371), <NA> if missing/undefined
``name``           string                  vessel name, <NA> if missing (pandas ``StringDtype``)
``ship_type``      Int16                   ITU ship and cargo type 1-99 (exports may carry larger codes), or <NA>
``length_m``       float64                 length overall (bow + stern distances) [m], NaN if missing
``beam_m``         float64                 beam (port + starboard distances) [m], NaN if missing
``to_bow_m``       float64                 distance from the position antenna to the bow [m], NaN if missing (0 in AIS)
``to_stern_m``     float64                 distance from the antenna to the stern [m], NaN if missing
``to_port_m``      float64                 distance from the antenna to the port side [m], NaN if missing
``to_starboard_m`` float64                 distance from the antenna to the starboard side [m], NaN if missing
``msg_type``       Int8                    AIS message type (NMEA), <NA> for CSV rows
``source``         category                the file the row came from
``line``           int64                   1-based line of that file (CSV: the header is line 1)
================== ======================= ===================================================================

Every reader accepts times from :data:`EARLIEST_TIME` (2000-01-01) to :data:`LATEST_TIME` (2100-01-01) UTC only: AIS
began in 2000 (ITU-R M.1371-1), and a time outside the window, or not finite (``inf``, ``1e30``), is a corrupt
field — a problem of its line (:class:`~eadrl.ais.errors.AISFormatError`), never a record, whatever pandas could
represent (datetime64[ns] spans 1677-2262 only).

The reported position is the antenna's (the GNSS reference point), not the hull centre's; the four antenna
distances (AIS types 5, 19 and 24 part B, the DMA columns A-D, any CSV column mapped to them) place it on the hull.
:func:`antenna_offsets` turns them into the hull centre's offset from the antenna, which
:func:`~eadrl.ais.cleaning.clean_positions` applies.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

#: Column dtypes of the record table, in column order.
RECORD_DTYPES: dict[str, str] = {
    "mmsi": "int64",
    "time": "datetime64[ns, UTC]",
    "lat": "float64",
    "lon": "float64",
    "sog_kn": "float64",
    "cog_deg": "float64",
    "heading_deg": "float64",
    "nav_status": "Int8",
    "name": "string",
    "ship_type": "Int16",
    "length_m": "float64",
    "beam_m": "float64",
    "to_bow_m": "float64",
    "to_stern_m": "float64",
    "to_port_m": "float64",
    "to_starboard_m": "float64",
    "msg_type": "Int8",
    "source": "category",
    "line": "int64",
}
RECORD_COLUMNS: tuple[str, ...] = tuple(RECORD_DTYPES)
_NULLABLE_INTS: dict[str, pd.api.extensions.ExtensionDtype] = {"Int8": pd.Int8Dtype(), "Int16": pd.Int16Dtype()}
#: Columns describing the vessel rather than one position fix.
STATIC_COLUMNS: tuple[str, ...] = (
    "name", "ship_type", "length_m", "beam_m", "to_bow_m", "to_stern_m", "to_port_m", "to_starboard_m",
)  # fmt: skip
#: The antenna distances, in ITU order (A bow, B stern, C port, D starboard).
ANTENNA_COLUMNS: tuple[str, ...] = ("to_bow_m", "to_stern_m", "to_port_m", "to_starboard_m")

#: The times every reader accepts: from EARLIEST_TIME (inclusive) to LATEST_TIME (exclusive), UTC.
EARLIEST_TIME = pd.Timestamp("2000-01-01", tz="UTC")
LATEST_TIME = pd.Timestamp("2100-01-01", tz="UTC")
#: The same window in Unix seconds [s].
EARLIEST_UNIX_S = EARLIEST_TIME.timestamp()
LATEST_UNIX_S = LATEST_TIME.timestamp()
#: The window in words, for error messages.
TIME_WINDOW = "from 2000-01-01 to 2100-01-01 UTC"

# "Not available" codes (ITU-R M.1371-5, message 1 / 5 field tables; project reference §12.2, §12.6).
SOG_NOT_AVAILABLE_KN = 102.3
COG_NOT_AVAILABLE_DEG = 360.0
HEADING_NOT_AVAILABLE_DEG = 511.0
LAT_NOT_AVAILABLE_DEG = 91.0
LON_NOT_AVAILABLE_DEG = 181.0
NAV_STATUS_NOT_DEFINED = 15
SHIP_TYPE_NOT_AVAILABLE = 0


def unix_in_window(seconds: float) -> bool:
    """Whether a Unix time [s] lies in the accepted window (False for NaN and infinities)."""
    return EARLIEST_UNIX_S <= seconds < LATEST_UNIX_S


def times_in_window(times: pd.DatetimeIndex) -> NDArray[np.bool_]:
    """Whether each time lies in the accepted window (False for NaT); any datetime unit."""
    return np.asarray((times >= EARLIEST_TIME) & (times < LATEST_TIME), dtype=bool)


def mask_sentinels(columns: dict[str, np.ndarray]) -> None:
    """Replace AIS "not available" codes by missing values in place (float columns become NaN).

    Works on float arrays of the kinematic and dimension columns present in ``columns``; ``nav_status`` and
    ``ship_type`` are float arrays here too (NaN = missing) and are cast to nullable integers by
    :func:`build_records`. Out-of-range values other than the codes are left for the cleaning step.
    """
    codes = {
        "lat": LAT_NOT_AVAILABLE_DEG,
        "lon": LON_NOT_AVAILABLE_DEG,
        "sog_kn": SOG_NOT_AVAILABLE_KN,
        "cog_deg": COG_NOT_AVAILABLE_DEG,
        "heading_deg": HEADING_NOT_AVAILABLE_DEG,
        "nav_status": float(NAV_STATUS_NOT_DEFINED),
        "ship_type": float(SHIP_TYPE_NOT_AVAILABLE),
    }
    for name, code in codes.items():
        if name in columns:
            values = columns[name]
            # Exports round differently (102.3 vs 102.30000001): compare with a tolerance below the resolution.
            values[np.abs(values - code) < 1e-6] = np.nan
    for name in ("length_m", "beam_m", *ANTENNA_COLUMNS):  # 0 = not available (ITU-R M.1371 dimension fields)
        if name in columns:
            values = columns[name]
            values[~(values > 0.0)] = np.nan


def build_records(columns: Mapping[str, Any], source: str | Path) -> pd.DataFrame:
    """Assemble a record table from column arrays (missing columns become all-missing).

    :param columns: ``mmsi`` (int), ``time`` (datetime64 UTC or pandas datetimes), ``line`` (int) and any other
        schema columns; float columns with NaN for missing values, ``nav_status`` / ``ship_type`` / ``msg_type``
        as floats with NaN or nullable integers, ``name`` as objects (str or None)
    :param source: the file the rows came from
    :return: a table with exactly :data:`RECORD_COLUMNS` and :data:`RECORD_DTYPES`
    """
    n = len(columns["mmsi"])
    data: dict[str, Any] = {}
    for name, dtype in RECORD_DTYPES.items():
        if name == "source":
            data[name] = pd.Categorical.from_codes(np.zeros(n, dtype=np.int64), dtype=pd.CategoricalDtype([str(source)]))
        elif name in columns:
            value = columns[name]
            if name == "time":
                data[name] = pd.DatetimeIndex(pd.to_datetime(value, utc=True)).as_unit("ns")
            elif dtype in _NULLABLE_INTS:
                data[name] = pd.array(np.asarray(value, dtype=np.float64), dtype="Float64").astype(_NULLABLE_INTS[dtype])
            elif name == "name":
                data[name] = pd.array(np.asarray(value, dtype=object), dtype="string")
            else:
                data[name] = np.asarray(value, dtype=dtype)
        elif dtype == "float64":
            data[name] = np.full(n, np.nan)
        elif dtype in _NULLABLE_INTS:
            data[name] = pd.array(np.full(n, np.nan), dtype="Float64").astype(_NULLABLE_INTS[dtype])
        elif name == "name":
            data[name] = pd.array(np.full(n, None, dtype=object), dtype="string")
        else:
            raise ValueError(f"build_records: column {name!r} is required")
    return pd.DataFrame(data, columns=list(RECORD_COLUMNS))


def empty_records() -> pd.DataFrame:
    """A record table with no rows (the schema's columns and dtypes)."""
    return build_records({"mmsi": np.zeros(0, np.int64), "time": np.zeros(0, "datetime64[ns]"), "line": []}, "")


def concat_records(tables: list[pd.DataFrame]) -> pd.DataFrame:
    """Concatenate record tables (e.g. several files), keeping the schema's dtypes."""
    if not tables:
        return empty_records()
    sources = sorted({str(s) for t in tables for s in t["source"].cat.categories})
    tables = [t.assign(source=t["source"].cat.set_categories(sources)) for t in tables]
    return pd.concat(tables, ignore_index=True)


def vessel_static(records: pd.DataFrame) -> pd.DataFrame:
    """The static data of every vessel: the latest non-missing name, ship type, length, beam and antenna distances
    per MMSI (each column on its own).

    :param records: a record table
    :return: a table indexed by ``mmsi`` with :data:`STATIC_COLUMNS` (missing where no message carried them)
    """
    ordered = records.sort_values("time", kind="stable")
    static = ordered.groupby("mmsi")[list(STATIC_COLUMNS)].last()
    return static.reindex(np.unique(records["mmsi"].to_numpy()))


def antenna_offsets(records: pd.DataFrame) -> pd.DataFrame:
    """Where the hull centre (midship on the centreline) lies from the position antenna, per vessel, in ship axes.

    With the antenna ``to_bow`` from the bow, ``to_stern`` from the stern, ``to_port`` from the port side and
    ``to_starboard`` from the starboard side, the length is ``to_bow + to_stern`` and the centre lies

    * ``forward_m = (to_bow - to_stern) / 2`` ahead of the antenna (negative: astern), and
    * ``starboard_m = (to_starboard - to_port) / 2`` to starboard of it (negative: to port; the centre is
      ``(to_port - to_starboard) / 2`` to port).

    Example: ``to_bow = 150``, ``to_stern = 30`` (bridge aft), ``to_port = 20``, ``to_starboard = 12``: the centre is
    60 m ahead of the antenna and 4 m to port of it (``starboard_m = -4``).

    A pair with a missing distance (0 in AIS: not available; ITU's "A = C = 0" means the dimensions are known but
    not the reference point) gives NaN for its component. The latest message with the pair complete counts.

    :param records: a record table
    :return: a table indexed by ``mmsi`` (every MMSI of ``records``) with ``forward_m`` and ``starboard_m``
    """
    ordered = records.sort_values("time", kind="stable")
    offsets = pd.DataFrame(
        {
            "mmsi": ordered["mmsi"].to_numpy(),
            "forward_m": 0.5 * (ordered["to_bow_m"].to_numpy(np.float64) - ordered["to_stern_m"].to_numpy(np.float64)),
            "starboard_m": 0.5 * (ordered["to_starboard_m"].to_numpy(np.float64) - ordered["to_port_m"].to_numpy(np.float64)),
        }
    )
    latest = offsets.groupby("mmsi")[["forward_m", "starboard_m"]].last()  # the last non-missing value of each
    return latest.reindex(np.unique(records["mmsi"].to_numpy()))
