"""The compiled (numba) kernels of the sea step against the numpy path (issue 13).

The kernels (:mod:`eadrl.envs.maritime.compiled`) compute the same model as the numpy path, but add up the terms in
another order (term by term instead of BLAS matrix products), so they agree up to rounding, not bit for bit. The
tolerance here, ``rtol = atol = 1e-9`` on whole trajectories (hundreds of decision steps, episode ends and resets
included; observations, rewards, flags, reward terms, trace rows and episode metrics), is about a million times the
rounding of one step and far below anything physical (1e-9 m, 1e-9 rad), and the discrete outcomes (terminations,
reasons, waypoint switches, encounter roles) must be the same. The actions stay within [-0.4, 0.4]: with uniform
actions over the whole box (heading set-points up to 60 deg off the LOS course, a new one every 5 s, the rudder and
the thrust mostly saturated) the closed loop amplifies the rounding differences (seen here: 2e-12 relative in the
thrust after 49 steps, 1 mm of cross-track error after 119). A batched env on the compiled kernels gives the
trajectories of single envs on them bit for bit, as on numpy.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from eadrl.envs.maritime import compiled
from eadrl.envs.maritime.autopilot import HeadingSpeedAutopilot
from eadrl.envs.maritime.colregs import (
    ColregsMonitor,
    StackedColregsMonitor,
    classify_encounters_of,
    sense_compiled,
    sense_operands,
)
from eadrl.envs.maritime.drift import Drift
from eadrl.envs.maritime.dynamics import FleetDynamics, StackedFleetDynamics, _quadratic_form
from eadrl.envs.maritime.envs import SeaEncounterEnv, SeaMultiVesselEnv
from eadrl.envs.maritime.guidance import StackedPaths, WaypointPaths
from eadrl.envs.maritime.risk import domain_coefficients, pairwise_risk_of, vessel_arrays
from eadrl.envs.maritime.task import MaritimeConfig
from eadrl.envs.maritime.vessel import SUPPLY_VESSEL
from tests.envs.maritime.test_batched import ADVERSE_WITH_CURRENT, _compare_rollouts, _fleet, bits

TOLERANCE = {"rtol": 1e-9, "atol": 1e-9}
needs_numba = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")


def close(a: Any, b: Any, where: str) -> None:
    """Equal structure and strings, floats within :data:`TOLERANCE` (inf and NaN where the other has them)."""
    if isinstance(a, dict):
        assert list(a) == list(b), where
        for key in a:
            close(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            close(x, y, f"{where}[{k}]")
    elif isinstance(a, float | np.ndarray | np.floating):
        np.testing.assert_allclose(a, b, **TOLERANCE, err_msg=where)
    else:
        assert a == b, where


@needs_numba
def test_compiled_fleet_follows_the_numpy_fleet() -> None:
    rng = np.random.default_rng(3)
    models = [SUPPLY_VESSEL.scaled(length, length / 5.5) for length in rng.uniform(40.0, 120.0, 5)]
    drift = Drift(current_knots=1.5, current_direction_deg=70.0, wind_knots=15.0, wind_from_deg=200.0)
    fleets = [
        FleetDynamics(models, 1.0, autopilot=HeadingSpeedAutopilot(models), drift=drift, compiled=flag)
        for flag in (False, True)
    ]
    state = np.zeros((5, 6))
    state[:, :2], state[:, 2], state[:, 3] = rng.uniform(-3000, 3000, (5, 2)), rng.uniform(-3, 3, 5), rng.uniform(3, 8, 5)
    for fleet in fleets:
        fleet.reset(state)
    for _ in range(150):
        heading, speed, active = rng.uniform(-3, 3, 5), rng.uniform(0, 9, 5), rng.random(5) > 0.2
        for fleet in fleets:
            fleet.advance(heading, speed, 5.0, active=active)
    numpy_fleet, compiled_fleet = fleets
    for name in ("state", "thrust_n", "rudder_rad", "velocity_ned_m_s", "speed_m_s"):  # over ground: from the kernel
        np.testing.assert_allclose(getattr(compiled_fleet, name), getattr(numpy_fleet, name), **TOLERANCE, err_msg=name)
    np.testing.assert_allclose(compiled_fleet.autopilot.integrators, numpy_fleet.autopilot.integrators, **TOLERANCE)


@needs_numba
def test_compiled_fleet_advances_each_vessel_exactly_as_alone() -> None:
    """The kernel runs the vessels of a call as lanes: a fleet of differently scaled models, one without the rudder's
    slipstream term (a form with fewer entries, run on the others' pattern with zeros), moves every vessel bit for bit
    as a fleet of that vessel alone."""
    rng = np.random.default_rng(5)
    models = [SUPPLY_VESSEL.scaled(length, length / 5.5) for length in rng.uniform(40.0, 250.0, 5)]
    models[2] = dataclasses.replace(models[2], slipstream_coefficient_m2_s2_n=0.0)
    assert np.count_nonzero(_quadratic_form(models[2])) < np.count_nonzero(_quadratic_form(models[0]))
    drift = Drift(current_knots=1.5, current_direction_deg=70.0, wind_knots=15.0, wind_from_deg=200.0)
    fleet = FleetDynamics(models, 1.0, autopilot=HeadingSpeedAutopilot(models), drift=drift, compiled=True)
    alone = [FleetDynamics([m], 1.0, autopilot=HeadingSpeedAutopilot([m]), drift=drift, compiled=True) for m in models]
    state = np.zeros((5, 6))
    state[:, :2], state[:, 2], state[:, 3] = rng.uniform(-3000, 3000, (5, 2)), rng.uniform(-3, 3, 5), rng.uniform(3, 8, 5)
    fleet.reset(state)
    for i, single in enumerate(alone):
        single.reset(state[i : i + 1])
    for _ in range(150):
        heading, speed, active = rng.uniform(-3, 3, 5), rng.uniform(0, 9, 5), rng.random(5) > 0.2
        fleet.advance(heading, speed, 5.0, active=active)
        for i, single in enumerate(alone):
            single.advance(heading[i : i + 1], speed[i : i + 1], 5.0, active=active[i : i + 1])
    for name in ("state", "thrust_n", "rudder_rad", "velocity_ned_m_s", "speed_m_s"):
        together = getattr(fleet, name)
        for i, single in enumerate(alone):
            np.testing.assert_array_equal(bits(together[i]), bits(getattr(single, name)[0]), err_msg=f"{name}[{i}]")
    for i, single in enumerate(alone):
        np.testing.assert_array_equal(bits(fleet.autopilot.integrators[:, i]), bits(single.autopilot.integrators[:, 0]))


@needs_numba
def test_compiled_stack_advances_each_scene_exactly_as_its_own_compiled_fleet() -> None:
    rng = np.random.default_rng(4)
    counts = [3, 5, 2, 5, 4]
    fleets = []
    for n in counts:
        fleet = _fleet(n, rng)
        compiled_fleet = FleetDynamics([SUPPLY_VESSEL] * n, 1.0, autopilot=fleet.autopilot, compiled=True)
        compiled_fleet.reset(fleet.state)
        fleets.append(compiled_fleet)
    stack = StackedFleetDynamics(len(counts), 5, SUPPLY_VESSEL, fleets[0].autopilot.gains[0], compiled=True)
    for scene, fleet in enumerate(fleets):
        stack.load(scene, fleet)
    for _ in range(30):
        heading, speed = rng.uniform(-3, 3, (5, 5)), rng.uniform(0, 8, (5, 5))
        moving = rng.random((5, 5)) > 0.15
        stack.advance(heading, speed, 5.0, moving)
        for scene, fleet in enumerate(fleets):
            n = fleet.n_vessels
            fleet.advance(heading[scene, :n], speed[scene, :n], 5.0, active=moving[scene, :n])
    for scene, fleet in enumerate(fleets):
        n = fleet.n_vessels
        for stacked, own in (
            (stack.state, fleet.state),
            (stack.thrust_n, fleet.thrust_n),
            (stack.rudder_rad, fleet.rudder_rad),
        ):
            assert np.array_equal(bits(stacked[scene, :n]), bits(own))
    with pytest.raises(ValueError, match="finite"):
        stack.advance(np.full((5, 5), np.nan), np.ones((5, 5)), 5.0, np.ones((5, 5), dtype=bool))


@needs_numba
@pytest.mark.parametrize("n_scenes", [None, 4])
def test_compiled_sense_matches_numpy_risk_and_encounters_with_vessels_gone(n_scenes: int | None) -> None:
    rng = np.random.default_rng(8)
    n = 7
    shape = (n,) if n_scenes is None else (n_scenes, n)
    length = rng.uniform(50, 120, n)
    bow, ahead_starboard, astern_port = domain_coefficients(length, length / 5)
    domain = (bow, ahead_starboard, astern_port) if n_scenes is None else (bow, ahead_starboard[:, None], astern_port[:, None])
    found: set[int] = set()
    in_domain = certain = False
    for trial in range(40):
        state = np.zeros((*shape, 6))
        state[..., :2], state[..., 2] = rng.uniform(-3000, 3000, (*shape, 2)), rng.uniform(-3, 3, shape)
        velocity = rng.uniform(-6, 6, (*shape, 2))
        if trial % 4 == 0:  # a pair without relative motion, a pair inside each other's domain, a ship nearly stopped
            velocity[..., 2, :] = velocity[..., 1, :]
            state[..., 4, :2] = state[..., 3, :2] + 10.0
            velocity[..., 0, :] = 0.1
        alive = rng.random(shape) > 0.2 if trial % 2 else np.ones(shape, dtype=bool)
        position, heading = state[..., :2], state[..., 2]
        if n_scenes is None:
            operands = vessel_arrays(position, velocity)
        else:
            operands = np.stack([vessel_arrays(position[s], velocity[s]) for s in range(n_scenes)], axis=1)
        reference = pairwise_risk_of(operands, heading, domain)
        gone = ~alive[..., :, None] | ~alive[..., None, :]
        reference = reference._replace(
            distance_m=np.where(gone, np.inf, reference.distance_m),
            collision_risk=np.where(gone, 0.0, reference.collision_risk),
            in_domain=reference.in_domain & ~gone,
        )
        expected = classify_encounters_of(operands, heading, reference)
        expected[gone] = 0
        risk, encounters = sense_compiled(state, velocity, alive, sense_operands(domain, 3704.0))
        for name, want, got in zip(reference._fields, reference, risk, strict=True):
            assert got.shape == want.shape and got.dtype == want.dtype, name
            np.testing.assert_allclose(got, want, **TOLERANCE, err_msg=name)
        assert encounters.shape == expected.shape and encounters.dtype == expected.dtype
        assert np.array_equal(encounters, expected)
        found.update(np.unique(expected).tolist())
        in_domain |= bool(risk.in_domain.any())
        certain |= bool((risk.collision_risk == 1.0).any())
    assert found == set(range(6))  # every kind of encounter (and none)
    assert in_domain and certain
    with pytest.raises(ValueError, match="risk_distance_m"):
        sense_operands(domain, 0.0)


def _monitor_state(monitor: ColregsMonitor) -> dict[str, Any]:
    """Every per-pair and per-vessel state array of a monitor, its flags and counters."""
    names = ("latched", "_ref_speed_m_s", "_early_deadline_tcpa_s", "_failed_deadline_tcpa_s", "_start_time_s")
    names += ("_nominal_cpa_time_s", "_action_tcpa_s", "_prev_heading_rad", "_prev_speed_m_s", "_prev_planned_course_rad")
    names += ("_finished_action_tcpa_sum_s", "_finished_duration_sum_s", "_gives_way", "_has_give_way_duty")
    return {
        **{name: getattr(monitor, name) for name in names},
        **{f"flag {name}": flag for name, flag in monitor._flags.items()},
        **{f"finished {name}": values for name, values in monitor._finished.items()},
    }


@needs_numba
@pytest.mark.parametrize("n_scenes", [None, 3])
def test_compiled_monitor_matches_numpy(n_scenes: int | None) -> None:
    """Ships on random courses that turn, slow down and speed up at random, so that encounters start and end and
    every flag of the monitor is set; the compiled update keeps exactly the numpy one's state (sums within rounding)."""
    rng = np.random.default_rng(9)
    n = 6
    shape = (n,) if n_scenes is None else (n_scenes, n)
    settings = {"early_action_tcpa_s": 1500.0, "give_way_failed_tcpa_s": 200.0, "release_distance_m": 4000.0}
    if n_scenes is None:
        monitors = [ColregsMonitor(n, **settings, compiled=flag) for flag in (False, True)]
    else:
        monitors = [StackedColregsMonitor(n_scenes, n, **settings, compiled=flag) for flag in (False, True)]
    length = np.full(n, 80.0)
    bow, ahead_starboard, astern_port = domain_coefficients(length, length / 5)
    domain = (bow, ahead_starboard, astern_port) if n_scenes is None else (bow, ahead_starboard[:, None], astern_port[:, None])
    position, heading = rng.uniform(-2500, 2500, (*shape, 2)), rng.uniform(-3, 3, shape)
    cruise = rng.uniform(3, 7, shape)
    speed, planned = cruise.copy(), heading.copy()
    for monitor in monitors:
        monitor.reset(heading, speed)
    penalties, flagged = [], set()
    for step in range(300):
        turn = rng.random(shape) < 0.05
        heading = np.where(turn, heading + rng.choice([-0.8, -0.3, 0.3, 0.8], shape), heading + rng.normal(0, 0.02, shape))
        speed = np.where(rng.random(shape) < 0.03, cruise * rng.choice([0.3, 1.0, 1.4], shape), speed)
        planned = np.where(rng.random(shape) < 0.02, heading, planned)
        velocity = speed[..., None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
        position = position + 10.0 * velocity
        far = np.abs(position) > 3500.0  # ships that leave the box come back on the other side
        position = np.where(far, -0.9 * position, position)
        if n_scenes is None:
            operands = vessel_arrays(position, velocity)
        else:
            operands = np.stack([vessel_arrays(position[s], velocity[s]) for s in range(n_scenes)], axis=1)
        risk = pairwise_risk_of(operands, heading, domain)
        encounters = classify_encounters_of(operands, heading, risk)
        time_s = 10.0 * step if n_scenes is None else np.full((n_scenes, 1, 1), 10.0 * step)
        reference, fast = (m.update_of(encounters, risk, heading, speed, time_s, planned) for m in monitors)
        assert np.array_equal(bits(fast), bits(reference)), step
        penalties.append(reference)
        flagged.update(name for name, flag in monitors[0]._flags.items() if flag.any())
    reference_state, fast_state = (_monitor_state(m) for m in monitors)
    for name, expected in reference_state.items():
        if name in ("_finished_action_tcpa_sum_s", "_finished_duration_sum_s"):
            np.testing.assert_allclose(fast_state[name], expected, rtol=1e-12, err_msg=name)
        else:
            assert np.array_equal(fast_state[name], expected), name
    assert flagged == set(monitors[0]._flags), flagged
    assert set(np.unique(penalties).tolist()) == {0.0, 0.5, 1.0}
    assert monitors[0]._finished["n_encounters"].sum() > 10
    if n_scenes is None:
        close(monitors[1].summary(), monitors[0].summary(), "summary")


@needs_numba
def test_compiled_guidance_matches_numpy() -> None:
    """Paths with short segments (several switched in one update) and positions past the final way-point."""
    rng = np.random.default_rng(10)
    waypoints = [np.cumsum(rng.uniform(-800, 800, (k, 2)), axis=0) for k in (2, 3, 6, 9)]
    waypoints[2][3] = waypoints[2][2] + 5.0  # a segment shorter than the switch radius
    lookahead = rng.uniform(100, 400, 4)
    paths = [WaypointPaths(waypoints, lookahead, 60.0, compiled=flag) for flag in (False, True)]
    position = np.array([path[0] for path in waypoints])
    passed = 0
    for _ in range(400):
        goal = np.array([path[-1] for path in waypoints])
        position = position + 0.01 * (goal - position) + rng.normal(0, 15, (4, 2))
        reference, fast = (path.update(position) for path in paths)
        for name, expected, got in zip(reference._fields, reference, fast, strict=True):
            assert got.shape == expected.shape and got.dtype == expected.dtype, name
            if name in ("segment_index", "past_final_waypoint", "along_track_m", "cross_track_m", "path_angle_rad"):
                assert np.array_equal(got, expected), name
            else:
                np.testing.assert_allclose(got, expected, **TOLERANCE, err_msg=name)
        passed += int(reference.past_final_waypoint.any())
    assert passed and (paths[0]._segment >= 4).sum() == 2  # switched through the short segment


@needs_numba
def test_compiled_outcomes_and_reward_terms_match_numpy() -> None:
    """:meth:`MaritimeTask._resolve_outcomes` of copies of a running task, one on numpy and one on the kernel, with
    agents inactive and COLREGs penalties at random: the same outcomes, reward terms, departure times and metrics."""
    env = SeaMultiVesselEnv(config={"n_vessels": 6})
    env.reset(seed=13)
    rng = np.random.default_rng(14)
    ended = 0
    for _ in range(300):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        task = env.task
        active = rng.random(len(task.controlled)) > 0.2
        penalty = rng.choice([0.0, 0.5, 1.0], task.n_vessels)
        reference, fast = copy.deepcopy(task), copy.deepcopy(task)
        fast.compiled = True
        for each in (reference, fast):
            each._resolve_outcomes(active, penalty)
        assert fast.outcomes() == reference.outcomes() and fast.final_reason == reference.final_reason
        assert np.array_equal(fast.alive, reference.alive) and np.array_equal(fast.finished, reference.finished)
        for name in ("_terms", "_departing_s", "_abs_cross_track_m", "_goal_dist_prev", "min_distance_m"):
            close(getattr(fast, name), getattr(reference, name), name)
        for name in ("sum_abs_cross_track_m", "path_length_m", "_last_position_m"):
            close(getattr(fast, name), getattr(reference, name), name)
        ended += sum(reason is not None for reason in reference.outcomes())
        if terminated or truncated:
            env.reset()
    assert ended >= 2


@needs_numba
@pytest.mark.parametrize(
    ("env_class", "config"), [(SeaMultiVesselEnv, {}), (SeaEncounterEnv, ADVERSE_WITH_CURRENT)], ids=["multi", "encounter"]
)
def test_compiled_observation_matches_numpy(env_class: type, config: dict[str, Any]) -> None:
    env = env_class(config=config)
    task = env.task
    env.reset(seed=11)
    rng = np.random.default_rng(12)
    departed = 0
    for _ in range(400):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-0.4, 0.4, env.action_space.shape).astype(np.float32))
        expected = task.observe()
        task.compiled = True
        try:
            close(task.observe(), expected, "observation")
        finally:
            task.compiled = False
        departed += int(not task.alive.all())
        if terminated or truncated:
            env.reset()
    assert departed  # observations with vessels gone (absent slots) were compared


@needs_numba
@pytest.mark.parametrize(
    ("env_class", "config", "steps"),
    [(SeaMultiVesselEnv, {}, 700), (SeaEncounterEnv, ADVERSE_WITH_CURRENT, 700)],
    ids=["multi-vessel", "encounter-adverse-current"],
)
def test_compiled_env_trajectories_match_numpy(env_class: type, config: dict[str, Any], steps: int) -> None:
    envs = [env_class(config={**config, "kernels": kernels}) for kernels in ("numpy", "numba")]
    assert [env.task.compiled for env in envs] == [False, True]
    for a, b in zip(*(env.reset(seed=7) for env in envs), strict=True):
        close(a, b, "reset")
    rng = np.random.default_rng(8)
    ends = 0
    for step in range(steps):
        action = rng.uniform(-0.4, 0.4, envs[0].action_space.shape).astype(np.float32)
        reference, fast = (env.step(action) for env in envs)
        close(reference, fast, f"step {step}")
        if reference[2] or reference[3]:
            ends += 1
            for a, b in zip(*(env.reset() for env in envs), strict=True):
                close(a, b, f"reset after step {step}")
    assert ends >= 2  # episode ends, their metrics and the resets were compared


@needs_numba
def test_batched_env_on_compiled_kernels_gives_exactly_the_single_envs_trajectories() -> None:
    assert _compare_rollouts("eadrl/SeaMultiVessel-v0", {"kernels": "numba"}, 3, 230, AutoresetMode.SAME_STEP) >= 2


def test_kernel_choice_is_checked_and_falls_back_to_numpy_without_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ValueError, match="kernels"):
        MaritimeConfig(kernels="fortran")
    with pytest.raises(ValueError, match="kernels"):
        compiled.use_compiled("fortran")
    assert not compiled.use_compiled("numpy")
    monkeypatch.setattr(compiled, "AVAILABLE", False)
    with pytest.warns(UserWarning, match="numba is not installed") as warned:
        env = SeaEncounterEnv(config={"kernels": "numba"})
    assert len(warned) == 1  # the task decides once, for its step and its generator
    assert not env.task.compiled and not env.task.generator.compiled
    with pytest.raises(ValueError, match=r"FleetDynamics\(compiled=True\) needs numba"):
        FleetDynamics([SUPPLY_VESSEL], compiled=True)
    with pytest.raises(ValueError, match=r"ColregsMonitor\(compiled=True\) needs numba"):
        ColregsMonitor(2, compiled=True)
    with pytest.raises(ValueError, match=r"StackedPaths\(compiled=True\) needs numba"):
        StackedPaths(1, 2, compiled=True)
    with pytest.raises(RuntimeError, match="need numba"):
        compiled.warm_up()
