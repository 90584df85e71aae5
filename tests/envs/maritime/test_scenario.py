"""Scenario description: validation of vessels, manoeuvres and scenarios, and re-roling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import box

from eadrl.envs.maritime.land import LandMap
from eadrl.envs.maritime.scenario import Manoeuvre, Scenario, VesselSpec

PATH = np.array([[0.0, 0.0], [1000.0, 0.0]])


def vessel(name: str, start_north_m: float = 0.0, **kwargs: object) -> VesselSpec:
    waypoints = PATH + np.array([start_north_m, 0.0])
    return VesselSpec(name, waypoints, 5.0, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"waypoints_m": np.zeros((1, 2))}, "waypoints_m: expected shape"),
        ({"waypoints_m": [[0, 0], [0, 0]]}, "zero-length segment"),
        ({"waypoints_m": [[0, 0], [np.inf, 0]]}, "finite"),
        ({"waypoints_m": [["a", 0], [1, 0]]}, "expected a \\(K, 2\\) array of numbers"),
        ({"speed_m_s": 0.0}, "speed_m_s"),
        ({"role": "agent"}, "role"),
        ({"length_m": -1.0}, "length_m"),
        ({"beam_m": float("nan")}, "beam_m"),
        ({"colregs_compliant": False}, "scripted vessels only"),
        ({"manoeuvres": (Manoeuvre(10.0),)}, "scripted vessels only"),
        ({"role": "scripted", "manoeuvres": (Manoeuvre(10.0), Manoeuvre(10.0))}, "strictly increasing"),
        ({"role": "scripted", "manoeuvres": ("turn",)}, "Manoeuvre objects"),
    ],
)
def test_vessel_spec_validation_names_vessel_and_field(kwargs: dict[str, object], message: str) -> None:
    fields: dict[str, object] = {"name": "alpha", "waypoints_m": PATH, "speed_m_s": 5.0} | kwargs
    with pytest.raises(ValueError, match=f"vessel 'alpha'.*{message}"):
        VesselSpec(**fields)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="name"):
        VesselSpec("", PATH, 5.0)


def test_vessel_spec_copies_and_compares_by_value() -> None:
    source = np.array([[0.0, 0.0], [0.0, 100.0]])
    a = VesselSpec("a", source, 3.0)
    source[1, 1] = 5.0
    assert a.waypoints_m[1, 1] == 100.0 and not a.waypoints_m.flags.writeable
    assert a.initial_heading_rad == pytest.approx(math.pi / 2)
    np.testing.assert_array_equal(a.start_m, [0.0, 0.0])
    b = VesselSpec("a", [[0, 0], [0, 100]], 3.0)
    assert a == b and hash(a) == hash(b)
    assert a != VesselSpec("a", [[0, 0], [0, 101]], 3.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"time_s": -1.0}, "time_s"),
        ({"time_s": 1.0, "heading_change_rad": 4.0}, "heading_change_rad"),
        ({"time_s": 1.0, "speed_m_s": -0.5}, "speed_m_s"),
    ],
)
def test_manoeuvre_validation(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Manoeuvre(**kwargs)


def test_scenario_validation() -> None:
    with pytest.raises(ValueError, match="at least one vessel"):
        Scenario("s", (), 100.0)
    with pytest.raises(ValueError, match=r"unique.*\['a'\]"):
        Scenario("s", (vessel("a"), vessel("a", 5000.0)), 100.0)
    with pytest.raises(ValueError, match="at least one controlled vessel"):
        Scenario("s", (vessel("a", role="scripted"),), 100.0)
    with pytest.raises(ValueError, match="duration_s"):
        Scenario("s", (vessel("a"),), 0.0)
    with pytest.raises(ValueError, match=r"'a' and 'b' start 30\.0 m apart, expected more than 50\.0 m"):
        Scenario("s", (vessel("a"), vessel("b", 30.0)), 100.0)
    with pytest.raises(ValueError, match=r"start 80\.0 m apart, expected more than 90\.0 m"):
        Scenario("s", (vessel("a", length_m=100.0), vessel("b", 80.0, length_m=80.0)), 100.0)
    island = LandMap(box(-10.0, -10.0, 10.0, 10.0))
    with pytest.raises(ValueError, match=r"\['a'\] start on land"):
        Scenario("s", (vessel("a"),), 100.0, land=island)
    ok = Scenario("s", (vessel("a", role="scripted"), vessel("b", 100.0)), 100.0)
    assert ok.controlled_indices == (1,)


def test_with_roles() -> None:
    adverse = vessel("b", 500.0, role="scripted", colregs_compliant=False, manoeuvres=(Manoeuvre(5.0, 0.3),))
    scenario = Scenario("s", (vessel("a", role="scripted"), adverse, vessel("c", 1000.0)), 100.0)
    first = scenario.with_roles("first")
    assert first.controlled_indices == (0,)
    assert [v.role for v in first.vessels] == ["controlled", "scripted", "scripted"]
    assert first.vessels[1] == adverse
    everyone = scenario.with_roles("all")
    assert everyone.controlled_indices == (0, 1, 2)
    assert everyone.vessels[1].colregs_compliant and everyone.vessels[1].manoeuvres == ()
    for changed in (first, everyone):  # what the constructor would have built and checked
        assert changed == Scenario(changed.name, changed.vessels, changed.duration_s, changed.land, changed.description)
    with pytest.raises(ValueError, match="'first' or 'all'"):
        scenario.with_roles("some")  # type: ignore[arg-type]


def test_with_role_changes_the_role_only_and_checks_it_as_the_constructor_does() -> None:
    adverse = vessel("b", 500.0, role="scripted", colregs_compliant=False, manoeuvres=(Manoeuvre(5.0, 0.3),))
    controlled = adverse.with_role("controlled")
    assert controlled == VesselSpec("b", adverse.waypoints_m, adverse.speed_m_s)
    assert controlled.waypoints_m is adverse.waypoints_m and not controlled.waypoints_m.flags.writeable
    assert adverse.role == "scripted" and not adverse.colregs_compliant  # the original is unchanged
    with pytest.raises(ValueError, match="scripted vessels only"):
        adverse.with_role("controlled", colregs_compliant=False)
    with pytest.raises(ValueError, match="role: expected one of"):
        adverse.with_role("towed")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="strictly increasing"):
        adverse.with_role("scripted", manoeuvres=(Manoeuvre(5.0, 0.3), Manoeuvre(5.0, 0.1)))


# ---------------------------------------------------------------- generator
