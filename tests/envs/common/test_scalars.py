"""clamp is ``min(max(x, lo), hi)`` bit for bit."""

from __future__ import annotations

import itertools
import math
import struct

from eadrl.envs.common.scalars import clamp

#: special values: infinities, signed zeros, NaN, subnormals, and ordinary numbers on either side
VALUES = (-math.inf, -2.0, -1.0, -0.5, -5e-324, -0.0, 0.0, 5e-324, 0.5, 1.0, 2.0, math.inf, math.nan)


def bits(value: float) -> bytes:
    return struct.pack("<d", value)


def test_clamp_is_min_of_max_bit_for_bit() -> None:
    for x, lo, hi in itertools.product(VALUES, repeat=3):
        if lo <= hi:
            assert bits(clamp(x, lo, hi)) == bits(min(max(x, lo), hi)), (x, lo, hi)


def test_clamp_keeps_integers() -> None:
    assert clamp(5, 0, 3) == 3 and clamp(-1, 0, 3) == 0
    assert type(clamp(2, 0, 3)) is int
