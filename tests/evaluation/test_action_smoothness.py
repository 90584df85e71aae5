"""``scripts/action_smoothness.py``: saturation and step-to-step change of the actions in trace rows, by hand."""

from __future__ import annotations

import pandas as pd
import pytest

from tests.script_loading import load_script, run_script


def test_saturation_and_change_are_taken_per_agent_and_episode() -> None:
    # episode 0, agent a: 1.0, -1.0, -1.0 (changes 4, 0); agent b: 0.0, 0.5 (change 0.25);
    # episode 1, agent a: 0.95 alone (no change). The row order is shuffled: steps are sorted first.
    trace = pd.DataFrame(
        {
            "episode": [0, 0, 0, 0, 0, 1],
            "agent": ["a", "b", "a", "b", "a", "a"],
            "step": [2, 1, 0, 0, 1, 0],
            "action_heading": [-1.0, 0.5, 1.0, 0.0, -1.0, 0.95],
            "speed_m_s": [5.0] * 6,
        }
    )
    table = load_script("action_smoothness").action_smoothness(trace)
    assert list(table.index) == ["action_heading"]
    row = table.loc["action_heading"]
    assert row.saturated == pytest.approx(4 / 6)
    assert row.mean_squared_change == pytest.approx((4.0 + 0.0 + 0.25) / 3)
    assert row.mean_abs == pytest.approx((1.0 + 1.0 + 1.0 + 0.0 + 0.5 + 0.95) / 6)


def test_a_trace_without_actions_is_refused() -> None:
    with pytest.raises(ValueError, match="action_"):
        load_script("action_smoothness").action_smoothness(pd.DataFrame({"episode": [0], "agent": ["a"], "step": [0]}))


def test_a_classical_policy_on_two_sea_episodes() -> None:
    result = run_script("action_smoothness", "--suite", "sea-encounters", "--episodes", "2", "--models", "los")
    assert result.returncode == 0, result.stderr
    rows = [line for line in result.stdout.splitlines() if line.startswith("| los |")]
    # LOS acts with the zero action: nothing saturated, no change
    assert [row.split(" | ")[2:4] for row in rows] == [["0.000", "0.0000"], ["0.000", "0.0000"]]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--suite", "no-such-suite", "--models", "los"], "unknown suite 'no-such-suite'"),
        (["--suite", "ebg", "--episodes", "0", "--models", "los"], "--episodes must be at least 1, got 0"),
        (["--suite", "ebg", "--models", "no/such/model.zip"], "no saved model at no/such/model.zip"),
        (["--suite", "ebg", "--models", "no-such-controller"], "no-such-controller"),
    ],
)
def test_bad_arguments_stop_with_one_clear_line(args: list[str], message: str) -> None:
    result = run_script("action_smoothness", *args)
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr
