"""Reader of NMEA 0183 AIS files (``!AIVDM`` / ``!AIVDO`` sentences) through pyais.

Every line holds one sentence, optionally with a time:

* an NMEA 4.0 tag block ``\\c:<unix time>,...*hh\\!AIVDM,...`` (``c:`` in seconds, or milliseconds when it is
  above 10^11, as some receivers write it),
* a leading time field before the sentence: ``2022-03-02T02:00:00Z !AIVDM,...`` or ``1646186400.5;!AIVDM,...``
  (ISO 8601 — naive times are read as UTC — or Unix seconds),
* a trailing Unix-time field after the checksum: ``!AIVDM,...,0*5C,1646186400`` (pyais does not parse these
  itself, pyais #139), or
* a Gatehouse wrapper line ``$PGHP,1,<year>,<month>,<day>,<hour>,<minute>,<second>,<ms>,...*hh`` before it: its
  UTC time (pyais ``GatehouseSentence``) times the next AIS sentence line, unless that line has a time of its own.

Times must lie in the window of :mod:`eadrl.ais.records` (2000-01-01 to 2100-01-01 UTC); one outside it or not
finite (``inf``, ``c:1e20``) is a problem of its line. A tag block ``c:`` from 0 to 946684800 (before 2000-01-01 as
Unix seconds) is a receiver's **uptime counter**, not a date (it would read as 1970): a problem with the default
``times="line"``, a line without a time otherwise.

AIS position reports carry only the UTC second, no date (project reference §12.1), so with ``times="line"`` (the
default) a message whose lines have no time is a problem. For logs without per-line times:

* ``times="base_station"`` times such messages from the base-station UTC reports (AIS type 4: year to second) in
  the same file: the latest report before the message (the first report for messages before it), moved to the
  message's own UTC second (position reports) within ±30 s; right while base stations are heard at least every
  30 s (they report every 10 s). A file without a usable type 4 report leaves them problems.
* ``times="rate"`` assumes receive times: line ``k`` of the file at ``rate_start + (k - 1) / rate_hz``.

Both warn with the number of messages timed so. Multipart messages (type 5 always) are reassembled from
consecutive fragments that share the sequential message id and channel; a fragment that is missing, out of order
or orphaned is reported, never guessed. Blank lines, ``#`` comments and other NMEA sentences (``$GPGGA``) are
skipped, as are AIS message types that describe no vessel (base stations, aids to navigation, binary messages).

Decoded: position reports 1, 2, 3 (Class A), 18 (Class B), 19 (Class B extended, with static data); static
messages 5 (Class A) and 24 parts A and B (Class B). pyais field names: project reference §12.2. The antenna
distances of types 5, 19 and 24 part B (``to_bow``, ``to_stern``, ``to_port``, ``to_starboard``) are kept; the
cleaning moves the antenna positions to the hull centre with them (:func:`eadrl.ais.records.antenna_offsets`).
"""

from __future__ import annotations

import bisect
import functools
import gzip
import math
import operator
import warnings
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any, Literal, cast

import numpy as np
import pandas as pd
from pyais.exceptions import InvalidNMEAMessageException, UnknownMessageException
from pyais.messages import AISSentence, GatehouseSentence, NMEASentenceFactory

from eadrl.ais.errors import AISFormatError
from eadrl.ais.records import EARLIEST_UNIX_S, LATEST_UNIX_S, TIME_WINDOW, build_records, mask_sentinels, unix_in_window

POSITION_TYPES = frozenset({1, 2, 3, 18, 19})
STATIC_TYPES = frozenset({5, 24})
DECODED_TYPES = POSITION_TYPES | STATIC_TYPES
#: The base-station report (UTC date and time of a base station), the clock of ``times="base_station"``.
BASE_STATION_TYPE = 4
#: Where the times of messages come from (module docstring).
TimeSource = Literal["line", "base_station", "rate"]
TIME_SOURCES: tuple[str, ...] = ("line", "base_station", "rate")
#: ``c:`` values above this are milliseconds, not seconds (10^11 s is the year 5138).
_MILLISECONDS_ABOVE = 1e11
#: A message's UTC second is moved to within this of the base-station time [s].
_HALF_MINUTE_S = 30.0
_BANG, _BACKSLASH, _COMMA, _STAR, _HASH, _DOLLAR = (ord(c) for c in "!\\,*#$")
_TIME_EXPECTED = (
    "a time: a tag block 'c:<unix time>', a leading ISO 8601 / Unix time field, a trailing Unix time or a Gatehouse "
    "'$PGHP' line before it (a log without per-line times: times 'base_station' or 'rate')"
)
_UPTIME_EXPECTED = (
    f"a date as the tag block's c: (a Unix time from 2000-01-01 = {EARLIEST_UNIX_S:.0f} s); a smaller c: is a receiver's "
    "uptime counter, not a date (times 'base_station' or 'rate' read such logs)"
)
_GATEHOUSE_EXPECTED = (
    "a Gatehouse wrapper '$PGHP,1,<year>,<month>,<day>,<hour>,<minute>,<second>,<ms>,...*hh' with a valid date and checksum"
)

_Fragment = tuple[AISSentence, int, float]  # sentence, line number, time (NaN if the line had none)


def open_nmea(path: Path) -> IO[bytes]:
    """The bytes of a file, decompressed when its name ends in ``.gz``."""
    return cast(IO[bytes], gzip.open(path, "rb")) if path.suffix == ".gz" else path.open("rb")


def _parse_time_token(token: bytes) -> float:
    """Unix seconds of a leading/trailing time field (Unix seconds or ISO 8601, naive = UTC); NaN if unreadable."""
    text = token.decode("ascii", "replace").strip()
    try:
        return float(text)
    except ValueError:
        pass
    try:
        stamp = datetime.fromisoformat(text)
    except ValueError:
        return math.nan
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=UTC)
    return stamp.timestamp()


def _tag_block_time(raw: bytes) -> float | None:
    """Unix seconds of a tag block's ``c:`` field; NaN without one; None if the tag block is corrupt.

    Parsed here rather than with :class:`pyais.messages.TagBlock` (same rules: fields ``<code>:<value>`` separated
    by commas, ``*hh`` = XOR of the field bytes), which costs about 2 us more per line.
    """
    fields, star, check = raw.partition(b"*")
    try:
        if not star or functools.reduce(operator.xor, fields, 0) != int(check, 16):
            return None
        for field in fields.split(b","):
            if field[:2] == b"c:":
                value = float(field[2:])
                return value / 1000.0 if value > _MILLISECONDS_ABOVE else value
    except ValueError:
        return None
    return math.nan


def _at_second(base_s: float, second: int) -> float:
    """The time [s] within ±30 s of ``base_s`` whose UTC second is ``second`` (``base_s`` itself for 60-63, n/a)."""
    if second >= 60:
        return base_s
    time_s = base_s - base_s % 60.0 + second
    if time_s - base_s >= _HALF_MINUTE_S:
        return time_s - 60.0
    return time_s + 60.0 if time_s - base_s < -_HALF_MINUTE_S else time_s


_ROW_FIELDS: tuple[str, ...] = (
    "mmsi", "time", "lat", "lon", "sog_kn", "cog_deg", "heading_deg", "nav_status",
    "name", "ship_type", "length_m", "beam_m", "to_bow_m", "to_stern_m", "to_port_m", "to_starboard_m", "msg_type",
    "line",
)  # fmt: skip
_NAN = math.nan
_NO_STATIC = (None, _NAN, _NAN, _NAN, _NAN, _NAN, _NAN, _NAN)


def _row(message: Any, msg_type: int, time_s: float, line: int) -> tuple[Any, ...]:
    """One record of a decoded message, in :data:`_ROW_FIELDS` order (codes for "not available" kept)."""
    if msg_type <= 3:
        m = message
        return (m.mmsi, time_s, m.lat, m.lon, m.speed, m.course, m.heading, int(m.status), *_NO_STATIC, msg_type, line)
    if msg_type == 18:
        m = message
        return (m.mmsi, time_s, m.lat, m.lon, m.speed, m.course, m.heading, _NAN, *_NO_STATIC, msg_type, line)
    m = message
    if msg_type == 24 and m.partno == 0:
        static: tuple[Any, ...] = (m.shipname.strip(" @") or None, *_NO_STATIC[1:])
    else:
        name = None if msg_type == 24 else (m.shipname.strip(" @") or None)
        dims = (m.to_bow, m.to_stern, m.to_port, m.to_starboard)  # antenna distances [m], 0 = not available
        static = (name, int(m.ship_type), m.to_bow + m.to_stern, m.to_port + m.to_starboard, *dims)
    if msg_type == 19:
        return (m.mmsi, time_s, m.lat, m.lon, m.speed, m.course, m.heading, _NAN, *static, msg_type, line)
    return (m.mmsi, time_s, _NAN, _NAN, _NAN, _NAN, _NAN, _NAN, *static, msg_type, line)


def _columns(rows: list[tuple[Any, ...]]) -> dict[str, Any]:
    """Column arrays of the records, "not available" codes masked, times as UTC datetimes."""
    values = list(zip(*rows, strict=True)) if rows else [()] * len(_ROW_FIELDS)
    columns = dict(zip(_ROW_FIELDS, values, strict=True))
    out: dict[str, Any] = {"mmsi": np.array(columns["mmsi"], dtype=np.int64), "line": np.array(columns["line"], np.int64)}
    for name in (
        "lat",
        "lon",
        "sog_kn",
        "cog_deg",
        "heading_deg",
        "nav_status",
        "ship_type",
        "length_m",
        "beam_m",
        "to_bow_m",
        "to_stern_m",
        "to_port_m",
        "to_starboard_m",
        "msg_type",
    ):
        out[name] = np.array(columns[name], dtype=np.float64)
    out["name"] = np.array(columns["name"], dtype=object)
    mask_sentinels(out)
    times = np.array(columns["time"], dtype=np.float64)
    out["time"] = pd.to_datetime(np.round(times * 1e6).astype(np.int64), unit="us", utc=True)
    return out


class _Reader:
    """State of one pass over an NMEA file."""

    def __init__(
        self, path: Path, problems: list[AISFormatError] | None, times: TimeSource, rate: tuple[float, float] | None
    ) -> None:
        self.path = path
        self.problems = problems
        self.times = times
        self.rate = rate  # (first line's time [s], lines per second) of times="rate"
        self.rows: list[tuple[Any, ...]] = []
        # Pending multipart messages: (sequential id, channel, talker, fragment count) -> fragments so far.
        self.pending: dict[tuple[Any, ...], list[_Fragment]] = {}
        self.wrapper_s = _NAN  # the time of the last Gatehouse wrapper, until the next AIS sentence
        self.clock: list[tuple[int, float]] = []  # base-station reports: (line, Unix time [s])
        self.untimed: list[tuple[int, int]] = []  # rows without a time: (row index, UTC second of the message)
        self.assumed = 0  # messages timed by times="rate"

    def problem(self, field: str, expected: str, line: int, got: object = None) -> None:
        error = AISFormatError(self.path, field, expected, line=line, got=got)
        if self.problems is None:
            raise error
        self.problems.append(error)

    def in_window(self, time_s: float, number: int, got: bytes | str) -> bool:
        """Whether a parsed time [s] lies in the accepted window; a problem (with the field as written) if not."""
        if unix_in_window(time_s):
            return True
        self.problem("time", f"a time {TIME_WINDOW}", number, got if isinstance(got, str) else _text(got))
        return False

    def split_line(self, raw: bytes, number: int) -> tuple[bytes, float] | None:
        """(sentence, time or NaN) of a stripped, non-empty line; None for lines to skip (problems reported)."""
        time_s = _NAN
        if raw[0] != _BACKSLASH and raw[0] != _BANG:  # a leading time field, another NMEA sentence or junk
            starts = [i for i in (raw.find(b"!"), raw.find(b"\\"), raw.find(b"$")) if i >= 0]
            if not starts:
                self.problem("sentence", "an NMEA sentence starting with '!', '\\' (tag block) or '$'", number, _text(raw))
                return None
            start = min(starts)
            if start > 0:
                token = raw[:start].rstrip(b" \t;,")
                time_s = _parse_time_token(token)
                if time_s != time_s:
                    self.problem("time", "a leading ISO 8601 or Unix time before the sentence", number, _text(raw[:start]))
                    return None
                if not self.in_window(time_s, number, token):
                    return None
            raw = raw[start:]
        if raw[0] == _BACKSLASH:
            split = self.tag_block(raw, number)
            if split is None:
                return None
            raw, block_time = split
            time_s = block_time if block_time == block_time else time_s
        if len(raw) > 3 and raw[-3] != _STAR:  # something after the checksum: a trailing time field?
            star = raw.rfind(b"*")
            if 0 <= star < len(raw) - 3:
                token = raw[star + 4 :].split(b",")[-1]
                trailing = _parse_time_token(token)
                if trailing != trailing or raw[star + 3] != _COMMA:
                    self.problem(
                        "time", "a trailing Unix time ',<seconds>' after the checksum", number, _text(raw[star + 3 :])
                    )
                    return None
                if not self.in_window(trailing, number, token):
                    return None
                time_s = trailing if time_s != time_s else time_s
                raw = raw[: star + 3]
        return raw, time_s

    def tag_block(self, raw: bytes, number: int) -> tuple[bytes, float] | None:
        """(the rest of the line, the ``c:`` time or NaN) of a line starting with a tag block; None if it is broken."""
        end = raw.find(b"\\", 1)
        block_time = None if end < 0 else _tag_block_time(raw[1:end])
        if block_time is None:
            self.problem(
                "tag block", "a tag block '\\<fields>*hh\\' with a valid checksum and a numeric 'c:'", number, _text(raw)
            )
            return None
        if EARLIEST_UNIX_S <= block_time < LATEST_UNIX_S:  # the common case first
            return raw[end + 1 :], block_time
        if 0.0 <= block_time < EARLIEST_UNIX_S:  # an uptime counter: no time of the line
            if self.times == "line":
                self.problem("time", _UPTIME_EXPECTED, number, _text(raw[1:end]))
                return None
            block_time = _NAN
        elif block_time == block_time:  # out of the window (NaN: no c:, a time may come from elsewhere)
            self.problem("time", f"a time {TIME_WINDOW}", number, _text(raw[1:end]))
            return None
        return raw[end + 1 :], block_time

    def gatehouse(self, body: bytes, number: int) -> None:
        """Read a Gatehouse wrapper ``$PGHP,...``: its time is kept for the next AIS sentence."""
        self.wrapper_s = _NAN
        try:
            wrapper = NMEASentenceFactory.produce(body)
        except (InvalidNMEAMessageException, UnknownMessageException):
            wrapper = None
        if not isinstance(wrapper, GatehouseSentence) or not wrapper.is_valid:
            self.problem("Gatehouse wrapper", _GATEHOUSE_EXPECTED, number, _text(body))
            return
        time_s = wrapper.timestamp.replace(tzinfo=UTC).timestamp()
        if self.in_window(time_s, number, wrapper.timestamp.isoformat()):
            self.wrapper_s = time_s

    def feed(self, raw: bytes, number: int) -> None:
        """Read one line."""
        raw = raw.strip()
        if not raw or raw[0] == _HASH:
            return
        split = self.split_line(raw, number)
        if split is None:
            self.wrapper_s = _NAN  # the broken line may be the wrapped sentence
            return
        body, time_s = split
        if not body:
            self.wrapper_s = _NAN
            self.problem("sentence", "an NMEA sentence after the tag block", number, _text(raw))
            return
        if body[0] == _DOLLAR:
            if body[:6] == b"$PGHP,":
                self.gatehouse(body, number)
            return  # another NMEA sentence (GPS): not AIS
        wrapped, self.wrapper_s = self.wrapper_s, _NAN
        time_s = wrapped if time_s != time_s else time_s
        try:
            sentence = NMEASentenceFactory.produce(body)
        except UnknownMessageException:
            return  # not an AIS sentence
        except InvalidNMEAMessageException:
            self.problem(
                "sentence", "a complete '!AIVDM,<count>,<number>,<id>,<channel>,<payload>,<fill>*hh'", number, _text(body)
            )
            return
        if not isinstance(sentence, AISSentence):
            return
        if not sentence.is_valid:
            self.problem(
                "checksum", "a '*hh' checksum matching the sentence (a truncated or corrupt line?)", number, _text(body)
            )
            return
        if sentence.frag_cnt > 1:
            self.add_fragment(sentence, number, time_s)
        elif sentence.ais_id in DECODED_TYPES:
            self.decode(sentence, sentence.ais_id, time_s, number)
        elif sentence.ais_id == BASE_STATION_TYPE and self.times == "base_station":
            self.base_station(sentence, number)

    def base_station(self, sentence: AISSentence, number: int) -> None:
        """Keep the UTC time of a base-station report as a clock (reports with "not available" fields are unusable)."""
        try:
            m: Any = sentence.decode()
        except Exception:  # pyais raises assorted errors on short payloads
            return
        try:
            time_s = datetime(m.year, m.month, m.day, m.hour, m.minute, m.second, tzinfo=UTC).timestamp()
        except ValueError:  # year 0, month 0, hour 24, minute 60, second 60: not available
            return
        if unix_in_window(time_s):
            self.clock.append((number, time_s))

    def add_fragment(self, sentence: AISSentence, number: int, time_s: float) -> None:
        key = (sentence.seq_id, sentence.channel, sentence.talker_id, sentence.frag_cnt)
        parts = self.pending.get(key)
        if sentence.frag_num == 1:
            if parts is not None:
                self.report_incomplete(key, parts)
            self.pending[key] = [(sentence, number, time_s)]
        elif parts is None or sentence.frag_num != len(parts) + 1:
            have = [] if parts is None else [p[0].frag_num for p in parts]
            self.problem(
                "fragment",
                f"fragment {len(have) + 1} of {sentence.frag_cnt} (sequential id {sentence.seq_id}, channel "
                f"{sentence.channel}) next, after fragments {have}",
                number,
                f"fragment {sentence.frag_num}",
            )
            if parts is not None:
                del self.pending[key]
            return
        else:
            parts.append((sentence, number, time_s))
        parts = self.pending[key]
        if len(parts) == sentence.frag_cnt:
            del self.pending[key]
            self.emit(parts)

    def report_incomplete(self, key: tuple[Any, ...], parts: list[_Fragment]) -> None:
        seq_id, channel, _, count = key
        have = [p[0].frag_num for p in parts]
        self.problem(
            "fragment",
            f"all {count} fragments of the multipart message (sequential id {seq_id}, channel {channel})",
            parts[0][1],
            f"fragment(s) {have} only; missing {[k for k in range(1, count + 1) if k not in have]}",
        )

    def emit(self, parts: list[_Fragment]) -> None:
        """Decode a complete multipart message (time: the first fragment's that has one)."""
        first, number, _ = parts[0]
        if first.ais_id in DECODED_TYPES:
            times = [t for _, _, t in parts if t == t] or [_NAN]  # not NaN
            self.decode(AISSentence.assemble_from_iterable([p[0] for p in parts]), first.ais_id, times[0], number)

    def decode(self, sentence: AISSentence, msg_type: int, time_s: float, number: int) -> None:
        if time_s != time_s and self.rate is not None:
            time_s = self.rate[0] + (number - 1) / self.rate[1]
            if not self.in_window(time_s, number, f"line {number} at {self.rate[1]:g} Hz"):
                return
            self.assumed += 1
        elif time_s != time_s and self.times == "line":
            self.problem("time", _TIME_EXPECTED, number)
            return
        try:
            message = sentence.decode()
            row = _row(message, msg_type, time_s, number)
        except Exception as error:  # pyais raises assorted errors on short payloads
            self.problem("payload", f"a complete AIS message of type {msg_type}", number, f"{type(error).__name__}: {error}")
            return
        if time_s != time_s:  # times="base_station": timed when the whole file is read
            self.untimed.append((len(self.rows), int(getattr(message, "second", 60))))
        self.rows.append(row)

    def time_from_clock(self) -> None:
        """Time the rows without one from the base-station reports (module docstring), or report them."""
        if not self.clock:
            for index, _ in self.untimed:
                expected = f"{_TIME_EXPECTED}; times 'base_station' found no usable base-station (type 4) report"
                self.problem("time", expected, self.rows[index][-1])
            untimed = {index for index, _ in self.untimed}
            self.rows = [row for k, row in enumerate(self.rows) if k not in untimed]
            return
        lines = [line for line, _ in self.clock]
        for index, second in self.untimed:
            row = self.rows[index]
            base_s = self.clock[max(bisect.bisect_right(lines, row[-1]) - 1, 0)][1]
            self.rows[index] = (row[0], _at_second(base_s, second), *row[2:])
        warnings.warn(
            f"{self.path}: {len(self.untimed)} message(s) without a time of their own timed from {len(self.clock)} "
            "base-station (type 4) UTC report(s) (times: base_station): the latest report before each (the first for "
            "those before it), moved to the message's UTC second within 30 s; right while base stations are heard at "
            "least every 30 s",
            stacklevel=3,
        )

    def finish(self) -> None:
        for key, parts in list(self.pending.items()):
            self.report_incomplete(key, parts)
        self.pending.clear()
        if self.untimed:
            self.time_from_clock()
        if self.assumed and self.rate is not None:
            start = datetime.fromtimestamp(self.rate[0], UTC).isoformat()
            warnings.warn(
                f"{self.path}: {self.assumed} message(s) without a time of their own given assumed receive times "
                f"(times: rate): line k at {start} + (k - 1) / {self.rate[1]:g} Hz, not recorded times",
                stacklevel=3,
            )


def _text(raw: bytes) -> str:
    return raw.decode("ascii", "replace")


def _rate(times: str, rate_start: str | datetime | None, rate_hz: float | None) -> tuple[float, float] | None:
    """(first line's Unix time [s], lines per second) of ``times="rate"``, None otherwise; ValueError if invalid."""
    if times not in TIME_SOURCES:
        raise ValueError(f"read_nmea times: expected one of {TIME_SOURCES}, got {times!r}")
    if times != "rate":
        if rate_start is not None or rate_hz is not None:
            raise ValueError(f"read_nmea: rate_start and rate_hz apply to times='rate' only, got times={times!r}")
        return None
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, int | float) or not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"read_nmea rate_hz: expected a finite number of lines per second > 0, got {rate_hz!r}")
    try:
        start = pd.Timestamp(rate_start)
    except (TypeError, ValueError) as error:
        raise ValueError(f"read_nmea rate_start: expected an ISO 8601 time, got {rate_start!r}") from error
    if not isinstance(start, pd.Timestamp):  # NaT
        raise ValueError(f"read_nmea rate_start: expected an ISO 8601 time, got {rate_start!r}")
    start = start.tz_localize("UTC") if start.tzinfo is None else start.tz_convert("UTC")
    if not unix_in_window(start.timestamp()):
        raise ValueError(f"read_nmea rate_start: expected a time {TIME_WINDOW}, got {rate_start!r}")
    return start.timestamp(), float(rate_hz)


def read_nmea(
    path: str | Path,
    *,
    problems: list[AISFormatError] | None = None,
    times: TimeSource = "line",
    rate_start: str | datetime | None = None,
    rate_hz: float | None = None,
) -> pd.DataFrame:
    """Read an NMEA AIS file (plain or ``.gz``) into the record table (:mod:`eadrl.ais.records`).

    :param path: the file
    :param problems: None (default) raises :class:`~eadrl.ais.errors.AISFormatError` at the first broken line; a
        list collects every problem instead (each names the file, line, field and what was expected) and the
        broken lines or incomplete messages are left out
    :param times: where the times of messages whose lines have none come from: ``"line"`` (nowhere: a problem),
        ``"base_station"`` (type 4 reports of the file) or ``"rate"`` (assumed; module docstring)
    :param rate_start: ``times="rate"``: the time of line 1 (ISO 8601; naive = UTC)
    :param rate_hz: ``times="rate"``: lines per second [Hz]
    :return: one row per decoded message of types 1, 2, 3, 5, 18, 19 and 24, in file order
    :raises AISFormatError: a line without a time, a time outside 2000-2100 or not finite, an uptime counter in a
        tag block, a bad checksum, a truncated sentence, tag block or Gatehouse wrapper, a missing or out-of-order
        fragment of a multipart message, an undecodable payload
    :raises ValueError: an invalid ``times``, ``rate_start`` or ``rate_hz``
    """
    path = Path(path)
    reader = _Reader(path, problems, times, _rate(times, rate_start, rate_hz))
    with open_nmea(path) as handle:
        for number, raw in enumerate(handle, start=1):
            reader.feed(raw, number)
    reader.finish()
    return build_records(_columns(reader.rows), path)
