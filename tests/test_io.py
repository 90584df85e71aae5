"""Files written over: a writer that fails leaves the old file."""

from __future__ import annotations

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from eadrl.io import save_figure_atomic, write_text_atomic


class BrokenFigure:
    """Writes half a file, then fails, as a figure whose drawing raises does."""

    def savefig(self, path: Path) -> None:
        Path(path).write_bytes(b"\x89PNG half")
        raise RuntimeError("drawing failed")


def test_a_figure_that_fails_to_save_leaves_the_old_one(tmp_path: Path) -> None:
    target = tmp_path / "figure.png"
    figure = Figure()
    figure.add_subplot().plot([0, 1], [1, 0])
    save_figure_atomic(figure, target)
    good = target.read_bytes()
    assert good.startswith(b"\x89PNG")
    with pytest.raises(RuntimeError, match="drawing failed"):
        save_figure_atomic(BrokenFigure(), target)
    assert target.read_bytes() == good and sorted(p.name for p in tmp_path.iterdir()) == ["figure.png"]


def test_text_is_written_as_utf8(tmp_path: Path) -> None:
    write_text_atomic(tmp_path / "page.html", "10° à tribord")
    assert (tmp_path / "page.html").read_bytes().decode("utf-8") == "10° à tribord"
