"""Step-for-step recordings of env outputs, shared by the sea and road regression tests (issue 13).

Each case of a test module yields canonical JSON lines (:func:`line`) of its resets and steps; a recording keeps a
64-bit digest (SHA-256, first 16 hex digits) of every line and the platform signature it was made on, and a fixture
holds one recording per signature (numpy's SIMD kernels change the last bits: an AVX-512 machine's sea steps differ
from an AVX2 machine's within a few steps). The test of a module compares a fresh run's digests with the recording
of its machine's signature (:func:`read_recording`, :func:`assert_lines_match`);
``python -m tests.envs.<world>.test_step_regression --record`` (or ``--print CASE``) goes through
:func:`command_line`.
"""

from __future__ import annotations

import ctypes
import gzip
import hashlib
import json
import platform
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest


def platform_signature() -> dict[str, Any]:
    """What bit-exact float results depend on: CPU architecture, numpy version and SIMD kernels, OpenBLAS kernels."""
    from numpy._core._multiarray_umath import __cpu_features__

    corename = "unknown"
    for library in sorted((Path(np.__file__).parent.parent / "numpy.libs").glob("libscipy_openblas*.so*")):
        try:
            function = ctypes.CDLL(str(library)).scipy_openblas_get_corename64_
        except (OSError, AttributeError):
            continue
        function.restype = ctypes.c_char_p
        corename = function().decode()
    simd = sorted(k for k, v in __cpu_features__.items() if v and k.startswith(("AVX", "FMA", "SSE4", "ASIMD", "SVE")))
    return {"machine": platform.machine(), "numpy": np.__version__, "simd": simd, "openblas_core": corename}


def canonical(value: Any) -> Any:
    """``value`` as JSON data that keeps every bit and every type (plain floats, ints, str, bool, None as they are)."""
    kind = type(value)
    if value is None or kind in (bool, int, str):
        return value
    if kind is float:
        return repr(value)  # exact, and NaN / inf survive
    if kind in (list, tuple):
        return [canonical(v) for v in value] if kind is list else {"tuple": [canonical(v) for v in value]}
    if kind is dict:
        return {"dict": [[canonical(k), canonical(v)] for k, v in value.items()]}  # keeps the key order
    if isinstance(value, np.ndarray):
        return {"ndarray": str(value.dtype), "shape": list(value.shape), "values": [repr(v) for v in value.ravel().tolist()]}
    if isinstance(value, np.generic):
        return {"numpy": str(value.dtype), "value": repr(value.item())}
    raise TypeError(f"no canonical form for {kind.__name__}: {value!r}")


def line(value: Any) -> str:
    return json.dumps(canonical(value), separators=(",", ":"))


def digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _recordings(fixture: Path) -> list[dict[str, Any]]:
    """The fixture's recordings, each ``{"signature": ..., "cases": ...}`` (none if the file does not exist)."""
    if not fixture.is_file():
        return []
    with gzip.open(fixture, "rt", encoding="utf-8") as file:
        return list(json.load(file)["recordings"])


def read_recording(fixture: Path, signature: dict[str, Any]) -> dict[str, list[str]]:
    """Per case, the digests of its lines recorded on ``signature``; the calling test is skipped where the fixture
    has no recording of it."""
    recordings = _recordings(fixture)
    for recording in recordings:
        if recording["signature"] == signature:
            return dict(recording["cases"])
    known = [recording["signature"] for recording in recordings]
    pytest.skip(f"no recording for this machine ({signature}) in {fixture.name}, only for {known}: record one")


def assert_lines_match(case: str, lines: Iterator[str], expected: list[str]) -> None:
    """The digests of a fresh run's ``lines`` equal the recorded ones, line for line and in number."""
    got = [digest(text) for text in lines]
    for index, (new, old) in enumerate(zip(got, expected, strict=False)):
        assert new == old, f"{case}: line {index} (0 = first reset) differs from the recording"
    assert len(got) == len(expected), f"{case}: {len(got)} lines, recorded {len(expected)}"


def command_line(cases: Mapping[str, Callable[[], Iterator[str]]], fixture: Path, signature: dict[str, Any]) -> None:
    """``--print CASE`` prints a case's lines; ``--record`` writes the recording of every case on this machine's
    ``signature`` to ``fixture`` (replacing an earlier one of the same signature, keeping the others')."""
    if "--print" in sys.argv:
        for text in cases[sys.argv[sys.argv.index("--print") + 1]]():
            print(text)
    elif "--record" in sys.argv:
        fixture.parent.mkdir(parents=True, exist_ok=True)
        recorded = {name: [digest(text) for text in case()] for name, case in cases.items()}
        others = [recording for recording in _recordings(fixture) if recording["signature"] != signature]
        with gzip.open(fixture, "wt", encoding="utf-8", compresslevel=9) as file:
            json.dump({"recordings": [*others, {"signature": signature, "cases": recorded}]}, file, separators=(",", ":"))
        print({name: len(lines) for name, lines in recorded.items()}, fixture.stat().st_size, "bytes")
