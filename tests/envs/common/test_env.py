"""The action check every navigation env applies before it steps."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from eadrl.envs.common.env import validate_actions


def test_huge_finite_actions_are_clipped_not_refused() -> None:
    # their sum overflows to inf, which alone must not make the action "not finite"
    np.testing.assert_array_equal(validate_actions([1e308, 1e308], (2,)), [1.0, 1.0])


@pytest.mark.parametrize("action", [[np.inf, -np.inf], [np.nan, 0.0], [0.0, -np.inf]])
def test_non_finite_actions_are_refused_without_a_numpy_warning(action: list[float]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="action must be finite"):
            validate_actions(action, (2,))
