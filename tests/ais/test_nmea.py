"""NMEA reader: round trips of pyais-encoded fixtures, times, multipart messages, sentinels and broken lines."""

from __future__ import annotations

import gzip
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from pyais.encode import encode_dict

from eadrl.ais import AISFormatError, read_nmea, vessel_static
from eadrl.ais.records import RECORD_DTYPES
from tests.ais.fixtures import generate as fx
from tests.ais.fixtures.generate import ALPHA, ALPHA_TRACK, BRAVO, BRAVO_TRACK, CHARLIE, CHARLIE_TRACK, START_UNIX

# Encoding quantises positions to 1/10000 min, speeds and courses to 0.1 (project reference §12.4).
LATLON_TOL_DEG = 1.0 / 600000.0
START = pd.Timestamp(START_UNIX, unit="s", tz="UTC")


def _positions(table: pd.DataFrame, mmsi: int) -> pd.DataFrame:
    rows = table[(table["mmsi"] == mmsi) & table["lat"].notna()]
    return rows.drop_duplicates(["mmsi", "time"])


def test_committed_fixtures_match_the_generator(fixture_files: dict[str, Path]) -> None:
    for name, path in fixture_files.items():
        assert (fx.HERE / name).read_text() == path.read_text(), f"{name}: rerun tests/ais/fixtures/generate.py"


def test_schema_and_dtypes(fixture_files: dict[str, Path]) -> None:
    table = read_nmea(fixture_files["fixture.nmea"])
    assert list(table.columns) == list(RECORD_DTYPES)
    for column, dtype in RECORD_DTYPES.items():
        assert str(table[column].dtype) == dtype, column
    assert set(table["source"].astype(str)) == {str(fixture_files["fixture.nmea"])}


@pytest.mark.parametrize(
    ("vessel", "track", "types"), [(ALPHA, ALPHA_TRACK, {1}), (BRAVO, BRAVO_TRACK, {18}), (CHARLIE, CHARLIE_TRACK, {19})]
)
def test_position_reports_round_trip(
    fixture_files: dict[str, Path], vessel: dict[str, Any], track: tuple, types: set[int]
) -> None:
    rows = _positions(read_nmea(fixture_files["fixture.nmea"]), vessel["mmsi"])
    truth = np.array(track, dtype=float)
    assert len(rows) == len(truth)
    assert set(rows["msg_type"].astype(int)) == types
    expected_times = START + pd.to_timedelta(truth[:, 0], unit="s")
    assert (pd.DatetimeIndex(rows["time"]) == expected_times).all()  # tag-block c: times
    np.testing.assert_allclose(rows["lat"], truth[:, 1], atol=LATLON_TOL_DEG)
    np.testing.assert_allclose(rows["lon"], truth[:, 2], atol=LATLON_TOL_DEG)
    np.testing.assert_allclose(rows["sog_kn"], truth[:, 3], atol=0.05 + 1e-9)
    np.testing.assert_allclose(rows["cog_deg"], truth[:, 4], atol=0.05 + 1e-9)
    np.testing.assert_array_equal(rows["heading_deg"], truth[:, 5])


def test_nav_status_only_on_class_a(fixture_files: dict[str, Path]) -> None:
    table = read_nmea(fixture_files["fixture.nmea"])
    alpha = _positions(table, ALPHA["mmsi"])
    assert (alpha["nav_status"] == 0).all()
    assert _positions(table, BRAVO["mmsi"])["nav_status"].isna().all()  # type 18 has no nav status


def test_static_data_from_type_5_24_and_19(fixture_files: dict[str, Path]) -> None:
    table = read_nmea(fixture_files["fixture.nmea"])
    type5 = table[table["msg_type"] == 5]
    assert len(type5) == 1 and int(type5["line"].iloc[0]) == 2  # reassembled from lines 2-3, reported at the first
    static = vessel_static(table)
    for vessel in (ALPHA, BRAVO, CHARLIE):
        row = static.loc[vessel["mmsi"]]
        assert row["name"] == vessel["name"]
        assert row["ship_type"] == vessel["ship_type"]
        assert row["length_m"] == vessel["to_bow"] + vessel["to_stern"]
        assert row["beam_m"] == vessel["to_port"] + vessel["to_starboard"]
    parts = table[table["msg_type"] == 24].sort_values("line")
    assert parts["name"].tolist()[0] == BRAVO["name"] and pd.isna(parts["ship_type"].iloc[0])  # part A: name only
    assert pd.isna(parts["name"].iloc[1]) and parts["length_m"].iloc[1] == 12.0  # part B: type and dimensions


def test_sentinels_become_missing_values_never_numbers(fixture_files: dict[str, Path]) -> None:
    table = read_nmea(fixture_files["fixture.nmea"])
    row = table[table["time"] == START + pd.Timedelta(seconds=fx.SENTINEL_SECOND)].iloc[0]
    for column in ("lat", "lon", "sog_kn", "cog_deg", "heading_deg"):
        assert np.isnan(row[column]), column
    assert pd.isna(row["nav_status"])  # 15 = not defined
    assert table["lat"].max() < 90.0 and table["lon"].max() < 180.0  # no 91 / 181 left anywhere
    assert not (table["heading_deg"] == 511).any() and not (table["sog_kn"] == 102.3).any()


def test_comments_gps_sentences_and_repeats(fixture_files: dict[str, Path]) -> None:
    lines = fixture_files["fixture.nmea"].read_text().splitlines()
    table = read_nmea(fixture_files["fixture.nmea"])
    gps_line = next(i for i, line in enumerate(lines, 1) if line.startswith("$GPGGA"))
    assert gps_line not in set(table["line"]) and 1 not in set(table["line"])
    # Two sentences and one comment/GPS line each carry no row; the repeat on channel B is kept for cleaning.
    assert len(table) == len(lines) - 3
    last = table[(table["mmsi"] == ALPHA["mmsi"]) & (table["time"] == START + pd.Timedelta(seconds=50))]
    assert len(last) == 2


def test_time_fields_leading_iso_leading_unix_trailing_unix(fixture_files: dict[str, Path]) -> None:
    table = read_nmea(fixture_files["time_fields.nmea"])
    expected = START + pd.to_timedelta([0, 10, 20], unit="s")
    assert (pd.DatetimeIndex(table["time"]) == expected).all()


def test_millisecond_tag_blocks_and_gzip(tmp_path: Path) -> None:
    (sentence,) = encode_dict(
        {"type": 1, "mmsi": ALPHA["mmsi"], "lat": 1.25, "lon": 103.9}, talker_id="AI", sentence_type="VDM"
    )
    block = fx.tag_block(START_UNIX * 1000 + 500)
    path = tmp_path / "ms.nmea.gz"
    with gzip.open(path, "wt") as handle:
        handle.write(f"{block}{sentence}\n")
    table = read_nmea(path)
    assert table["time"].iloc[0] == START + pd.Timedelta(milliseconds=500)


def test_vessel_free_message_types_are_skipped(tmp_path: Path) -> None:
    base = encode_dict(
        {"type": 4, "mmsi": 2190047, "lat": 55.0, "lon": 10.0, "year": 2022}, talker_id="AI", sentence_type="VDM"
    )
    block = fx.tag_block(START_UNIX)
    path = tmp_path / "base.nmea"
    path.write_text("".join(f"{block}{s}\n" for s in base))
    assert read_nmea(path).empty


def test_empty_file_gives_the_schema(tmp_path: Path) -> None:
    path = tmp_path / "empty.nmea"
    path.write_text("# nothing\n\n")
    table = read_nmea(path)
    assert table.empty and list(table.columns) == list(RECORD_DTYPES)


@pytest.mark.parametrize(
    ("name", "line", "field", "words"),
    [
        ("missing_fragment.nmea", 2, "fragment", "missing [2]"),
        ("truncated.nmea", 5, "sentence", "!AIVDM,<count>"),
        ("no_time.nmea", 4, "time", "tag block"),
        ("bad_tag_block.nmea", 4, "tag block", "checksum"),
    ],
)
def test_broken_files_name_file_line_field_and_expectation(
    fixture_files: dict[str, Path], name: str, line: int, field: str, words: str
) -> None:
    with pytest.raises(AISFormatError) as caught:
        read_nmea(fixture_files[name])
    error = caught.value
    assert (error.file, error.line, error.field) == (str(fixture_files[name]), line, field)
    assert words in str(error)
    assert str(error).startswith(f"{fixture_files[name]}:{line}: {field}: expected ")


def test_a_tag_block_without_a_sentence_is_a_format_error(tmp_path: Path) -> None:
    """Found by the property test: the tag block alone, ``\\c:...*hh\\`` with nothing after it."""
    path = tmp_path / "tag_only.nmea"
    path.write_text(f"{fx.tag_block(START_UNIX)}\n")
    with pytest.raises(AISFormatError) as caught:
        read_nmea(path)
    assert (caught.value.line, caught.value.field) == (1, "sentence")
    assert "an NMEA sentence after the tag block" in str(caught.value)


def test_missing_fragment_is_reported_not_guessed(fixture_files: dict[str, Path]) -> None:
    problems: list[AISFormatError] = []
    table = read_nmea(fixture_files["missing_fragment.nmea"], problems=problems)
    assert [(p.line, p.field) for p in problems] == [(2, "fragment")]
    assert not (table["msg_type"] == 5).any()  # no half-decoded static message
    assert len(_positions(table, ALPHA["mmsi"])) == len(ALPHA_TRACK)  # the rest is read


def test_orphan_and_out_of_order_fragments(tmp_path: Path) -> None:
    parts = encode_dict({"type": 5, "mmsi": ALPHA["mmsi"], "shipname": "X"}, talker_id="AI", sentence_type="VDM", seq_id=1)
    block = fx.tag_block(START_UNIX)
    path = tmp_path / "orphan.nmea"
    path.write_text(f"{block}{parts[1]}\n{block}{parts[0]}\n{block}{parts[0]}\n{block}{parts[1]}\n")
    problems: list[AISFormatError] = []
    table = read_nmea(path, problems=problems)
    assert [(p.line, p.field) for p in problems] == [(1, "fragment"), (2, "fragment")]
    assert "fragment 1 of 2" in str(problems[0]) and "missing [2]" in str(problems[1])
    assert table["name"].tolist() == ["X"]  # lines 3-4 form a complete message


def test_problems_list_collects_every_broken_line(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    lines = fixture_files["fixture.nmea"].read_text().splitlines()
    lines[3] = lines[3][:-2] + "00"  # bad checksum
    lines[5] = "garbage without a sentence"
    path = tmp_path / "two_problems.nmea"
    path.write_text("\n".join(lines) + "\n")
    problems: list[AISFormatError] = []
    table = read_nmea(path, problems=problems)
    assert [(p.line, p.field) for p in problems] == [(4, "checksum"), (6, "sentence")]
    assert len(table) == len(read_nmea(fixture_files["fixture.nmea"])) - 2


def _seconds(table: pd.DataFrame) -> list[float]:
    return ((pd.DatetimeIndex(table["time"]) - START) / pd.Timedelta(seconds=1)).tolist()


def test_gatehouse_wrappers_time_the_sentences_they_wrap(fixture_files: dict[str, Path]) -> None:
    table = read_nmea(fixture_files["gatehouse.nmea"])
    reports = table[table["msg_type"] == 1]
    assert _seconds(reports) == [float(r[0]) for r in ALPHA_TRACK]  # a GPS line between one wrapper and its sentence
    static = table[table["msg_type"] == 5]
    assert _seconds(static) == [0.25] and static["name"].tolist() == [ALPHA["name"]]  # milliseconds of the wrapper


def test_a_line_time_wins_over_a_wrapper_and_a_wrapper_times_one_sentence(tmp_path: Path) -> None:
    first, second = (fx.alpha_report(*report) for report in ALPHA_TRACK[:2])
    path = tmp_path / "wrapped.nmea"
    path.write_text(f"{fx.gatehouse(START_UNIX, first)}\n{fx.tag_block(START_UNIX + 7)}{first}\n{second}\n")
    problems: list[AISFormatError] = []
    table = read_nmea(path, problems=problems)
    assert _seconds(table) == [7.0]
    assert [(p.line, p.field) for p in problems] == [(3, "time")]  # the wrapper was used up by line 2


@pytest.mark.parametrize(
    ("wrapper", "got"),
    [("$PGHP,1,2022,13,2,1,30,0,0,563,1,,1,72*1E", "2022,13,2"), ("$PGHP,1,2022,3,2,1,30,0,0,563,1,,1,72*00", "*00")],
    ids=["month 13", "bad checksum"],
)
def test_broken_gatehouse_wrapper(tmp_path: Path, wrapper: str, got: str) -> None:
    path = tmp_path / "broken_wrapper.nmea"
    path.write_text(f"# header\n{wrapper}\n{fx.alpha_report(*ALPHA_TRACK[0])}\n")
    problems: list[AISFormatError] = []
    assert read_nmea(path, problems=problems).empty
    assert [(p.line, p.field) for p in problems] == [(2, "Gatehouse wrapper"), (3, "time")]
    assert got in str(problems[0].got) and "$PGHP,1,<year>" in str(problems[0])


def test_uptime_counter_in_a_tag_block_is_not_a_1970_date(fixture_files: dict[str, Path]) -> None:
    path = fixture_files["receiver_log.txt"]
    with pytest.raises(AISFormatError, match="uptime counter") as caught:
        read_nmea(path)
    assert (caught.value.file, caught.value.line, caught.value.field) == (str(path), 2, "time")
    assert caught.value.got == f"c:{fx.UPTIME_AT_START},s:RX*9"


def test_times_from_base_station_reports(fixture_files: dict[str, Path]) -> None:
    with pytest.warns(UserWarning, match=r"7 message\(s\) without a time of their own timed from 2 base-station"):
        table = read_nmea(fixture_files["receiver_log.txt"], times="base_station")
    reports = table[table["msg_type"] == 1]
    # Before the first type 4 report, after it, on a line without a tag block, after an unusable report (n/a fields).
    assert _seconds(reports) == [float(r[0]) for r in ALPHA_TRACK]
    np.testing.assert_allclose(reports["lat"], [r[1] for r in ALPHA_TRACK], atol=LATLON_TOL_DEG)
    static = table[table["msg_type"] == 5]
    assert _seconds(static) == [float(fx.BASE_STATION_SECONDS[-1])]  # no UTC second of its own: the report's time
    assert fx.BASE_STATION_MMSI not in set(table["mmsi"])  # the clock is no vessel


def test_base_station_times_across_the_minute(tmp_path: Path) -> None:
    base = fx.base_station_report(55)  # 01:30:55
    late, early = (fx.alpha_report(second, 1.26, 103.95, 10.0, 0.0, 0) for second in (62, 58))  # UTC seconds 2, 58
    path = tmp_path / "minute.nmea"
    path.write_text(f"{base}\n{late}\n{early}\n")
    with pytest.warns(UserWarning, match="base-station"):
        table = read_nmea(path, times="base_station")
    assert _seconds(table) == [62.0, 58.0]


def test_base_station_times_without_reports_are_problems(fixture_files: dict[str, Path]) -> None:
    problems: list[AISFormatError] = []
    table = read_nmea(fixture_files["no_time.nmea"], times="base_station", problems=problems)
    assert [(p.line, p.field) for p in problems] == [(4, "time")]
    assert "no usable base-station (type 4) report" in str(problems[0])
    assert 4 not in set(table["line"]) and len(table) == len(read_nmea(fixture_files["fixture.nmea"])) - 1


def test_assumed_receive_times_at_a_rate(fixture_files: dict[str, Path]) -> None:
    with pytest.warns(UserWarning, match=r"7 message\(s\) .* assumed receive times"):
        table = read_nmea(fixture_files["receiver_log.txt"], times="rate", rate_start="2022-03-02T01:30:00", rate_hz=0.5)
    assert _seconds(table) == [2.0 * (line - 1) for line in table["line"]]


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"times": "gps"}, "times: expected one of"),
        ({"times": "rate", "rate_start": "2022-03-02T01:30:00Z"}, "rate_hz"),
        ({"times": "rate", "rate_start": "2022-03-02T01:30:00Z", "rate_hz": 0.0}, "rate_hz"),
        ({"times": "rate", "rate_start": "1970-01-01T00:00:00Z", "rate_hz": 1.0}, "from 2000-01-01"),
        ({"times": "rate", "rate_start": "noon", "rate_hz": 1.0}, "ISO 8601"),
        ({"times": "line", "rate_hz": 1.0}, "times='rate' only"),
    ],
)
def test_time_options_are_checked(fixture_files: dict[str, Path], options: dict[str, Any], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        read_nmea(fixture_files["fixture.nmea"], **options)


def test_times_outside_the_window_or_not_finite_are_problems_of_their_lines(fixture_files: dict[str, Path]) -> None:
    path = fixture_files["bad_times.nmea"]
    with pytest.raises(AISFormatError, match="expected a time from 2000-01-01 to 2100-01-01 UTC") as caught:
        read_nmea(path)
    assert (caught.value.file, caught.value.line, caught.value.field) == (str(path), 4, "time")
    problems: list[AISFormatError] = []
    table = read_nmea(path, problems=problems)
    assert [p.line for p in problems] == list(fx.BAD_NMEA_TIMES) and {p.field for p in problems} == {"time"}
    assert [p.got for p in problems][:-1] == [
        f"c:{fx.UNIX_2263},s:FIXTURE*7B", "c:inf,s:FIXTURE*1C", "c:1e20,s:FIXTURE*2B", "inf", "1e30",
        f"c:{fx.UPTIME_AT_START + 50},s:FIXTURE*47", "2263-01-01T00:00:00",
    ]  # fmt: skip
    assert "uptime counter" in str(problems[5]) and problems[7].got is None  # line 11: no time, its wrapper out of range
    assert table["time"].notna().all() and set(table["line"]).isdisjoint(fx.BAD_NMEA_TIMES)
    assert len(table) == len(read_nmea(fixture_files["fixture.nmea"])) - len(fx.BAD_NMEA_TIMES) + 1  # line 10: a wrapper
