"""CSV readers: each dialect against the pyais fixture's ground truth, sentinels, format detection, broken files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from eadrl.ais import AISFormatError, CsvDialect, read_ais, read_csv_mapped, read_dma, read_marinecadastre
from eadrl.ais.records import RECORD_DTYPES
from eadrl.ais.scenario_file import detect_format
from tests.ais.fixtures.generate import ALPHA, ALPHA_TRACK, START_UNIX

START = pd.Timestamp(START_UNIX, unit="s", tz="UTC")
MARINETRAFFIC_COLUMNS = {
    "mmsi": "MMSI", "time": "TIMESTAMP_UTC", "lat": "LAT", "lon": "LON", "sog_kn": "SPEED_KNOTSX10",
    "cog_deg": "COURSE", "heading_deg": "HEADING", "nav_status": "STATUS",
}  # fmt: skip


def _read(name: str, path: Path) -> pd.DataFrame:
    if name == "marinetraffic.csv":
        return read_csv_mapped(path, MARINETRAFFIC_COLUMNS, sep=";", time_format="%Y-%m-%d %H:%M:%S", speed_scale=0.1)
    return read_dma(path) if name == "dma.csv" else read_marinecadastre(path)


@pytest.mark.parametrize("name", ["marinecadastre.csv", "marinecadastre_2024.csv", "dma.csv", "marinetraffic.csv"])
def test_each_dialect_reads_the_ground_truth(fixture_files: dict[str, Path], name: str) -> None:
    table = _read(name, fixture_files[name])
    assert list(table.columns) == list(RECORD_DTYPES)
    assert all(str(table[c].dtype) == d for c, d in RECORD_DTYPES.items())
    truth = np.array(ALPHA_TRACK, dtype=float)
    assert (table["mmsi"] == ALPHA["mmsi"]).all() and len(table) == len(truth)
    assert (pd.DatetimeIndex(table["time"]) == START + pd.to_timedelta(truth[:, 0], unit="s")).all()
    np.testing.assert_allclose(table["lat"], truth[:, 1], atol=1e-5)  # latitude stays latitude (csv2: lon first)
    np.testing.assert_allclose(table["lon"], truth[:, 2], atol=1e-5)
    np.testing.assert_allclose(table["sog_kn"], truth[:, 3], atol=1e-9)  # knots x 10 scaled back
    np.testing.assert_allclose(table["cog_deg"][:-1], truth[:-1, 4])
    np.testing.assert_allclose(table["heading_deg"][:-1], truth[:-1, 5])
    # The last row has COG 360 / heading 511 (blank in DMA): missing, not numbers.
    assert np.isnan(table["cog_deg"].iloc[-1]) and np.isnan(table["heading_deg"].iloc[-1])
    assert (table["nav_status"] == 0).all()
    assert (table["line"] == np.arange(2, 2 + len(truth))).all()
    assert table["msg_type"].isna().all()


@pytest.mark.parametrize("name", ["marinecadastre.csv", "marinecadastre_2024.csv", "dma.csv"])
def test_static_columns(fixture_files: dict[str, Path], name: str) -> None:
    table = _read(name, fixture_files[name])
    assert (table["name"] == ALPHA["name"]).all()
    assert (table["ship_type"] == 70).all()  # DMA "Cargo" -> 70
    assert (table["length_m"] == 180.0).all() and (table["beam_m"] == 32.0).all()


def test_dma_is_day_first_and_keeps_vessels_only(fixture_files: dict[str, Path]) -> None:
    table = read_dma(fixture_files["dma.csv"])
    assert table["time"].iloc[0] == pd.Timestamp("2022-03-02T01:30:00Z")  # 02/03/2022 is 2 March
    assert 2190047 not in set(table["mmsi"])  # the base-station row is not a vessel
    assert len(fixture_files["dma.csv"].read_text().splitlines()) == len(table) + 2


def test_unknown_dma_status_text_is_missing_with_a_warning(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    lines = fixture_files["dma.csv"].read_text().splitlines()
    lines[1] = lines[1].replace("Under way using engine", "Doing something new")
    path = tmp_path / "dma_unknown.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(UserWarning, match="Doing something new"):
        table = read_dma(path)
    assert pd.isna(table["nav_status"].iloc[0]) and table["nav_status"].iloc[1] == 0


def test_unix_time_and_custom_separator(tmp_path: Path) -> None:
    path = tmp_path / "unix.csv"
    path.write_text(f"id|t|y|x\n{ALPHA['mmsi']}|{START_UNIX}|1.25|103.9\n{ALPHA['mmsi']}|{START_UNIX + 10}|1.26|103.9\n")
    table = read_csv_mapped(path, {"mmsi": "id", "time": "t", "lat": "y", "lon": "x"}, sep="|", time_format="unix_s")
    assert table["time"].tolist() == [START, START + pd.Timedelta(seconds=10)]
    assert table["sog_kn"].isna().all() and table["name"].isna().all()


@pytest.mark.parametrize(
    ("name", "expected"),
    [("fixture.nmea", "nmea"), ("marinecadastre.csv", "marinecadastre"), ("marinecadastre_2024.csv", "marinecadastre"),
     ("dma.csv", "dma"), ("gatehouse.nmea", "nmea")],
)  # fmt: skip
def test_format_detection(fixture_files: dict[str, Path], name: str, expected: str) -> None:
    assert detect_format(fixture_files[name]) == expected
    assert len(read_ais(fixture_files[name])) > 0


@pytest.mark.parametrize(
    ("name", "renamed", "expected"),
    [("fixture.nmea", "log.txt", "nmea"), ("fixture.nmea", "feed.csv", "nmea"), ("marinecadastre.csv", "day.nmea",
     "marinecadastre"), ("dma.csv", "dma.ais", "dma")],
)  # fmt: skip
def test_format_detection_reads_the_content_not_the_name(
    tmp_path: Path, fixture_files: dict[str, Path], name: str, renamed: str, expected: str
) -> None:
    path = tmp_path / renamed
    shutil.copy(fixture_files[name], path)  # fixture.nmea starts with a '#' comment line
    assert detect_format(path) == expected
    assert len(read_ais(path)) == len(read_ais(fixture_files[name]))


def test_format_detection_of_nmea_that_pandas_cannot_parse(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    path = tmp_path / "quoted.log"
    path.write_text('# receiver "RX 1, Changi\n' + fixture_files["fixture.nmea"].read_text())  # an unclosed quote
    assert detect_format(path) == "nmea"


def test_auto_format_of_a_receiver_log_with_base_station_times(fixture_files: dict[str, Path]) -> None:
    path = fixture_files["receiver_log.txt"]  # a '#' comment first, a .txt name
    assert detect_format(path) == "nmea"
    with pytest.warns(UserWarning, match="base-station"):
        assert len(read_ais(path, times="base_station")) == len(ALPHA_TRACK) + 1
    with pytest.raises(ValueError, match="NMEA files only"):
        read_ais(fixture_files["dma.csv"], times="base_station")


def test_unknown_layout_is_an_error(fixture_files: dict[str, Path]) -> None:
    with pytest.raises(AISFormatError, match="MarineCadastre or DMA CSV header") as caught:
        detect_format(fixture_files["marinetraffic.csv"])
    assert caught.value.line == 1


@pytest.mark.parametrize(
    ("name", "line", "field", "got"),
    [
        ("missing_column.csv", 1, "LAT", None),
        ("bad_number.csv", 4, "SOG", "10.9kn"),
        ("bad_time_dma.csv", 3, "# Timestamp", "03/30/2022 01:30:10"),
    ],
)
def test_broken_csv_files(fixture_files: dict[str, Path], name: str, line: int, field: str, got: str | None) -> None:
    with pytest.raises(AISFormatError) as caught:
        read_ais(fixture_files[name])
    error = caught.value
    assert (error.file, error.line, error.field) == (str(fixture_files[name]), line, field)
    assert "expected" in str(error)
    if got is not None:
        assert error.got == got


def test_bad_rows_can_be_collected_and_left_out(fixture_files: dict[str, Path]) -> None:
    problems: list[AISFormatError] = []
    table = read_marinecadastre(fixture_files["bad_number.csv"], problems=problems)
    assert [(p.line, p.field) for p in problems] == [(4, "SOG")]
    assert len(table) == len(ALPHA_TRACK) - 1 and 4 not in set(table["line"])


def test_missing_or_fractional_mmsi(tmp_path: Path) -> None:
    path = tmp_path / "mmsi.csv"
    path.write_text("m,t,y,x\n563000101,2022-03-02T01:30:00,1.25,103.9\n,2022-03-02T01:30:10,1.25,103.9\n")
    with pytest.raises(AISFormatError, match="integer MMSI of at most 9 digits") as caught:
        read_csv_mapped(path, {"mmsi": "m", "time": "t", "lat": "y", "lon": "x"})
    assert caught.value.line == 3


def test_dialect_validation() -> None:
    with pytest.raises(ValueError, match="required"):
        CsvDialect("x", {"mmsi": "a", "time": "b", "lat": "c"})
    with pytest.raises(ValueError, match="unknown field"):
        CsvDialect("x", {"mmsi": "a", "time": "b", "lat": "c", "lon": "d", "speed": "e"})
    with pytest.raises(ValueError, match="speed_scale"):
        CsvDialect("x", {"mmsi": "a", "time": "b", "lat": "c", "lon": "d"}, speed_scale=0.0)


TIME_CASES = [
    # (fixture, column index of the time, the bad cell in data row 2 = file line 3)
    ("marinecadastre.csv", 1, "-1"),
    ("marinecadastre.csv", 1, "2263-01-01T00:00:00"),
    ("marinecadastre.csv", 1, "1677-09-21T00:00:00"),
    ("marinecadastre.csv", 1, "1999-12-31T23:59:59"),
    ("marinecadastre.csv", 1, "inf"),
    ("marinecadastre_2024.csv", 1, "2263-01-01 00:00:00"),
    ("dma.csv", 0, "01/01/2263 00:00:00"),
    ("marinetraffic.csv", 5, "2263-01-01 00:00:00"),
]
UNIX_CASES = [("unix_s", "inf"), ("unix_s", "1e30"), ("unix_s", "-1"), ("unix_s", "2764800"), ("unix_ms", "1e20")]


@pytest.mark.parametrize(("name", "column", "cell"), TIME_CASES)
def test_times_outside_the_window_in_every_csv_reader(
    tmp_path: Path, fixture_files: dict[str, Path], name: str, column: int, cell: str
) -> None:
    lines = fixture_files[name].read_text().splitlines()
    sep = ";" if name == "marinetraffic.csv" else ","
    cells = lines[2].split(sep)
    cells[column] = cell
    lines[2] = sep.join(cells)
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(AISFormatError, match="from 2000-01-01 to 2100-01-01 UTC") as caught:
        _read(name, path)
    assert (caught.value.file, caught.value.line, caught.value.got) == (str(path), 3, cell)


@pytest.mark.parametrize(("time_format", "cell"), UNIX_CASES)
def test_unix_times_outside_the_window(tmp_path: Path, time_format: str, cell: str) -> None:
    path = tmp_path / "unix.csv"
    good = START_UNIX * (1000 if time_format == "unix_ms" else 1)
    path.write_text(f"id,t,y,x\n{ALPHA['mmsi']},{good},1.25,103.9\n{ALPHA['mmsi']},{cell},1.26,103.9\n")
    columns = {"mmsi": "id", "time": "t", "lat": "y", "lon": "x"}
    with pytest.raises(AISFormatError, match="from 2000-01-01 to 2100-01-01 UTC") as caught:
        read_csv_mapped(path, columns, time_format=time_format)
    assert (caught.value.line, caught.value.field, caught.value.got) == (3, "t", cell)


def test_bad_times_collected_and_left_out(fixture_files: dict[str, Path]) -> None:
    problems: list[AISFormatError] = []
    table = read_marinecadastre(fixture_files["bad_times.csv"], problems=problems)
    assert [(p.line, p.got) for p in problems] == [(3, "-1"), (4, "2263-01-01T00:00:00"), (5, "1999-12-31T23:59:59")]
    assert table["line"].tolist() == [2, 6, 7] and table["time"].notna().all()


def test_mmsi_and_navigational_status_are_checked(fixture_files: dict[str, Path]) -> None:
    path = fixture_files["bad_codes.csv"]
    with pytest.raises(AISFormatError, match=r"integer MMSI of at most 9 digits") as caught:
        read_marinecadastre(path)
    assert (caught.value.file, caught.value.line, caught.value.field, caught.value.got) == (str(path), 3, "MMSI", 1e20)
    problems: list[AISFormatError] = []
    table = read_marinecadastre(path, problems=problems)
    assert [(p.line, p.field) for p in problems] == [(3, "MMSI"), (5, "MMSI"), (4, "Status")]
    assert "navigational status 0-15" in str(problems[2]) and problems[2].got == 200
    assert (table["mmsi"] == ALPHA["mmsi"]).all() and (table["nav_status"] == 0).all() and len(table) == 3


def test_mmsi_with_leading_zeros_is_a_9_digit_code(tmp_path: Path) -> None:
    path = tmp_path / "zeros.csv"
    path.write_text("m,t,y,x\n002190047,2022-03-02T01:30:00,55.0,10.0\n")
    assert read_csv_mapped(path, {"mmsi": "m", "time": "t", "lat": "y", "lon": "x"})["mmsi"].tolist() == [2190047]


def test_unclosed_quote_names_its_line_even_when_collecting(fixture_files: dict[str, Path]) -> None:
    path = fixture_files["unclosed_quote.csv"]
    collected: list[AISFormatError] = []
    for problems in (None, collected):
        with pytest.raises(AISFormatError, match="quote never closed") as caught:
            read_ais(path, problems=problems)
        assert (caught.value.file, caught.value.line, caught.value.field) == (str(path), 4, "CSV")


def test_unclosed_quote_in_the_header(tmp_path: Path) -> None:
    path = tmp_path / "header.csv"
    path.write_text('MMSI,"BaseDateTime,LAT,LON\n563000101,2022-03-02T01:30:00,1.25,103.9\n')
    with pytest.raises(AISFormatError, match="quote never closed") as caught:
        read_marinecadastre(path)
    assert caught.value.line == 1


def test_bytes_that_are_not_utf8_name_their_line(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    lines = fixture_files["marinecadastre.csv"].read_text().splitlines()
    lines[3] = lines[3].replace("FIXTURE ALPHA", "FIXTURE \xc6LPHA")
    path = tmp_path / "latin1.csv"
    path.write_bytes(("\n".join(lines) + "\n").encode("latin-1"))
    with pytest.raises(AISFormatError, match="UTF-8") as caught:
        read_marinecadastre(path)
    assert (caught.value.line, caught.value.field) == (4, "encoding")
