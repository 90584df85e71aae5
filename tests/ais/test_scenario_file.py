"""Scenario files: building scenarios from AIS fixtures, and a gallery of broken files with located errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from eadrl.ais import AISFormatError, LocalFrame, load_replay, load_scenario, read_scenario_file
from tests.ais.fixtures.generate import ALPHA, ALPHA_TRACK, BRAVO, BRAVO_TRACK, PEBGB

GOOD = """\
name: fixture_scene
description: three fixture vessels
ais:
  path: {ais}
  format: {format}
time_window:
  start: 2022-03-02T01:30:00Z
  end: 2022-03-02T01:31:30Z
origin: {{lat_deg: 1.2568, lon_deg: 103.9492667}}
crs: EPSG:32648
resample_step_s: 5.0
vessels:
  - name: alpha
    mmsi: 563000101
    role: controlled
  - name: bravo
    mmsi: 563000202
    role: replayed
  - {{name: charlie, mmsi: 563000303}}
"""


def write_scenario(
    folder: Path, fixture_files: dict[str, Path], text: str = GOOD, ais: str = "fixture.nmea", **fmt: str
) -> Path:
    """A scenario file in ``folder`` next to a copy of the AIS fixture ``ais``."""
    shutil.copy(fixture_files[ais], folder / ais)
    path = folder / "scene.yaml"
    path.write_text(text.format(ais=ais, format=fmt.get("format", "nmea")))
    return path


def test_scenario_from_the_nmea_fixture(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    replay = load_replay(write_scenario(tmp_path, fixture_files))
    scenario = replay.scenario()
    assert scenario.name == "fixture_scene" and scenario.description == "three fixture vessels"
    assert [(v.name, v.role) for v in scenario.vessels] == [
        ("alpha", "controlled"),
        ("bravo", "replayed"),
        ("charlie", "replayed"),
    ]
    assert replay.spec.ego == "alpha"  # the first controlled vessel
    assert scenario.duration_s == pytest.approx(1.2 * 90.0)
    frame = LocalFrame(*PEBGB, "EPSG:32648")
    alpha, bravo, _ = scenario.vessels
    # Lengths and beams from the static messages (types 5, 24, 19).
    assert (alpha.length_m, alpha.beam_m, bravo.length_m, bravo.beam_m) == (180.0, 32.0, 12.0, 4.0)
    assert replay.info["charlie"].ais_name == "FIXTURE CHARLIE" and replay.info["charlie"].ship_type == 52
    # The hull centre's offset from the antenna, from the antenna distances of types 5, 24 part B and 19.
    offsets = {name: replay.info[name].centre_offset_m for name in ("alpha", "bravo", "charlie")}
    assert offsets == {"alpha": (60.0, 0.0), "bravo": (2.0, 0.0), "charlie": (5.0, 0.0)}
    # The controlled vessel's preset path: its track simplified, from its first position to its last (hull centre:
    # 60 m ahead of the antenna along the heading).
    first, last = ALPHA_TRACK[0], ALPHA_TRACK[-1]
    psi = np.deg2rad([first[5], last[5]]) + frame.true_north_grid_bearing_rad
    expected = frame.to_ned([first[1], last[1]], [first[2], last[2]]) + 60.0 * np.column_stack((np.cos(psi), np.sin(psi)))
    np.testing.assert_allclose(alpha.waypoints_m, expected, atol=0.5)
    assert alpha.track is None and alpha.speed_m_s == pytest.approx(np.hypot(*(expected[1] - expected[0])) / 50.0, rel=1e-3)
    # The replayed vessel follows its fixes exactly at their times.
    assert bravo.track is not None
    truth = np.array(BRAVO_TRACK)
    position, heading, speed, inside = bravo.track.sample(truth[:, 0])
    assert inside.all()
    psi = np.deg2rad(125.0) + frame.true_north_grid_bearing_rad  # (8 - 4) / 2 = 2 m ahead of the antenna
    bravo_centre = frame.to_ned(truth[:, 1], truth[:, 2]) + 2.0 * np.array([np.cos(psi), np.sin(psi)])
    np.testing.assert_allclose(position, bravo_centre, atol=0.2)
    np.testing.assert_allclose(np.rad2deg(heading), 125.0 + np.rad2deg(frame.true_north_grid_bearing_rad), atol=1e-6)
    np.testing.assert_allclose(speed, 4.2 * 1852.0 / 3600.0, atol=1e-9)


def test_roles_can_be_chosen_when_building(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    replay = load_replay(write_scenario(tmp_path, fixture_files))
    scenario = replay.scenario(["bravo"])
    assert [v.role for v in scenario.vessels] == ["replayed", "controlled", "replayed"]
    with pytest.raises(ValueError, match="controlled: expected names among"):
        replay.scenario(["delta"])


def test_csv_source_through_a_column_mapping(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    text = GOOD.replace("format: {format}", "format: csv\n  sep: ';'\n  speed_scale: 0.1\n  time_format: '%Y-%m-%d %H:%M:%S'\n"
                        "  columns: {{mmsi: MMSI, time: TIMESTAMP_UTC, lat: LAT, lon: LON, sog_kn: SPEED_KNOTSX10, "
                        "cog_deg: COURSE, heading_deg: HEADING}}")  # fmt: skip
    text = text[: text.index("  - name: bravo")]
    scenario = load_scenario(write_scenario(tmp_path, fixture_files, text, ais="marinetraffic.csv"))
    (alpha,) = scenario.vessels
    assert alpha.length_m is None  # no static columns mapped: the simulator's model length applies
    assert alpha.speed_m_s == pytest.approx(5.6, abs=0.1)


@pytest.mark.parametrize("ais", ["marinecadastre.csv", "dma.csv", "fixture.nmea"])
def test_auto_format(tmp_path: Path, fixture_files: dict[str, Path], ais: str) -> None:
    text = GOOD[: GOOD.index("  - name: bravo")]
    scenario = load_scenario(write_scenario(tmp_path, fixture_files, text, ais=ais, format="auto"))
    assert scenario.vessels[0].length_m == 180.0


def _error(tmp_path: Path, fixture_files: dict[str, Path], text: str, ais: str = "fixture.nmea") -> AISFormatError:
    with pytest.raises(AISFormatError) as caught:
        load_replay(write_scenario(tmp_path, fixture_files, text, ais=ais))
    return caught.value


GALLERY = [
    # (what, replace this, with this, field, line, words in the message)
    ("unknown MMSI", "mmsi: 563000202", "mmsi: 563999999", "vessels[1].mmsi", 17, "an MMSI present in fixture.nmea"),
    ("unknown key", "resample_step_s:", "resample_stepsize_s:", "resample_stepsize_s", 11, "one of the keys"),
    ("bad role", "role: replayed", "role: own", "vessels[1].role", 18, "one of ['controlled', 'replayed']"),
    ("missing key", "name: fixture_scene\n", "", "name", None, "required key"),
    ("bad time", "start: 2022-03-02T01:30:00Z", "start: yesterday", "time_window.start", 7, "ISO 8601"),
    ("end before start", "end: 2022-03-02T01:31:30Z", "end: 2022-03-02T01:00:00Z", "time_window.end", 8, "a time after"),
    ("missing AIS file", "path: {ais}", "path: nowhere.nmea", "ais.path", 4, "an existing AIS file"),
    ("bad MMSI", "mmsi: 563000101", "mmsi: 56300010", "vessels[0].mmsi", 14, "a 9-digit MMSI"),
    ("duplicate name", "name: bravo", "name: alpha", "vessels[1].name", 16, "a name not used by vessels[0]"),
    ("bad number", "resample_step_s: 5.0", "resample_step_s: fast", "resample_step_s", 11, "a finite number"),
    ("geographic CRS", "crs: EPSG:32648", "crs: EPSG:4326", "crs", 10, "projected CRS"),
    ("unknown CRS", "crs: EPSG:32648", "crs: EPSG:nonsense", "crs", 10, "projected CRS"),
    ("bad cleaning", "crs: EPSG:32648", "crs: EPSG:32648\ncleaning: {{max_gap_s: -5}}", "cleaning", 11, "max_gap_s"),
    ("unknown ego", "crs: EPSG:32648", "crs: EPSG:32648\nego: delta", "ego", 11, "one of ['alpha', 'bravo', 'charlie']"),
    ("CSV options on NMEA", "format: {format}", "format: {format}\n  sep: ';'", "ais.sep", 6, "no CSV options"),
    ("unknown times", "format: {format}", "format: {format}\n  times: gps", "ais.times", 6, "one of ['line', 'base_station'"),
    (
        "rate without times rate",
        "format: {format}",
        "format: {format}\n  rate_hz: 2",
        "ais.rate_hz",
        6,
        "unless ais.times is 'rate'",
    ),
    (
        "rate without a start",
        "format: {format}",
        "format: {format}\n  times: rate\n  rate_hz: 2",
        "ais.rate_start",
        3,
        "required",
    ),
    (
        "rate start before 2000",
        "format: {format}",
        "format: {format}\n  times: rate\n  rate_start: 1970-02-02T00:00:00Z\n  rate_hz: 2",
        "ais.rate_start",
        7,
        "a time from 2000-01-01",
    ),
    (
        "zero rate",
        "format: {format}",
        "format: {format}\n  times: rate\n  rate_start: 2022-03-02T01:30:00Z\n  rate_hz: 0",
        "ais.rate_hz",
        8,
        "a number > 0",
    ),
]


@pytest.mark.parametrize(("what", "old", "new", "field", "line", "words"), GALLERY, ids=[g[0] for g in GALLERY])
def test_broken_scenario_files(
    tmp_path: Path, fixture_files: dict[str, Path], what: str, old: str, new: str, field: str, line: int | None, words: str
) -> None:
    assert old in GOOD, what
    error = _error(tmp_path, fixture_files, GOOD.replace(old, new))
    assert (error.file, error.field, error.line) == (str(tmp_path / "scene.yaml"), field, line)
    assert words in str(error) and "expected" in str(error)


def _alpha_only(ais_lines: str) -> str:
    """GOOD with ALPHA only and these lines in place of ``format: {format}``."""
    text = GOOD.replace("format: {format}", ais_lines)
    return text[: text.index("  - name: bravo")]


def test_receiver_log_timed_by_its_base_station(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    path = write_scenario(tmp_path, fixture_files, _alpha_only("format: auto\n  times: base_station"), ais="receiver_log.txt")
    with pytest.warns(UserWarning, match="base-station"):
        replay = load_replay(path)
    assert replay.tracks["alpha"].time_s[-1] == pytest.approx(50.0) and replay.info["alpha"].length_m == 180.0
    path.write_text(path.read_text().replace("times: base_station", "times: line"))
    with pytest.raises(AISFormatError, match=r"receiver_log\.txt:2: time: .*uptime counter"):
        load_replay(path)


def test_receiver_log_at_an_assumed_rate(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    text = _alpha_only("format: nmea\n  times: rate\n  rate_start: 2022-03-02T01:30:00Z\n  rate_hz: 0.5")
    with pytest.warns(UserWarning, match="assumed receive times"):
        replay = load_replay(write_scenario(tmp_path, fixture_files, text, ais="receiver_log.txt"))
    assert replay.tracks["alpha"].time_s[-1] == pytest.approx(20.0)  # line 12 at 22 s: the 5 s grid ends at 20 s


def test_times_options_on_a_csv_file(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    error = _error(tmp_path, fixture_files, _alpha_only("format: auto\n  times: base_station"), ais="marinecadastre.csv")
    assert (error.field, error.line) == ("ais.times", 6) and "unless the AIS file is NMEA" in str(error)


def test_bad_csv_times_skipped_with_a_warning(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    path = write_scenario(tmp_path, fixture_files, _alpha_only("format: auto"), ais="bad_times.csv")
    with pytest.raises(AISFormatError, match=r"bad_times\.csv:3: BaseDateTime: expected .* from 2000-01-01"):
        load_replay(path)
    path.write_text(path.read_text().replace("format: auto", "format: auto\n  on_error: skip"))
    with pytest.warns(UserWarning, match=r"3 broken line\(s\) left out"):
        replay = load_replay(path)
    assert replay.tracks["alpha"].time_s[0] == 0.0 and replay.tracks["alpha"].time_s[-1] == pytest.approx(50.0)


def test_bad_column_mapping(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    text = GOOD.replace("format: {format}", "format: csv\n  columns: {{mmsi: MMSI, time: TIMESTAMP_UTC, lat: LAT}}")
    error = _error(tmp_path, fixture_files, text, ais="marinetraffic.csv")
    assert (error.field, error.line) == ("ais.columns", 6) and "['lon'] are required" in str(error)


def test_invalid_yaml_names_the_line(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    error = _error(tmp_path, fixture_files, GOOD.replace("  - name: bravo", "  - name: bravo\n   bad: [indent"))
    assert error.field == "YAML" and error.line == 17


def test_empty_time_window_names_the_ais_file(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    text = GOOD.replace("2022-03-02T01:30:00Z", "2022-03-03T01:30:00Z").replace("2022-03-02T01:31:30Z", "2022-03-03T02:00:00Z")
    error = _error(tmp_path, fixture_files, text)
    assert (error.file, error.field, error.line) == (str(tmp_path / "fixture.nmea"), "time", None)
    assert "positions from 2022-03-02T01:30:00+00:00 to 2022-03-02T01:31:30+00:00" in str(error)


def test_vessel_without_positions_in_the_window(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    # On a 40 s grid, charlie (reports at 0-30 s) has one grid time; the others span 0 and 40 s.
    text = GOOD.replace("2022-03-02T01:31:30Z", "2022-03-02T01:30:40Z").replace(
        "resample_step_s: 5.0", "resample_step_s: 40.0"
    )
    error = _error(tmp_path, fixture_files, text)
    assert (error.field, error.line) == ("vessels[2].mmsi", 19)
    assert "at least two cleaned positions" in str(error)


def test_controlled_vessel_must_be_recorded_from_the_window_start(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    text = GOOD.replace("2022-03-02T01:30:00Z", "2022-03-02T01:29:00Z")
    replay = load_replay(write_scenario(tmp_path, fixture_files, text))
    with pytest.raises(AISFormatError, match="recorded from the window start") as caught:
        replay.scenario()
    assert (caught.value.field, caught.value.line) == ("vessels[0].role", 15)
    with pytest.raises(AISFormatError, match="60 s later"):
        replay.scenario(["charlie"])


def test_stationary_vessels(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    csv = tmp_path / "still.csv"
    csv.write_text(
        "m,t,y,x\n"
        + "".join(f"563000101,2022-03-02T01:30:{s:02d},1.2568,103.9492667\n" for s in (0, 10, 20))
        + "".join(f"563000202,2022-03-02T01:30:{s:02d},{1.26 + s * 1e-5:.5f},103.9492667\n" for s in (0, 10, 20))
    )
    text = GOOD.replace("format: {format}", "format: csv\n  columns: {{mmsi: m, time: t, lat: y, lon: x}}")
    text = text[: text.index("  - {{name: charlie")]
    shutil.copy(csv, tmp_path / "still_copy.csv")
    path = tmp_path / "scene.yaml"
    path.write_text(text.format(ais="still_copy.csv"))
    replay = load_replay(path)
    with pytest.raises(AISFormatError, match="a controlled vessel that moves"):
        replay.scenario()
    scenario = replay.scenario(["bravo"])  # alpha replayed: anchored vessels replay fine
    assert scenario.vessels[0].role == "replayed" and np.hypot(*np.diff(scenario.vessels[0].waypoints_m, axis=0)[0]) == 1.0


def test_skip_broken_lines_with_a_warning(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    path = write_scenario(tmp_path, fixture_files, ais="missing_fragment.nmea")
    with pytest.raises(AISFormatError, match=r"missing_fragment\.nmea:2: fragment"):
        load_replay(path)
    path.write_text(path.read_text().replace("format: nmea", "format: nmea\n  on_error: skip"))
    with pytest.warns(UserWarning, match="1 broken line"):
        replay = load_replay(path)
    assert replay.info["alpha"].length_m is None  # its only type 5 message was incomplete
    assert replay.scenario().vessels[0].length_m is None  # the simulator's model length applies


def test_read_scenario_file_checks_without_reading_ais(tmp_path: Path, fixture_files: dict[str, Path]) -> None:
    spec = read_scenario_file(write_scenario(tmp_path, fixture_files))
    assert [v.mmsi for v in spec.vessels] == [ALPHA["mmsi"], BRAVO["mmsi"], 563000303]
    assert spec.lines["vessels[1].mmsi"] == 17 and spec.crs == "EPSG:32648"
