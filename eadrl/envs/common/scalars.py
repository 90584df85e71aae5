"""Bounding a Python number, in the per-step code of the worlds.

On CPython 3.11 ``min(max(x, lo), hi)`` costs two builtin calls (each packs its arguments and parses keywords: about
a thousand instructions), and the road's step bounds a dozen numbers per SUMO step; :func:`clamp` is one Python call
with two comparisons, a quarter of that, and gives the same result bit for bit.
"""

from __future__ import annotations

from typing import TypeVar

Number = TypeVar("Number", int, float)


def clamp(x: Number, lo: Number, hi: Number) -> Number:
    """``min(max(x, lo), hi)`` for ``lo <= hi``, bit for bit (NaN stays NaN, a tie keeps ``x``), in ``x``'s unit."""
    return lo if x < lo else hi if x > hi else x
