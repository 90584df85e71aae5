"""``tests/step_recording.py``: one recording per platform signature in a fixture, read and recorded by signature."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.step_recording import command_line, digest, read_recording

CASES = {"one": lambda: iter(["a", "b"]), "two": lambda: iter(["c"])}


def test_each_signature_reads_and_records_its_own_recording(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fixture = tmp_path / "steps.json.gz"
    monkeypatch.setattr(sys, "argv", ["prog", "--record"])
    command_line(CASES, fixture, {"machine": "A"})
    command_line({"one": lambda: iter(["x"]), "two": lambda: iter([])}, fixture, {"machine": "B"})
    assert read_recording(fixture, {"machine": "A"}) == {"one": [digest("a"), digest("b")], "two": [digest("c")]}
    assert read_recording(fixture, {"machine": "B"}) == {"one": [digest("x")], "two": []}
    command_line({"one": lambda: iter(["y"]), "two": lambda: iter([])}, fixture, {"machine": "B"})  # B's replaced
    assert read_recording(fixture, {"machine": "B"})["one"] == [digest("y")]
    assert read_recording(fixture, {"machine": "A"})["one"] == [digest("a"), digest("b")]  # A's kept
    with pytest.raises(pytest.skip.Exception, match="no recording for this machine"):
        read_recording(fixture, {"machine": "C"})
