"""Property-based tests (hypothesis): random and garbled inputs raise only the documented errors.

* NMEA lines (sentences, tag blocks, time fields, Gatehouse wrappers, garbled) and CSV rows into the AIS readers:
  :class:`~eadrl.ais.errors.AISFormatError` (or a list of them), never another exception;
* scenario YAML: :class:`~eadrl.ais.errors.AISFormatError` naming the file;
* env configs (``MaritimeConfig`` / ``RoadConfig`` ``from_mapping``): ValueError or TypeError with a message;
* actions into the sea env's step: ValueError for a wrong shape or a NaN / infinite entry, else a step with finite
  observations and reward.

Every test sets ``max_examples`` and ``deadline``: 2,450 cases in all, within a few tens of seconds.
"""

from __future__ import annotations

import copy
import math
import string
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eadrl.ais import (
    AISFormatError,
    load_replay,
    read_ais,
    read_dma,
    read_marinecadastre,
    read_nmea,
    read_scenario_file,
)
from tests.ais.fixtures.generate import all_files

FIXTURES = all_files()
#: real sentences of the fixtures (with their tag blocks), the seeds of the garbled ones
NMEA_LINES = [line for line in FIXTURES["fixture.nmea"] + FIXTURES["gatehouse.nmea"] if line and not line.startswith("#")]
MARINECADASTRE_HEADER, *MARINECADASTRE_ROWS = FIXTURES["marinecadastre.csv"]
DMA_HEADER, *DMA_ROWS = FIXTURES["dma.csv"]
#: hypothesis settings of every test: the same examples on every run (a CI failure reproduces), no example database
#: written into the work tree, no deadline (the first call of a reader imports and warms up pandas and pyais)
BASE_SETTINGS: dict[str, Any] = {"derandomize": True, "database": None, "deadline": None}
#: of the tests that reuse the module's folder across examples
FILE_SETTINGS: dict[str, Any] = {**BASE_SETTINGS, "suppress_health_check": [HealthCheck.function_scoped_fixture]}

NUMBERS = st.one_of(
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["nan", "inf", "-inf", "1e30", "-1", "0", "", " ", "1e-320"]),
)
TEXT = st.text(alphabet=string.printable + "éø\x00\x7f", max_size=30)


def _only_format_errors(read: Callable[..., Any], path: Path, **kwargs: Any) -> None:
    """``read(path)`` raising and collecting only AISFormatError naming ``path`` (its warnings are allowed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # rate / base-station times and left-out lines warn
        try:
            read(path, **kwargs)
        except AISFormatError as error:
            assert str(path) in str(error)
        problems: list[AISFormatError] = []
        try:
            read(path, problems=problems, **kwargs)
        except AISFormatError as error:  # some problems end the file (an unclosed quote)
            assert str(path) in str(error)
    assert all(isinstance(problem, AISFormatError) and str(path) in str(problem) for problem in problems)


@st.composite
def garbled(draw: st.DrawFn, lines: list[str]) -> str:
    """One of ``lines`` cut, with characters replaced or inserted, or random text."""
    line = draw(st.sampled_from(lines))
    edit = draw(st.sampled_from(["keep", "cut", "replace", "insert", "random"]))
    if edit == "random":
        return draw(TEXT)
    if edit == "keep":
        return line
    k = draw(st.integers(0, len(line)))
    if edit == "cut":
        return line[:k]
    piece = draw(st.text(alphabet=string.printable.replace("\n", "").replace("\r", ""), min_size=1, max_size=4))
    return line[:k] + piece + line[k + (len(piece) if edit == "replace" else 0) :]


@st.composite
def timed_sentence(draw: st.DrawFn) -> str:
    """A fixture sentence with a random tag block, a leading or trailing time field, or a Gatehouse wrapper."""
    sentence = draw(st.sampled_from(NMEA_LINES)).split("\\")[-1]
    time = draw(st.one_of(NUMBERS.map(str), st.sampled_from(["1646184600", "1646184600000", "2263-01-01", "946684799"])))
    kind = draw(st.sampled_from(["tag", "bad tag", "leading", "trailing", "gatehouse"]))
    if kind == "tag":
        body = f"c:{time},s:X"
        checksum = 0
        for char in body:
            checksum ^= ord(char)
        return f"\\{body}*{checksum:02X}\\{sentence}"
    if kind == "bad tag":
        return f"\\c:{time}*{draw(st.text(string.hexdigits, max_size=3))}\\{sentence}"
    if kind == "leading":
        return f"{time};{sentence}"
    if kind == "trailing":
        return f"{sentence},{time}"
    fields = draw(st.lists(NUMBERS.map(str), min_size=0, max_size=8))
    return f"$PGHP,1,{','.join(fields)}*{draw(st.text(string.hexdigits, max_size=2))}\n{sentence}"


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("properties")


@settings(max_examples=500, **FILE_SETTINGS)
@given(
    lines=st.lists(
        st.one_of(garbled(NMEA_LINES), timed_sentence(), st.sampled_from(NMEA_LINES), st.binary(max_size=40)),
        min_size=1,
        max_size=12,
    ),
    times=st.sampled_from(["line", "base_station", "rate"]),
    auto=st.booleans(),
)
def test_nmea_readers_raise_only_format_errors(folder: Path, lines: list[str | bytes], times: str, auto: bool) -> None:
    path = folder / "random.nmea"
    path.write_bytes(b"\n".join(line if isinstance(line, bytes) else line.encode("utf-8", "surrogatepass") for line in lines))
    rate = {"rate_start": "2022-03-02T01:30:00Z", "rate_hz": 1.0} if times == "rate" else {}
    if auto:  # the format sniffed from the content (read_ais), else read as NMEA
        _only_format_errors(read_ais, path, format="auto", times=times, **rate)
    else:
        _only_format_errors(read_nmea, path, times=times, **rate)


@st.composite
def csv_row(draw: st.DrawFn, rows: list[str]) -> str:
    """A fixture row with some fields replaced by random numbers or text (quotes and separators included)."""
    fields = draw(st.sampled_from(rows)).split(",")
    for _ in range(draw(st.integers(0, 4))):
        k = draw(st.integers(0, len(fields) - 1))
        fields[k] = draw(st.one_of(NUMBERS.map(str), TEXT.filter(lambda t: "\n" not in t and "\r" not in t)))
    return ",".join(fields)


@settings(max_examples=150, **FILE_SETTINGS)
@given(rows=st.lists(csv_row(MARINECADASTRE_ROWS), min_size=1, max_size=6))
def test_marinecadastre_rows_raise_only_format_errors(folder: Path, rows: list[str]) -> None:
    path = folder / "random_mc.csv"
    path.write_text("\n".join([MARINECADASTRE_HEADER, *rows]) + "\n", encoding="utf-8", errors="surrogatepass")
    _only_format_errors(read_marinecadastre, path)


@settings(max_examples=150, **FILE_SETTINGS)
@given(rows=st.lists(csv_row(DMA_ROWS), min_size=1, max_size=6))
def test_dma_rows_raise_only_format_errors(folder: Path, rows: list[str]) -> None:
    path = folder / "random_dma.csv"
    path.write_text("\n".join([DMA_HEADER, *rows]) + "\n", encoding="utf-8", errors="surrogatepass")
    _only_format_errors(read_dma, path)


SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-(10**12), 10**12), st.floats(), TEXT)
VALUES = st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(TEXT, inner, max_size=3), max_leaves=6
)
SCENARIO_KEYS = (
    "name", "description", "ais", "time_window", "origin", "crs", "resample_step_s", "simplify_tolerance_m",
    "duration_s", "cleaning", "ego", "vessels", "extra",
)  # fmt: skip
GOOD_SCENARIO: dict[str, Any] = {
    "name": "random",
    "ais": {"path": "fixture.nmea", "format": "nmea"},
    "time_window": {"start": "2022-03-02T01:30:00Z", "end": "2022-03-02T01:31:30Z"},
    "origin": {"lat_deg": 1.2568, "lon_deg": 103.9492667},
    "crs": "EPSG:32648",
    "vessels": [{"name": "alpha", "mmsi": 563000101, "role": "controlled"}, {"name": "bravo", "mmsi": 563000202}],
}
#: values to put at a scenario key path: the fixture's own values with random ones
SCENARIO_VALUES = st.one_of(
    VALUES,
    st.sampled_from(["auto", "EPSG:4326", "EPSG:32610", "nmea", "csv", "skip", "raise", "2022-03-02T01:30:00Z", "1e400"]),
    st.fixed_dictionaries({"lat_deg": SCALARS, "lon_deg": SCALARS}),
    st.lists(st.dictionaries(st.sampled_from(["name", "mmsi", "role", "length_m", "beam_m", "x"]), SCALARS), max_size=3),
)


@st.composite
def scenario_mapping(draw: st.DrawFn) -> Any:
    """The fixture scenario with keys dropped, replaced or added at random (or a random YAML value)."""
    if draw(st.integers(0, 9)) == 0:
        return draw(VALUES)
    data = {key: copy.deepcopy(value) for key, value in GOOD_SCENARIO.items() if draw(st.integers(0, 9)) < 9}
    for _ in range(draw(st.integers(0, 3))):
        key = draw(st.sampled_from(SCENARIO_KEYS))
        parent = data
        if key in ("ais", "time_window", "origin") and isinstance(data.get(key), dict) and draw(st.booleans()):
            parent, key = data[key], draw(st.sampled_from([*data[key], "x"]))
        parent[key] = draw(SCENARIO_VALUES)
    return data


@settings(max_examples=300, **FILE_SETTINGS)
@given(data=scenario_mapping())
def test_scenario_files_raise_only_format_errors(folder: Path, data: Any) -> None:
    (folder / "fixture.nmea").write_text("\n".join(FIXTURES["fixture.nmea"]) + "\n")
    path = folder / "random.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True))
    try:
        read_scenario_file(path)
    except AISFormatError as error:
        assert str(error).startswith(str(path))
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a CRS far from the data, several track segments
        try:
            load_replay(path).scenario()
        except AISFormatError as error:
            assert str(error).startswith((str(path), str(folder / "fixture.nmea")))


@settings(max_examples=150, **FILE_SETTINGS)
@given(text=st.text(max_size=200) | st.binary(max_size=200))
def test_scenario_files_of_random_bytes_raise_only_format_errors(folder: Path, text: str | bytes) -> None:
    path = folder / "random_text.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
    try:
        read_scenario_file(path)
    except AISFormatError as error:
        assert str(error).startswith(str(path))


def _config_mappings(config_class: type) -> st.SearchStrategy[dict[Any, Any]]:
    import dataclasses

    names = [field.name for field in dataclasses.fields(config_class)]
    keys = st.one_of(st.sampled_from(names), st.sampled_from(names).map(lambda n: n + "_"), TEXT, st.integers())
    return st.dictionaries(keys, VALUES, max_size=4)


def _only_config_errors(config_class: type, data: dict[Any, Any]) -> None:
    try:
        config_class.from_mapping(data, source="random.yaml")
    except (TypeError, ValueError) as error:
        assert str(error).strip(), f"{type(error).__name__} without a message"


@settings(max_examples=400, **BASE_SETTINGS)
@given(data=_config_mappings(__import__("eadrl.envs.maritime.task", fromlist=["MaritimeConfig"]).MaritimeConfig))
def test_maritime_configs_raise_only_value_or_type_errors(data: dict[Any, Any]) -> None:
    from eadrl.envs.maritime.task import MaritimeConfig

    _only_config_errors(MaritimeConfig, data)


@settings(max_examples=400, **BASE_SETTINGS)
@given(data=_config_mappings(__import__("eadrl.envs.road.config", fromlist=["RoadConfig"]).RoadConfig))
def test_road_configs_raise_only_value_or_type_errors(data: dict[Any, Any]) -> None:
    from eadrl.envs.road.config import RoadConfig

    _only_config_errors(RoadConfig, data)


@pytest.fixture(scope="module")
def sea_env() -> Any:
    import gymnasium as gym

    import eadrl.envs  # noqa: F401  (registers the ids)

    env = gym.make("eadrl/SeaEncounter-v0").unwrapped
    env.reset(seed=0)
    return env


ACTION_ENTRIES = st.one_of(st.floats(-2.0, 2.0), st.floats(allow_nan=True, allow_infinity=True))


@settings(max_examples=400, **FILE_SETTINGS)
@given(
    actions=st.lists(
        st.one_of(st.lists(ACTION_ENTRIES, min_size=2, max_size=2), st.lists(ACTION_ENTRIES, max_size=4)),
        min_size=1,
        max_size=5,
    )
)
def test_sea_env_step_raises_only_documented_errors(sea_env: Any, actions: list[list[float]]) -> None:
    for action in actions:
        array = np.asarray(action, dtype=np.float64)
        if array.shape != (2,):
            with pytest.raises(ValueError, match=r"action must have shape \(2,\)"):
                sea_env.step(array)
            continue
        if not np.isfinite(array).all():
            with pytest.raises(ValueError, match="action must be finite"):
                sea_env.step(array)
            continue
        observation, reward, terminated, truncated, _ = sea_env.step(array)
        assert np.isfinite(observation).all() and np.all(np.abs(observation) <= 1.0) and math.isfinite(reward)
        if terminated or truncated:
            sea_env.reset(seed=int(min(abs(array[0]), 1.0) * 1e6))  # actions beyond 1 act as 1 (and may overflow)
