"""Speed of AIS ingestion: NMEA and CSV reader throughput, and the build time of the Singapore EBG scenario.

Generates (in a temporary folder, not timed):

* an NMEA file of ``--messages`` AIS messages with tag-block times: 85 % type 1 (Class A), 10 % type 18
  (Class B), 5 % type 5 (two sentences each), encoded with pyais, 200 vessels;
* a MarineCadastre-style CSV (the legacy 17-column header) of ``--csv-rows`` rows.

Then times, best and median of ``--repeat`` runs: :func:`eadrl.ais.read_nmea`, :func:`eadrl.ais.read_marinecadastre`,
and :func:`eadrl.ais.load_replay` + :meth:`~eadrl.ais.scenario_file.Replay.scenario` on
``maritime_scenarios/singapore_ebg.yaml`` (read, clean, project, resample, simplify five tracks). Prints a
markdown table with the machine and date. Usage::

    python benchmarks/bench_ais.py --messages 100000 --csv-rows 1000000 --repeat 5
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyais
from machine import cpu_name
from pyais.encode import encode_dict
from pyais.messages import TagBlock

from eadrl.ais import load_replay, read_marinecadastre, read_nmea
from eadrl.ais.envs import SINGAPORE_EBG_FILE

START_UNIX = int(datetime(2022, 3, 2, tzinfo=UTC).timestamp())


def write_nmea(path: Path, messages: int, seed: int) -> int:
    """Write ``messages`` AIS messages (as NMEA lines with tag blocks); return the number of lines."""
    rng = np.random.default_rng(seed)
    lines = []
    for k in range(messages):
        mmsi = 563000000 + int(rng.integers(200))
        tag_fields: dict[str, Any] = {"receiver_timestamp": START_UNIX + k // 20, "source_station": "BENCH"}
        tag = "\\" + TagBlock.create(**tag_fields).decode() + "\\"
        draw = rng.random()
        fields: dict[str, Any]
        if draw < 0.05:
            fields = {"type": 5, "mmsi": mmsi, "shipname": f"BENCH {mmsi % 1000}", "ship_type": 70, "to_bow": 120,
                      "to_stern": 30, "to_port": 12, "to_starboard": 12, "destination": "SG PEBGB"}  # fmt: skip
            sentences = encode_dict(fields, talker_id="AI", sentence_type="VDM", seq_id=k % 10)
        else:
            fields = {
                "type": 18 if draw < 0.15 else 1, "mmsi": mmsi, "lat": 1.2 + 0.1 * rng.random(),
                "lon": 103.8 + 0.2 * rng.random(), "speed": round(20 * rng.random(), 1),
                "course": round(360 * rng.random(), 1) % 360, "heading": int(rng.integers(360)), "second": k % 60,
            }  # fmt: skip
            sentences = encode_dict(fields, talker_id="AI", sentence_type="VDM")
        lines += [tag + s for s in sentences]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return len(lines)


def write_marinecadastre(path: Path, rows: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    mmsi = 563000000 + rng.integers(0, 2000, rows)
    times = pd.Timestamp("2022-03-02") + pd.to_timedelta(np.sort(rng.integers(0, 86400, rows)), unit="s")
    table = pd.DataFrame(
        {
            "MMSI": mmsi, "BaseDateTime": times.strftime("%Y-%m-%dT%H:%M:%S"), "LAT": np.round(rng.uniform(1.1, 1.4, rows), 5),
            "LON": np.round(rng.uniform(103.6, 104.2, rows), 5), "SOG": np.round(rng.uniform(0, 20, rows), 1),
            "COG": np.round(rng.uniform(0, 360, rows), 1), "Heading": rng.integers(0, 360, rows),
            "VesselName": [f"VESSEL {m % 2000}" for m in mmsi], "IMO": "IMO9000001", "CallSign": "9V0000",
            "VesselType": 70, "Status": 0, "Length": 180, "Width": 30, "Draft": 10.5, "Cargo": 70, "TransceiverClass": "A",
        }
    )  # fmt: skip
    table.to_csv(path, index=False)


def timed(function: Callable[[], object], repeat: int) -> tuple[float, float, object]:
    """(best [s], median [s], last result) of ``repeat`` calls."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=100_000, help="AIS messages in the NMEA file (>= 100000)")
    parser.add_argument("--csv-rows", type=int, default=1_000_000, help="rows in the CSV file (>= 100000)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        nmea, csv = Path(folder) / "bench.nmea", Path(folder) / "bench.csv"
        lines = write_nmea(nmea, args.messages, args.seed)
        write_marinecadastre(csv, args.csv_rows, args.seed)
        nmea_best, nmea_median, table = timed(lambda: read_nmea(nmea), args.repeat)
        assert isinstance(table, pd.DataFrame) and len(table) == args.messages
        csv_best, csv_median, table = timed(lambda: read_marinecadastre(csv), args.repeat)
        assert isinstance(table, pd.DataFrame) and len(table) == args.csv_rows
    load_best, load_median, replay = timed(lambda: load_replay(SINGAPORE_EBG_FILE), args.repeat)
    build_best, build_median, _ = timed(lambda: replay.scenario(), args.repeat)  # type: ignore[attr-defined]
    ebg_lines = len(SINGAPORE_EBG_FILE.with_suffix(".nmea").read_text().splitlines())

    print(
        f"AIS ingestion, {datetime.now(UTC):%Y-%m-%d %H:%M} UTC; {cpu_name()}, {os.cpu_count()} cores; Python "
        f"{platform.python_version()}, pyais {pyais.__version__}, pandas {pd.__version__}; best / median of {args.repeat}"
    )
    rows = [
        ("measurement", "size", "best", "median", "throughput (best)", "target"),
        (
            "`read_nmea` (tag blocks; 85 % type 1, 10 % type 18, 5 % type 5)",
            f"{args.messages:,} messages, {lines:,} lines",
            f"{nmea_best:.2f} s",
            f"{nmea_median:.2f} s",
            f"{args.messages / nmea_best:,.0f} msg/s",
            ">= 50,000 msg/s",
        ),
        (
            "`read_marinecadastre` (legacy header)",
            f"{args.csv_rows:,} rows",
            f"{csv_best:.2f} s",
            f"{csv_median:.2f} s",
            f"{args.csv_rows / csv_best:,.0f} rows/s",
            ">= 500,000 rows/s",
        ),
        (
            "`load_replay(singapore_ebg.yaml)` (read, clean, project, resample)",
            f"{ebg_lines:,} lines, 5 vessels",
            f"{load_best * 1e3:.0f} ms",
            f"{load_median * 1e3:.0f} ms",
            "",
            "",
        ),
        (
            "`Replay.scenario()` (simplify paths, build the Scenario)",
            "5 vessels",
            f"{build_best * 1e3:.2f} ms",
            f"{build_median * 1e3:.2f} ms",
            "",
            "",
        ),
    ]
    print()
    for k, row in enumerate(rows):
        print("| " + " | ".join(row) + " |")
        if k == 0:
            print("|" + "---|" * len(row))


if __name__ == "__main__":
    main()
