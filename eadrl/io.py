"""Atomic file writes: a file written over is either the old one or the complete new one, never half of either.

:func:`atomic_write` hands out a temporary path in the target's folder; when the block ends the temporary file is
flushed to disk (fsync) and renamed over the target (``os.replace``, atomic on one file system), and the folder is
synced so that the rename survives a crash. If the block raises, the temporary file is removed and the target is
left as it was.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


@contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write to; on success it replaces ``path``.

    The temporary name keeps ``path``'s suffix, so writers that choose a format by suffix (pandas, SB3's ``.zip``)
    behave as for ``path`` itself.

    :raises FileNotFoundError: the block wrote nothing at the temporary path
    """
    target = Path(path)
    temporary = target.with_name(f".{target.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp{target.suffix}")
    try:
        yield temporary
        if not temporary.is_file():
            raise FileNotFoundError(f"{target}: nothing was written to its temporary file {temporary}")
        with open(temporary, "r+b") as written:
            os.fsync(written.fileno())
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    if os.name == "posix":  # the rename itself reaches the disk once the folder is synced
        folder = os.open(target.parent, os.O_RDONLY)
        try:
            os.fsync(folder)
        finally:
            os.close(folder)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` through :func:`atomic_write`."""
    with atomic_write(path) as temporary:
        temporary.write_text(text, encoding="utf-8")


def save_figure_atomic(figure: Any, path: str | os.PathLike[str]) -> None:
    """``figure.savefig(path)`` (a matplotlib figure) through :func:`atomic_write`; the format follows the suffix."""
    with atomic_write(path) as temporary:
        figure.savefig(temporary)
