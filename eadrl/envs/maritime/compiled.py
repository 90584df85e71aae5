"""Optional compiled (numba) kernels of the sea simulator's step: the fleet dynamics' sub-step loop (with the
velocities over ground), the pairwise risk and the COLREGs encounter classification (also fused into one
:func:`sense` call with the masks of vessels gone), the observation, the COLREGs monitor, the reward terms, the
guidance update and the trace values; and of its episode start: the encounter generator's target draws and screen
(:func:`screen_targets`, which draws from the generator's own numpy Generator, so the scenarios stay the same).

The numpy path (:class:`~eadrl.envs.maritime.dynamics.FleetDynamics`' fused matrix products) is the reference and the
default; these kernels compute the same model in plain loops (the dynamics over lanes of vessels, each vessel's own
operations in its own order; the rest vessel by vessel or pair by pair) and are switched on by
``MaritimeConfig.kernels = "numba"`` (or ``compiled=True`` of the dynamics classes). They need the ``numba`` package
(the ``fast`` extra); without it :data:`AVAILABLE` is False and :func:`use_compiled` falls back to numpy with a
warning.

Agreement: the kernels sum the right-hand side term by term where numpy sums BLAS matrix products of the fused RK4
step (another order of the same additions), so results differ from the numpy path by rounding only, about 1e-15
relative per step (``tests/envs/maritime/test_compiled.py`` bounds whole trajectories); they cannot be bit-identical.

Compiled functions are cached on disk (numba's ``cache=True``, next to this module or in numba's cache directory), so
only the first process on a machine pays the compile time (:func:`warm_up` triggers it and returns it).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is missing
    numba = None  # type: ignore[assignment]
#: whether numba is installed (the compiled kernels can be used)
AVAILABLE = numba is not None

#: the kernel choices of ``MaritimeConfig.kernels``
KERNELS: tuple[str, ...] = ("numpy", "numba")


def _jit(function: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit(cache=True)`` when numba is installed, else the plain Python function (never called then)."""
    return numba.njit(cache=True)(function) if AVAILABLE else function


def require_numba(owner: str) -> None:
    """:raises ValueError: ``owner`` (e.g. ``"FleetDynamics(compiled=True)"``) asked for the kernels without numba"""
    if not AVAILABLE:
        raise ValueError(f"{owner} needs numba (pip install 'eadrl[fast]')")


def use_compiled(kernels: str) -> bool:
    """Whether a ``kernels`` choice runs the compiled kernels (``"numba"`` with numba installed).

    :param kernels: ``"numpy"`` or ``"numba"``
    :return: True for the compiled kernels
    :raises ValueError: on another value
    """
    if kernels not in KERNELS:
        raise ValueError(f"kernels: expected one of {KERNELS}, got {kernels!r}")
    if kernels == "numba" and not AVAILABLE:
        warnings.warn("kernels='numba' but numba is not installed; using the numpy kernels", UserWarning, stacklevel=2)
        return False
    return kernels == "numba"


@_jit
def _rhs(
    z: NDArray[np.float64],
    products: tuple[NDArray[np.intp], NDArray[np.intp], tuple[int, int]],
    form: tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]],
    slope: NDArray[np.float64],
) -> None:
    """The right-hand side of every lane: the features ``p`` of the states ``z[:13]`` into ``z[13:]`` (products of
    two rows, ``|left|`` for the pairs in ``abs_left``, then the cubic: the last pair times its right factor), then
    ``slope = A^T z`` over the nonzero entries ``A[rows, cols]`` (values per lane), term by term in entry order.

    :param z: (29, L) states and features of L lanes
    :param products: the features' (15,) left and right rows and the pairs with a ``|left|`` factor
    :param form: (K,) rows and columns of the entries and their (K, L) values
    :param slope: (13, L) receives the right-hand side
    """
    left, right, abs_left = products
    rows, cols, values = form
    n_work, n_pairs, n_lanes = slope.shape[0], left.shape[0], z.shape[1]
    for f in range(n_pairs):
        a, b, target = left[f], right[f], n_work + f
        if abs_left[0] <= f < abs_left[1]:
            for lane in range(n_lanes):
                z[target, lane] = abs(z[a, lane]) * z[b, lane]
        else:
            for lane in range(n_lanes):
                z[target, lane] = z[a, lane] * z[b, lane]
    last, cubic_factor = n_work + n_pairs - 1, right[n_pairs - 1]
    for lane in range(n_lanes):
        z[last + 1, lane] = z[last, lane] * z[cubic_factor, lane]
    slope[:, :] = 0.0
    for e in range(rows.shape[0]):
        r, c = rows[e], cols[e]
        for lane in range(n_lanes):
            slope[c, lane] += z[r, lane] * values[e, lane]


@_jit
def advance_fleets(
    work: NDArray[np.float64],
    integrators: NDArray[np.float64],
    heading_ref: NDArray[np.float64],
    speed_ref: NDArray[np.float64],
    moving: NDArray[np.bool_],
    counts: NDArray[np.intp],
    n_steps: int,
    dt_s: float,
    form: tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]],
    products: tuple[NDArray[np.intp], NDArray[np.intp], tuple[int, int]],
    law: tuple[NDArray[np.float64], ...],
    rate_step: NDArray[np.float64],
    ground: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> None:
    """Advance the moving vessels of S scenes by ``n_steps`` sub-steps of ``dt_s``, in place: autopilot demand within
    the magnitude limits, rate limit, RK4 with the actuators held (cos/sin integrated); then the heading wrapped to
    [-pi, pi) and sway / yaw rate below 1e-150 flushed to 0; then every column's velocity and speed over ground.
    Vessel column j of every scene has the parameters of index j.

    The moving vessels of all scenes are gathered into lanes, the columns of contiguous (rows, L) arrays, and
    advanced together, each with its own parameters: every vessel gets the same operations in the same order as
    alone, so the result does not depend on which vessels share a call (a scene of a batch is advanced bit for bit as
    on its own), and the loops over the lanes run in SIMD.

    :param work: (S, 13, N) working arrays (rows of :mod:`eadrl.envs.maritime.dynamics`)
    :param integrators: (S, 2, N) autopilot integrators, stored multiplied by their gains
    :param heading_ref: (S, N) heading set-points [rad]
    :param speed_ref: (S, N) surge-speed set-points [m/s]
    :param moving: (S, N) vessels that move (the others are left exactly as they are)
    :param counts: (S,) vessels per scene (the columns beyond are skipped)
    :param n_steps: sub-steps
    :param dt_s: sub-step [s]
    :param form: the nonzero entries of the columns' quadratic forms A (29, 13): (K,) rows and columns, the union over
        the columns in row-major order, and their (K, N) values (0 where a column's A has none there: adding its zero
        product changes no partial sum, which starts at +0.0 and is never -0.0)
    :param products: the features' (15,) left and right rows and the pairs with a ``|left|`` factor
    :param law: the autopilot's (N, 4, 4) feedback gains, (2, N) set-point gains, (N,) quadratic resistance, (4, N)
        lower and upper signal limits and (2, N) integration gains times ``dt_s``
        (:meth:`~eadrl.envs.maritime.autopilot.HeadingSpeedAutopilot.law`)
    :param rate_step: (2, N) largest rudder [rad] and thrust [N] change per sub-step
    :param ground: (S, N, 2) receives the velocities over ground ``R(psi) [u, v] + drift`` (north, east) [m/s] and
        (S, N) the speeds over ground [m/s] of the new states (all N columns)
    """
    scene_of, column_of = _lanes(moving, counts)
    x, held, setpoints, gains, limits, steps, lane_values = _gather(
        work, integrators, heading_ref, speed_ref, scene_of, column_of, form[2], law, rate_step
    )
    n_work, n_lanes = x.shape
    z = np.empty((n_work + products[0].shape[0] + 1, n_lanes))
    rk4 = (np.empty((n_work, n_lanes)), np.empty((n_work, n_lanes)), np.empty((n_work, n_lanes)))  # start, total, slope
    signal = np.empty((4, n_lanes))
    lane_form = (form[0], form[1], lane_values)
    for _ in range(n_steps):
        _autopilot_step(x, held, setpoints, gains, limits, steps, signal)
        _rk4_step(x, z, rk4, products, lane_form, dt_s)
    two_pi = 2.0 * math.pi
    for lane in range(n_lanes):
        s, j = scene_of[lane], column_of[lane]
        x[2, lane] = (x[2, lane] + math.pi) % two_pi - math.pi
        for w in (4, 5):
            if abs(x[w, lane]) < 1e-150:
                x[w, lane] = 0.0
        for w in range(n_work):
            work[s, w, j] = x[w, lane]
        for c in range(2):
            integrators[s, c, j] = held[c, lane]
    _ground_velocity(work, ground[0], ground[1])


@_jit
def _lanes(moving: NDArray[np.bool_], counts: NDArray[np.intp]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The (scene, column) of every moving vessel within its scene's count, scene by scene: the lanes."""
    n_lanes = 0
    for s in range(moving.shape[0]):
        for j in range(counts[s]):
            if moving[s, j]:
                n_lanes += 1
    scene_of, column_of = np.empty(n_lanes, dtype=np.intp), np.empty(n_lanes, dtype=np.intp)
    lane = 0
    for s in range(moving.shape[0]):
        for j in range(counts[s]):
            if moving[s, j]:
                scene_of[lane], column_of[lane] = s, j
                lane += 1
    return scene_of, column_of


@_jit
def _gather(
    work: NDArray[np.float64],
    integrators: NDArray[np.float64],
    heading_ref: NDArray[np.float64],
    speed_ref: NDArray[np.float64],
    scene_of: NDArray[np.intp],
    column_of: NDArray[np.intp],
    values: NDArray[np.float64],
    law: tuple[NDArray[np.float64], ...],
    rate_step: NDArray[np.float64],
) -> tuple[NDArray[np.float64], ...]:
    """The lanes' states (with the cos/sin rows of their headings), integrators, set-points, and parameters of their
    columns, contiguous along the lanes (the arguments as :func:`advance_fleets` takes them).

    :return: (13, L) states, (2, L) integrators, (4, L) set-point parts of the demands (heading, speed) and the
        set-points (the heading one within pi of the heading, the speed one), (4, 4, L) feedback gains, (4, 2, L)
        signal limits, (4, L) integration gains and rate steps, (K, L) form values
    """
    feedback, reference_gains, quadratic_resistance, lower, upper, integration_gains = law
    n_work, n_lanes = work.shape[1], scene_of.shape[0]
    x, held, setpoints = np.empty((n_work, n_lanes)), np.empty((2, n_lanes)), np.empty((4, n_lanes))
    gains, limits, steps = np.empty((4, 4, n_lanes)), np.empty((4, 2, n_lanes)), np.empty((4, n_lanes))
    lane_values = np.empty((values.shape[0], n_lanes))
    two_pi = 2.0 * math.pi
    for lane in range(n_lanes):
        s, j = scene_of[lane], column_of[lane]
        for w in range(n_work):
            x[w, lane] = work[s, w, j]
        heading = x[2, lane]
        x[9, lane] = math.cos(heading)
        x[10, lane] = math.cos(heading - 0.5 * math.pi)
        # Set-point part of the unsaturated demands (the heading set-point within pi of the heading).
        reference = heading + ((heading_ref[s, j] - heading + math.pi) % two_pi - math.pi)
        speed = speed_ref[s, j]
        setpoints[0, lane] = reference_gains[0, j] * reference
        setpoints[1, lane] = reference_gains[1, j] * speed + quadratic_resistance[j] * abs(speed) * speed
        setpoints[2, lane], setpoints[3, lane] = reference, speed
        for c in range(2):
            held[c, lane] = integrators[s, c, j]
            steps[c, lane], steps[2 + c, lane] = integration_gains[c, j], rate_step[c, j]
        for k in range(4):
            limits[k, 0, lane], limits[k, 1, lane] = lower[k, j], upper[k, j]
            for m in range(4):
                gains[k, m, lane] = feedback[j, k, m]
        for e in range(values.shape[0]):
            lane_values[e, lane] = values[e, j]
    return x, held, setpoints, gains, limits, steps, lane_values


@_jit
def _autopilot_step(
    x: NDArray[np.float64],
    held: NDArray[np.float64],
    setpoints: NDArray[np.float64],
    gains: NDArray[np.float64],
    limits: NDArray[np.float64],
    steps: NDArray[np.float64],
    signal: NDArray[np.float64],
) -> None:
    """One sub-step of every lane's autopilot, in place (the arrays of :func:`_gather`; ``signal`` scratch): the
    demands within their magnitude limits (the integrators updated where neither saturates), then the actuators moved
    towards them within their rate steps."""
    n_lanes = x.shape[1]
    for k in range(4):
        for lane in range(n_lanes):
            value = held[k, lane] + setpoints[k, lane] if k < 2 else setpoints[k, lane]
            for m in range(4):
                value += gains[k, m, lane] * x[2 + m, lane]
            signal[k, lane] = value
    for c in range(2):
        for lane in range(n_lanes):
            demand = min(max(signal[c, lane], limits[c, 0, lane]), limits[c, 1, lane])
            error = min(max(signal[2 + c, lane], limits[2 + c, 0, lane]), limits[2 + c, 1, lane])
            if demand == signal[c, lane] and error == signal[2 + c, lane]:  # conditional integration
                held[c, lane] += error * steps[c, lane]
            actuator = x[7 + c, lane]
            x[7 + c, lane] = min(max(demand, actuator - steps[2 + c, lane]), actuator + steps[2 + c, lane])


@_jit
def _rk4_step(
    x: NDArray[np.float64],
    z: NDArray[np.float64],
    rk4: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    products: tuple[NDArray[np.intp], NDArray[np.intp], tuple[int, int]],
    form: tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]],
    dt_s: float,
) -> None:
    """One RK4 sub-step of ``dt_s`` of every lane's (13, L) state ``x``, in place, the actuators (and the drift) held
    (``z`` and ``rk4``'s start, total and slope scratch; :func:`_rhs`'s ``products`` and ``form``)."""
    start, total, slope = rk4
    n_work, n_lanes = x.shape
    for w in range(n_work):
        for lane in range(n_lanes):
            start[w, lane] = z[w, lane] = x[w, lane]
    _rhs(z, products, form, slope)
    total[:, :] = slope
    for factor, weight in ((0.5, 2.0), (0.5, 2.0), (1.0, 1.0)):
        for w in range(n_work):
            for lane in range(n_lanes):
                z[w, lane] = start[w, lane] + factor * dt_s * slope[w, lane]
        _rhs(z, products, form, slope)
        for w in range(n_work):
            for lane in range(n_lanes):
                total[w, lane] += weight * slope[w, lane]
    for w in range(n_work):
        for lane in range(n_lanes):
            x[w, lane] = start[w, lane] + (dt_s / 6.0) * total[w, lane]


@_jit
def _ground_velocity(work: NDArray[np.float64], velocity: NDArray[np.float64], speed: NDArray[np.float64]) -> None:
    """The (S, N, 2) velocities ``R(psi) [u, v] + drift`` (north, east) and (S, N) speeds over ground of every column
    of (S, 13, N) working arrays, into ``velocity`` and ``speed`` [m/s]."""
    for s in range(work.shape[0]):
        for j in range(work.shape[2]):
            x = work[s, :, j]
            cos_psi, sin_psi = math.cos(x[2]), math.sin(x[2])
            north = (x[3] * cos_psi - x[4] * sin_psi) + x[11]
            east = (x[3] * sin_psi + x[4] * cos_psi) + x[12]
            velocity[s, j, 0], velocity[s, j, 1], speed[s, j] = north, east, math.hypot(north, east)


def warm_up() -> float:
    """Compile (or load from the cache) every kernel by running it once on a small fleet.

    :return: the time it took [s]
    :raises RuntimeError: without numba
    """
    if not AVAILABLE:
        raise RuntimeError("the compiled kernels need numba (pip install 'eadrl[fast]')")
    from eadrl.envs.maritime.colregs import sense_compiled, sense_operands
    from eadrl.envs.maritime.dynamics import FleetDynamics
    from eadrl.envs.maritime.envs import SeaEncounterEnv
    from eadrl.envs.maritime.risk import domain_coefficients
    from eadrl.envs.maritime.vessel import SUPPLY_VESSEL

    start = time.perf_counter()
    fleet = FleetDynamics([SUPPLY_VESSEL] * 2, compiled=True)
    fleet.reset(np.array([[0.0, 0.0, 0.0, 5.0, 0.0, 0.0], [1000.0, 0.0, math.pi, 5.0, 0.0, 0.0]]))
    fleet.advance(np.array([0.1, 0.0]), np.array([5.0, 5.0]), 1.0)
    length = np.full(2, SUPPLY_VESSEL.length_m)
    domain = domain_coefficients(length, np.full(2, SUPPLY_VESSEL.beam_m))
    sense_compiled(fleet.state, fleet.velocity_ned_m_s, np.ones(2, dtype=bool), sense_operands(domain, 3704.0))
    env = SeaEncounterEnv(config={"kernels": "numba"})
    env.reset(seed=0)  # the guidance, the monitor and the observation
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))  # the reward terms
    return time.perf_counter() - start


@_jit
def _range_over_radius(
    along: float, across: float, ahead_starboard: NDArray[np.float64], astern_port: NDArray[np.float64]
) -> float:
    """d / r(theta) of a body-frame point (``along`` ahead, ``across`` to starboard) in a ship domain with inverse
    semi-axes ``(1/A, 1/D)`` and ``(1/C, 1/B)`` (:func:`eadrl.envs.maritime.risk._range_over_radius`)."""
    return math.hypot(
        min(along * ahead_starboard[0], along * astern_port[0]), min(across * ahead_starboard[1], across * astern_port[1])
    )


@_jit
def pairwise_risk(
    positions_and_velocities: NDArray[np.complex128],
    heading_rad: NDArray[np.float64],
    bow_m: NDArray[np.float64],
    inverse_axes: tuple[NDArray[np.float64], NDArray[np.float64]],
    constants: NDArray[np.float64],
    out: NDArray[np.float64],
    in_domain: NDArray[np.bool_],
) -> None:
    """The fields of :func:`eadrl.envs.maritime.risk.pairwise_risk_of` for S scenes, pair by pair, into ``out``.

    :param positions_and_velocities: (2, S, N) complex positions and velocities (north + i east) [m, m/s]
    :param heading_rad: (S, N) headings [rad]
    :param bow_m: (S or 1, N) bow semi-axes A [m] (the domain radius of the diagonal)
    :param inverse_axes: the (2, S or 1, N, N, 2) inverse semi-axes (1/A, 1/D) and (1/C, 1/B) of own ship i
        (:func:`eadrl.envs.maritime.risk.domain_coefficients`) [1/m]
    :param constants: the risk module's MIN_REL_SPEED_SQ, TINY, bow-crossing decay per rad and largest factor, TCPA
        weights before and after the CPA, ln(CR at d_R) / d_R and 1 / (ED scale d_R)
    :param out: (6, S, N, N) receives distance, relative bearing, DCPA, TCPA, domain radius and collision risk
    :param in_domain: (S, N, N) receives the in-domain flags
    """
    min_rel_speed_sq, tiny, bow_decay, bow_factor_max, tcpa_weight, past_weight, cpa_scale, ed_scale = constants
    ahead_starboard, astern_port = inverse_axes
    distance, bearing, dcpa, tcpa, radius, risk = out
    n_scenes, n = heading_rad.shape
    cos_heading, sin_heading = np.empty(n), np.empty(n)
    for s in range(n_scenes):
        own = s % bow_m.shape[0]  # the domains of scene s (shared by all scenes when given once)
        for k in range(n):
            cos_heading[k], sin_heading[k] = math.cos(heading_rad[s, k]), math.sin(heading_rad[s, k])
        for i in range(n):
            cos_i, sin_i = cos_heading[i], sin_heading[i]
            near, far = ahead_starboard[0, own, i, 0], astern_port[0, own, i, 0]
            for j in range(n):
                if i == j:
                    distance[s, i, j] = dcpa[s, i, j] = math.inf
                    bearing[s, i, j], tcpa[s, i, j], radius[s, i, j] = 0.0, -0.0, bow_m[own, i]
                    in_domain[s, i, j], risk[s, i, j] = False, 0.0
                    continue
                p = positions_and_velocities[0, s, j] - positions_and_velocities[0, s, i]
                v = positions_and_velocities[1, s, j] - positions_and_velocities[1, s, i]
                vv = v.real * v.real + v.imag * v.imag
                t = -((p.real * v.real + p.imag * v.imag) / vv) if vv >= min_rel_speed_sq else -0.0
                cpa = p + v * t
                d_now, d_cpa = abs(p), abs(cpa)
                # Body frame of i (real ahead, imaginary to starboard): times exp(-i psi_i).
                now_along, now_across = p.real * cos_i + p.imag * sin_i, p.imag * cos_i - p.real * sin_i
                cpa_along, cpa_across = cpa.real * cos_i + cpa.imag * sin_i, cpa.imag * cos_i - cpa.real * sin_i
                over_now = _range_over_radius(now_along, now_across, near, far)
                r_now = d_now / max(over_now, tiny)
                r_cpa = d_cpa / max(_range_over_radius(cpa_along, cpa_across, near, far), tiny)
                dcpa_prime = max(d_cpa - r_cpa, 0.0)
                # Bow crossing: the own ship's angle from the target's bow at the CPA (target frame of j).
                cos_j, sin_j = cos_heading[j], sin_heading[j]
                target_along = cpa.real * cos_j + cpa.imag * sin_j
                target_across = cpa.imag * cos_j - cpa.real * sin_j
                alpha = math.atan2(abs(target_across), -target_along)
                before = 1.0 if t >= 0.0 else 0.0
                dcpa_prime *= min(bow_factor_max - math.exp(-alpha * bow_decay) * before, 1.0)
                exponent = max((dcpa_prime + max(tcpa_weight * t, -past_weight * t)) * cpa_scale, (r_now - d_now) * ed_scale)
                distance[s, i, j], dcpa[s, i, j], tcpa[s, i, j], radius[s, i, j] = d_now, d_cpa, t, r_now
                bearing[s, i, j] = math.atan2(now_across + 0.0, now_along + 0.0)
                in_domain[s, i, j] = over_now <= 1.0
                risk[s, i, j] = math.exp(min(exponent, 0.0))


@_jit
def classify_encounters(
    positions_and_velocities: NDArray[np.complex128],
    heading_rad: NDArray[np.float64],
    gate: NDArray[np.bool_],
    constants: NDArray[np.float64],
    mirror: NDArray[np.int64],
    out: NDArray[np.int64],
) -> None:
    """:func:`eadrl.envs.maritime.colregs.classify_encounters_of` for S scenes, pair by pair, into ``out``.

    :param positions_and_velocities: (2, S, N) complex positions and velocities (north + i east) [m, m/s]
    :param heading_rad: (S, N) headings [rad] (the course of a ship slower than the minimum speed)
    :param gate: (S, N, N) pairs that may have an encounter (closing, near CPA or close range)
    :param constants: the thresholds' course_min_speed_m_s, cos of the head-on and abaft-the-beam bearings and
        -cos of the head-on course difference (:attr:`ColregsThresholds._operands`)
    :param mirror: the stand-on Encounter value of each give-way value (0 elsewhere)
    :param out: (S, N, N) receives the Encounter values
    """
    min_speed, cos_head_on_bearing, cos_abaft_beam, neg_cos_reciprocal = constants
    n_scenes, n = heading_rad.shape
    course = np.empty(n, dtype=np.complex128)
    nearly_ahead = np.empty((n, n), dtype=np.bool_)
    abaft = np.empty((n, n), dtype=np.bool_)
    starboard = np.empty((n, n), dtype=np.bool_)
    port = np.empty((n, n), dtype=np.bool_)
    cos_ct = np.empty((n, n))
    sin_ct = np.empty((n, n))
    give_way = np.empty((n, n), dtype=np.int64)
    for s in range(n_scenes):
        if not gate[s].any():
            out[s] = 0
            continue
        for i in range(n):
            w = positions_and_velocities[1, s, i]
            speed = abs(w)
            if speed > min_speed:
                course[i] = w / speed
            else:
                course[i] = complex(math.cos(heading_rad[s, i]), math.sin(heading_rad[s, i]))
        for i in range(n):
            conj_i = course[i].conjugate()
            for j in range(n):
                # Target j in the course frame of i: real = d cos(beta), imag = d sin(beta).
                rel = (positions_and_velocities[0, s, j] - positions_and_velocities[0, s, i]) * conj_i
                distance = abs(rel)
                nearly_ahead[i, j] = rel.real >= distance * cos_head_on_bearing
                abaft[i, j] = behind = rel.real < distance * cos_abaft_beam
                starboard[i, j] = not behind and rel.imag > 0.0
                port[i, j] = not behind and rel.imag < 0.0
                difference = course[j] * conj_i
                cos_ct[i, j], sin_ct[i, j] = difference.real, difference.imag
        # The give-way situations of i (head-on 1, crossing give-way 2, overtaking 4), gated.
        for i in range(n):
            for j in range(n):
                head_on = cos_ct[i, j] <= neg_cos_reciprocal and (nearly_ahead[i, j] or nearly_ahead[j, i])
                overtaking = abaft[j, i] and not abaft[i, j] and not head_on
                overtaken = abaft[i, j] and not abaft[j, i] and not head_on  # overtaking of j (head-on is mutual)
                by_side = (starboard[i, j] and not starboard[j, i]) or (port[j, i] and not port[i, j])
                tie = starboard[i, j] == starboard[j, i] and port[i, j] == port[j, i]
                crossing = not (head_on or overtaking or overtaken) and (by_side or (tie and sin_ct[i, j] < sin_ct[j, i]))
                value = 1 if head_on else (2 if crossing else (4 if overtaking else 0))
                give_way[i, j] = value if gate[s, i, j] else 0
        for i in range(n):
            for j in range(n):
                out[s, i, j] = give_way[i, j] + mirror[give_way[j, i]]


@_jit
def sense(
    state: NDArray[np.float64],
    velocity: NDArray[np.float64],
    alive: NDArray[np.bool_],
    domain: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    risk_constants: NDArray[np.float64],
    gate_constants: NDArray[np.float64],
    class_constants: NDArray[np.float64],
    mirror: NDArray[np.int64],
    out: NDArray[np.float64],
    in_domain: NDArray[np.bool_],
    encounters: NDArray[np.int64],
) -> None:
    """The pairwise risk and the COLREGs encounters of S scenes in one call (:func:`pairwise_risk`, then
    :func:`classify_encounters` gated as :func:`eadrl.envs.maritime.colregs.classify_encounters_of` gates it),
    the pairs with a vessel gone masked as :meth:`eadrl.envs.maritime.task.MaritimeTask._sense` masks them (infinitely
    far, no risk, not in the domain, no encounter).

    :param state: (S, N, 6) vessel states [m, rad, m/s, rad/s]
    :param velocity: (S, N, 2) velocities over ground (north, east) [m/s]
    :param alive: (S, N) vessels in the scene
    :param domain: the (S or 1, N) bow semi-axes [m] and (2, S or 1, N, N, 2) inverse semi-axes of :func:`pairwise_risk`
    :param risk_constants: the constants of :func:`pairwise_risk`
    :param gate_constants: the encounter gate's largest TCPA [s], largest DCPA [m] and close range [m]
    :param class_constants: the constants of :func:`classify_encounters`
    :param mirror: the stand-on Encounter value of each give-way value
    :param out: (6, S, N, N) receives the fields of :func:`pairwise_risk`
    :param in_domain: (S, N, N) receives the in-domain flags
    :param encounters: (S, N, N) receives the Encounter values
    """
    n_scenes, n = alive.shape
    positions_and_velocities = np.empty((2, n_scenes, n), dtype=np.complex128)
    heading = np.empty((n_scenes, n))
    for s in range(n_scenes):
        for j in range(n):
            positions_and_velocities[0, s, j] = complex(state[s, j, 0], state[s, j, 1])
            positions_and_velocities[1, s, j] = complex(velocity[s, j, 0], velocity[s, j, 1])
            heading[s, j] = state[s, j, 2]
    bow_m, ahead_starboard, astern_port = domain
    pairwise_risk(positions_and_velocities, heading, bow_m, (ahead_starboard, astern_port), risk_constants, out, in_domain)
    distance, dcpa, tcpa, risk = out[0], out[2], out[3], out[5]
    max_tcpa, max_dcpa, close_range = gate_constants
    gate = np.empty((n_scenes, n, n), dtype=np.bool_)
    for s in range(n_scenes):
        for i in range(n):
            for j in range(n):
                if not (alive[s, i] and alive[s, j]):
                    distance[s, i, j], risk[s, i, j], in_domain[s, i, j] = math.inf, 0.0, False
                t = tcpa[s, i, j]
                gate[s, i, j] = t > 0.0 and ((t <= max_tcpa and dcpa[s, i, j] <= max_dcpa) or distance[s, i, j] <= close_range)
    classify_encounters(positions_and_velocities, heading, gate, class_constants, mirror, encounters)
    for s in range(n_scenes):
        for i in range(n):
            for j in range(n):
                if not (alive[s, i] and alive[s, j]):
                    encounters[s, i, j] = 0


@_jit
def trace_values(
    own_fields: tuple[NDArray[np.float64], ...],
    risk_fields: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    action: NDArray[np.float64],
    agents: NDArray[np.intp],
    out: NDArray[np.float64],
) -> None:
    """The numbers of :meth:`eadrl.envs.maritime.task.MaritimeTask.trace_rows` (its ``_TRACE_FIELDS``), agent by
    agent, into ``out``.

    :param own_fields: the (N, 6) vessel states, (N,) speeds over ground, rudder angles, thrusts, cross-track errors,
        path angles and distances to goal [m, rad, m/s, rad/s; m/s, rad, N, m, rad, m]
    :param risk_fields: the (N, N) distance, domain radius and collision risk [m, m, 1]
    :param action: (A, 2) the last normalised actions
    :param agents: (A,) the agents' vessel indices
    :param out: (A, 17) receives the trace values
    """
    state, speed, rudder, thrust, cross_track, path_angle, goal_distance = own_fields
    distance, radius, risk = risk_fields
    two_pi = 2.0 * math.pi
    for a in range(agents.shape[0]):
        i = agents[a]
        row = out[a]
        for f in range(6):
            row[f] = state[i, f]
        row[6], row[7], row[8], row[9] = speed[i], rudder[i], thrust[i], cross_track[i]
        row[10] = (state[i, 2] - path_angle[i] + math.pi) % two_pi - math.pi
        row[11] = goal_distance[i]
        nearest, clearance, worst = math.inf, math.inf, 0.0
        for j in range(distance.shape[1]):
            nearest = min(nearest, distance[i, j])
            clearance = min(clearance, distance[i, j] - radius[i, j])
            worst = max(worst, risk[i, j])
        row[12], row[13], row[14], row[15], row[16] = nearest, clearance, worst, action[a, 0], action[a, 1]


@_jit
def observe(
    own_fields: tuple[NDArray[np.float64], ...],
    risk_fields: tuple[NDArray[np.float64], ...],
    latched: NDArray[np.int64],
    agents: NDArray[np.intp],
    roles: tuple[NDArray[np.bool_], NDArray[np.bool_]],
    absent: NDArray[np.float64],
    n_own: int,
    out: NDArray[np.float64],
) -> None:
    """The raw observations of :meth:`eadrl.envs.maritime.task.MaritimeTask.observe` for S scenes, into ``out``: the
    own-ship features, then per agent the other vessels still in the scene by decreasing collision risk (ties by
    distance, then index), the slots beyond them ``absent``.

    :param own_fields: the (S, N, 6) vessel states, (S, N) speeds over ground, rudder angles, cross-track errors, path
        angles, LOS headings, distances to goal and land distances, the agents' (S, A) cruise speeds and (S, A, 2)
        last actions [m, rad, m/s, rad/s; m/s, rad, m, rad, rad, m, m; m/s; 1]
    :param risk_fields: the (S, N, N) distance, relative bearing, DCPA, TCPA, domain radius and collision risk
        (:class:`~eadrl.envs.maritime.risk.PairwiseRisk`; vessels gone at an infinite distance) [m, rad, m, s, m, 1]
    :param latched: (S, N, N) the COLREGs monitor's latched Encounter values
    :param agents: (A,) the agents' vessel indices
    :param roles: whether each Encounter value gives the own ship a give-way and a stand-on role
    :param absent: (F,) the features of an empty slot
    :param n_own: the own-ship features at the head of an observation (12, in the order above)
    :param out: (S, A, n_own + K F) receives the observations (own features, then the K slots'
        :data:`~eadrl.envs.maritime.task.TARGET_FEATURES`)
    """
    state, speed, rudder, cross_track, path_angle, los_heading, goal_distance, land_distance, cruise, action = own_fields
    distance, bearing, dcpa, tcpa, radius, risk = risk_fields
    gives_way, stands_on = roles
    n_scenes, n = speed.shape
    n_features = absent.shape[0]
    n_slots = (out.shape[2] - n_own) // n_features
    key = np.empty(n)
    taken = np.empty(n, dtype=np.bool_)
    two_pi = 2.0 * math.pi
    for s in range(n_scenes):
        for a in range(agents.shape[0]):
            i = agents[a]
            row = out[s, a]
            heading = state[s, i, 2]
            row[0], row[1], row[2] = state[s, i, 3], state[s, i, 4], math.degrees(state[s, i, 5])
            row[3], row[4] = speed[s, i] - cruise[s, a], cross_track[s, i]
            row[5] = (heading - path_angle[s, i] + math.pi) % two_pi - math.pi
            row[6] = (los_heading[s, i] - heading + math.pi) % two_pi - math.pi
            row[7], row[8], row[9] = goal_distance[s, i], land_distance[s, i], math.degrees(rudder[s, i])
            row[10], row[11] = action[s, a, 0], action[s, a, 1]
            for j in range(n):
                key[j] = -1.0 if j == i or distance[s, i, j] == math.inf else risk[s, i, j]
                taken[j] = False
            for k in range(n_slots):
                slot = row[n_own + k * n_features : n_own + (k + 1) * n_features]
                best = -1
                for j in range(n):
                    if taken[j]:
                        continue
                    if best < 0 or key[j] > key[best] or (key[j] == key[best] and distance[s, i, j] < distance[s, i, best]):
                        best = j
                if best < 0 or key[best] < 0.0:
                    slot[:] = absent
                    continue
                taken[best] = True
                j = best
                encounter = latched[s, i, j]
                slot[0] = 1.0
                slot[1] = distance[s, i, j] - radius[s, i, j]
                slot[2] = bearing[s, i, j]
                slot[3] = (state[s, j, 2] - heading + math.pi) % two_pi - math.pi
                slot[4] = speed[s, j]
                slot[5] = dcpa[s, i, j]
                slot[6] = tcpa[s, i, j]
                slot[7] = risk[s, i, j]
                slot[8] = 1.0 if gives_way[encounter] else 0.0
                slot[9] = 1.0 if stands_on[encounter] else 0.0


@_jit
def monitor_step(
    latched: NDArray[np.int64],
    pair_state: tuple[NDArray[np.float64], ...],
    flags: NDArray[np.bool_],
    vessel_state: tuple[NDArray[np.float64], ...],
    finished: NDArray[np.float64],
    encounters: NDArray[np.int64],
    risk_fields: tuple[NDArray[np.float64], ...],
    motion: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    time_s: NDArray[np.float64],
    first: bool,
    settings: NDArray[np.float64],
    tables: NDArray[np.bool_],
    penalty: NDArray[np.float64],
) -> bool:
    """One :meth:`eadrl.envs.maritime.colregs.ColregsMonitor.update_of` of S scenes, pair by pair, in place: release
    the finished encounters (into the episode counters), latch the new ones, then score the latched pairs.

    :param latched: (S, N, N) latched Encounter values
    :param pair_state: the (S, N, N) reference speeds [m/s], early and failed deadlines [s] (encounter-clock TCPA),
        start times [s], nominal CPA times [s] and TCPA at the first give-way action [s]
    :param flags: (6, S, N, N) the monitor's per-pair flags (in ``colregs._FLAG_NAMES`` order)
    :param vessel_state: the (S, N) previous headings [rad], speeds [m/s] and planned courses [rad], then the
        finished encounters' sums of the TCPA at the first give-way action [s] and of their durations [s]
    :param finished: (17, S, N) the finished encounters' counters (in ``colregs._COUNT_NAMES`` order)
    :param encounters: (S, N, N) the Encounter values of this step
    :param risk_fields: the (S, N, N) distance [m], relative bearing [rad], DCPA [m], TCPA [s] and domain radius [m]
    :param motion: the (S, N) headings [rad], speeds [m/s] and planned courses [rad] now
    :param time_s: (S,) the scenes' times [s]
    :param first: the monitor's first update (the planned courses now stand in for the previous ones)
    :param settings: release distance [m], abaft-the-beam bearing [rad], reaction time [s], early action and
        failed TCPA [s], min course change [rad], min speed reduction fraction, port turn and stand-on course
        tolerances [rad], stand-on speed tolerance fraction, late action penalty and max DCPA [m]
    :param tables: (5, 6) per Encounter value: gives way, stands on, starboard duty, crossing stand-on, overtaking pair
    :param penalty: (S, N) receives the step penalties
    :return: whether any encounter was released or latched (the roles changed)
    """
    prev_heading, prev_speed, prev_planned = vessel_state[0], vessel_state[1], vessel_state[2]
    heading, speed, planned = motion
    n_scenes, n = heading.shape
    two_pi = 2.0 * math.pi
    deviation = np.empty(n)
    holding = np.empty(n, dtype=np.bool_)
    counted = np.empty(finished.shape[0], dtype=np.bool_)
    scratch = (np.empty(n, dtype=np.bool_), np.empty((n, n), dtype=np.bool_), np.empty((n, n), dtype=np.bool_))
    changed = False
    for s in range(n_scenes):
        released_or_latched, any_latched = _release_and_latch(
            s, latched, pair_state, flags, vessel_state, finished, encounters, risk_fields, time_s[s], settings, tables,
            counted,
        )  # fmt: skip
        changed = changed or released_or_latched
        # Deviations from the planned course of the previous update (turning back towards it: not holding).
        for i in range(n):
            reference = planned[s, i] if first else prev_planned[s, i]
            deviation[i] = (heading[s, i] - reference + math.pi) % two_pi - math.pi
            holding[i] = not abs(deviation[i]) < abs((prev_heading[s, i] - reference + math.pi) % two_pi - math.pi)
            prev_heading[s, i], prev_speed[s, i], prev_planned[s, i] = heading[s, i], speed[s, i], planned[s, i]
        penalty[s] = 0.0
        if any_latched:
            _score_scene(
                s,
                latched,
                pair_state,
                flags,
                (deviation, holding, speed[s]),
                risk_fields,
                time_s[s],
                settings,
                tables,
                penalty[s],
                scratch,
            )
    return changed


@_jit
def _release_and_latch(
    s: int,
    latched: NDArray[np.int64],
    pair_state: tuple[NDArray[np.float64], ...],
    flags: NDArray[np.bool_],
    vessel_state: tuple[NDArray[np.float64], ...],
    finished: NDArray[np.float64],
    encounters: NDArray[np.int64],
    risk_fields: tuple[NDArray[np.float64], ...],
    now: float,
    settings: NDArray[np.float64],
    tables: NDArray[np.bool_],
    counted: NDArray[np.bool_],
) -> tuple[bool, bool]:
    """Scene ``s`` of :func:`monitor_step`: release the finished encounters (head-on / crossing once the range
    opens, overtaking once past and clear, any beyond the release range) into the counters, and latch new ones
    where nothing was latched before (``counted``: scratch of the counters' size).

    :return: whether an encounter was released or latched, and whether any is latched now
    """
    ref_speed, early_deadline, failed_deadline, start_time, nominal_cpa_time, action_tcpa = pair_state
    prev_speed, action_tcpa_sum, duration_sum = vessel_state[1], vessel_state[3], vessel_state[4]
    distance, bearing, tcpa, radius = risk_fields[0], risk_fields[1], risk_fields[3], risk_fields[4]
    acted, acted_early, failed, port_turn, stand_on_violation, stand_on_port_turn = flags
    gives_way, stands_on, overtaking_pair = tables[0], tables[1], tables[4]
    release_m, abaft_rad, reaction_s, early_s, failed_s = settings[0], settings[1], settings[2], settings[3], settings[4]
    changed = any_latched = False
    for i in range(latched.shape[1]):
        tcpa_sum, time_sum = 0.0, 0.0
        for j in range(latched.shape[2]):
            value = latched[s, i, j]
            if value == 0:
                if encounters[s, i, j] != 0:
                    latched[s, i, j] = encounters[s, i, j]
                    grace = max(tcpa[s, i, j] - reaction_s, 0.0)
                    ref_speed[s, i, j] = prev_speed[s, i]
                    early_deadline[s, i, j], failed_deadline[s, i, j] = min(early_s, grace), min(failed_s, grace)
                    start_time[s, i, j], nominal_cpa_time[s, i, j] = now, now + tcpa[s, i, j]
                    action_tcpa[s, i, j] = 0.0
                    flags[:, s, i, j] = False
                    changed = any_latched = True
                continue
            opening = tcpa[s, i, j] < 0.0
            if opening and overtaking_pair[value]:
                abaft = abs(bearing[s, i, j]) > abaft_rad or abs(bearing[s, j, i]) > abaft_rad
                opening = abaft and distance[s, i, j] > max(radius[s, i, j], radius[s, j, i])
            if not (opening or distance[s, i, j] > release_m):
                any_latched = True
                continue
            give_way, stand_on = gives_way[value], stands_on[value]
            is_acted, is_early, is_port = acted[s, i, j], acted_early[s, i, j], port_turn[s, i, j]
            counted[0], counted[1:6] = True, False
            counted[value] = True  # the type counters follow n_encounters in Encounter order
            counted[6], counted[7] = give_way, give_way and is_early and not is_port
            counted[8], counted[9] = give_way and is_acted and not is_early, give_way and failed[s, i, j]
            counted[10], counted[11] = give_way and is_port, stand_on
            counted[12] = stand_on and stand_on_violation[s, i, j]
            counted[13] = stand_on and stand_on_port_turn[s, i, j]
            counted[14], counted[15], counted[16] = give_way, give_way and is_acted, counted[12] or counted[13]
            for k in range(counted.shape[0]):
                if counted[k]:
                    finished[k, s, i] += 1.0
            if give_way and is_acted:
                tcpa_sum += action_tcpa[s, i, j]
            time_sum += now - start_time[s, i, j]
            latched[s, i, j] = 0
            changed = True
        action_tcpa_sum[s, i] += tcpa_sum
        duration_sum[s, i] += time_sum
    return changed, any_latched


@_jit
def _score_scene(
    s: int,
    latched: NDArray[np.int64],
    pair_state: tuple[NDArray[np.float64], ...],
    flags: NDArray[np.bool_],
    motion: tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]],
    risk_fields: tuple[NDArray[np.float64], ...],
    now: float,
    settings: NDArray[np.float64],
    tables: NDArray[np.bool_],
    penalty: NDArray[np.float64],
    scratch: tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]],
) -> None:
    """Scene ``s`` of :func:`monitor_step`: update the flags of the latched pairs and write the (N,) step penalties.

    :param motion: the (N,) deviations from the planned course [rad], whether each vessel holds its deviation (is
        not turning back towards the plan) and the speeds [m/s]
    :param scratch: (N,) and two (N, N) bool work arrays (the give-way duties, late and violating pairs)
    """
    ref_speed, early_deadline, failed_deadline, nominal_cpa_time, action_tcpa = (
        pair_state[0], pair_state[1], pair_state[2], pair_state[4], pair_state[5],
    )  # fmt: skip
    deviation, holding, speed = motion
    bearing, dcpa, tcpa = risk_fields[1], risk_fields[2], risk_fields[3]
    acted, acted_early, failed, port_turn, stand_on_violation, stand_on_port_turn = flags
    gives_way, stands_on, starboard_duty, crossing_stand_on = tables[0], tables[1], tables[2], tables[3]
    min_change, min_slowdown, port_tolerance, stand_on_tolerance = settings[5], settings[6], settings[7], settings[8]
    speed_tolerance, late_penalty, max_dcpa = settings[9], settings[10], settings[11]
    n = latched.shape[1]
    duty, late, violation = scratch
    duty[:], late[:], violation[:] = False, False, False
    # Give-way duties first (a stand-on ship's checks read whether the other ship has failed to act).
    for i in range(n):
        dev, keeps = deviation[i], holding[i]
        for j in range(n):
            value = latched[s, i, j]
            if not gives_way[value]:
                continue
            duty[i] = True
            tau = nominal_cpa_time[s, i, j] - now
            turned = keeps and (dev >= min_change if starboard_duty[value] else abs(dev) >= min_change)
            if turned or speed[i] <= (1.0 - min_slowdown) * ref_speed[s, i, j]:
                if not acted[s, i, j]:
                    action_tcpa[s, i, j] = tau
                    acted_early[s, i, j] = tau >= early_deadline[s, i, j]
                acted[s, i, j] = True
            at_risk = dcpa[s, i, j] <= max_dcpa and tcpa[s, i, j] >= 0.0
            late[i, j] = not acted[s, i, j] and at_risk and tau < early_deadline[s, i, j]
            failed_now = late[i, j] and tau < failed_deadline[s, i, j]
            port_now = starboard_duty[value] and keeps and dev <= -port_tolerance
            failed[s, i, j] = failed[s, i, j] or failed_now
            port_turn[s, i, j] = port_turn[s, i, j] or port_now
            violation[i, j] = failed_now or port_now
    for i in range(n):
        dev, keeps, worst = deviation[i], holding[i], 0.0
        for j in range(n):
            value = latched[s, i, j]
            if stands_on[value]:
                other_failed, reference_speed = failed[s, j, i], ref_speed[s, i, j]
                off_course = keeps and abs(dev) > stand_on_tolerance
                if (off_course or abs(speed[i] - reference_speed) > speed_tolerance * reference_speed) and not (
                    other_failed or duty[i]
                ):
                    stand_on_violation[s, i, j] = violation[i, j] = True
                if crossing_stand_on[value] and other_failed and keeps and dev <= -port_tolerance and bearing[s, i, j] < 0.0:
                    stand_on_port_turn[s, i, j] = violation[i, j] = True
            worst = max(worst, 1.0 if violation[i, j] else (late_penalty if late[i, j] else 0.0))
        penalty[i] = worst


@_jit
def step_terms(
    agents: NDArray[np.intp],
    vessel_fields: tuple[NDArray[np.float64], ...],
    risk_fields: tuple[NDArray[np.float64], ...],
    flags: tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]],
    agent_state: tuple[NDArray[np.float64], ...],
    agent_constants: tuple[NDArray[np.float64], ...],
    actions: tuple[NDArray[np.float64], NDArray[np.float64]],
    timing: tuple[float, float],
    columns: NDArray[np.intp],
    terms: NDArray[np.float64],
    off_path: NDArray[np.bool_],
) -> bool:
    """The departure test, the continuous reward terms and the episode metrics of
    :meth:`eadrl.envs.maritime.task.MaritimeTask._resolve_outcomes` for S scenes, agent by agent, the agents' state
    in place.

    :param agents: (A,) the agents' vessel indices
    :param vessel_fields: the (S, N, 6) vessel states, (S, N) speeds over ground, cross-track errors, distances to
        goal and COLREGs step penalties [m, rad, m/s, rad/s; m/s; m; m; 1]
    :param risk_fields: the (S, N, N) distance, DCPA, TCPA, domain radius and collision risk [m, m, s, m, 1]
    :param flags: the (S, N) vessels that exist (not padding), past their final way-point and with a give-way duty
        latched, and the (S, A) active agents
    :param agent_state: the (S, A) previous absolute cross-track errors [m], time spent departing [s], previous
        distances to goal [m], least distances [m], sums of absolute cross-track errors [m] and path lengths [m],
        and the (S, A, 2) previous positions [m]
    :param agent_constants: the (S, A) off-path limits [m], planned steps [m], lengths [m] and cruise speeds [m/s]
    :param actions: the (S, A, 2) last and previous normalised actions
    :param timing: the decision interval [s] and the off-path grace time [s]
    :param columns: the terms' columns of path keeping, progress, speed keeping, collision risk, COLREGs and
        control smoothness
    :param terms: (S, A, T) receives those terms (the other columns untouched)
    :param off_path: (S, A) receives whether each agent has departed its path for the grace time
    :return: whether an agent is past its final way-point or off its path (an episode may end)
    """
    state, speed, cross_track, goal_distance, penalty = vessel_fields
    distance, dcpa, tcpa, radius, risk = risk_fields
    exists, past_goal, duty, active = flags
    abs_cross_prev, departing_s, goal_prev, min_distance, sum_abs_cross, path_length, last_position = agent_state
    off_path_limit, planned_step, length, cruise = agent_constants
    last_action, prev_action = actions
    interval, grace = timing
    path_keeping, progress, speed_keeping, collision_risk, colregs, smoothness = columns
    ends = False
    for s in range(speed.shape[0]):
        for a in range(agents.shape[0]):
            i = agents[a]
            closing, worst, nearest = False, 0.0, math.inf
            for j in range(speed.shape[1]):
                if tcpa[s, i, j] > 0.0 and dcpa[s, i, j] < radius[s, i, j] and exists[s, j]:
                    closing = True
                    worst = max(worst, risk[s, i, j])
                nearest = min(nearest, distance[s, i, j])
            abs_cross = abs(cross_track[s, i])
            departing = abs_cross > max(abs_cross_prev[s, a], off_path_limit[s, a]) and not (duty[s, i] or closing)
            departing_s[s, a] = departing_s[s, a] + interval if departing else 0.0
            off_path[s, a] = departing_s[s, a] >= grace
            ends = ends or off_path[s, a] or past_goal[s, i]
            abs_cross_prev[s, a] = abs_cross
            row = terms[s, a]
            row[path_keeping] = math.expm1(-abs_cross / length[s, a])
            row[progress] = (goal_prev[s, a] - goal_distance[s, i]) / planned_step[s, a]
            goal_prev[s, a] = goal_distance[s, i]
            ratio = (speed[s, i] - cruise[s, a]) / cruise[s, a]
            row[speed_keeping] = -(ratio * ratio)
            row[collision_risk] = -worst
            row[colregs] = -penalty[s, i]
            turn, push = last_action[s, a, 0] - prev_action[s, a, 0], last_action[s, a, 1] - prev_action[s, a, 1]
            row[smoothness] = -(turn * turn + push * push) / 8.0
            travelled = math.hypot(state[s, i, 0] - last_position[s, a, 0], state[s, i, 1] - last_position[s, a, 1])
            last_position[s, a, 0], last_position[s, a, 1] = state[s, i, 0], state[s, i, 1]
            if active[s, a]:
                min_distance[s, a] = min(min_distance[s, a], nearest)
                sum_abs_cross[s, a] += abs_cross
                path_length[s, a] += travelled
    return ends


@_jit
def update_segments(
    table: NDArray[np.float64],
    row_offset: NDArray[np.int64],
    segment: NDArray[np.int64],
    vessel_constants: tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    position: NDArray[np.float64],
    out: NDArray[np.float64],
    past_final: NDArray[np.bool_],
) -> None:
    """:func:`eadrl.envs.maritime.guidance._update_segments` for M vessels, one at a time: switch the way-points
    where due (``segment`` in place), then the path-following errors into ``out`` and ``past_final``.

    :param table: (rows, 7) segments: start north/east, cos, sin, length, path angle, length after [m, 1, m, rad, m]
    :param row_offset: (M,) row of each vessel's first segment in ``table``
    :param segment: (M,) active segments, advanced in place
    :param vessel_constants: the (M,) last real segments, switch radii [m], LOS look-ahead distances [m] and the
        (M, 2) final way-points [m]
    :param position: (M, 2) NED positions [m]
    :param out: (6, M) receives the path angle [rad], along-track distance [m], cross-track error [m], LOS heading
        [rad], distance to goal along the path [m] and straight-line goal distance [m]
    :param past_final: (M,) receives whether each vessel has crossed the line abeam of its final way-point
    """
    last_segment, switch_radius_m, lookahead_m, goal_m = vessel_constants
    two_pi = 2.0 * math.pi
    for v in range(segment.shape[0]):
        north, east = position[v, 0], position[v, 1]
        while True:
            row = table[row_offset[v] + segment[v]]
            offset_north, offset_east = north - row[0], east - row[1]
            along = offset_north * row[2] + offset_east * row[3]
            to_go = row[4] - along
            if not (to_go < switch_radius_m[v] and segment[v] < last_segment[v]):
                break
            segment[v] += 1
        cross = offset_east * row[2] - offset_north * row[3]
        out[0, v], out[1, v], out[2, v] = row[5], along, cross
        out[3, v] = (row[5] - math.atan(cross / lookahead_m[v]) + math.pi) % two_pi - math.pi
        out[4, v] = max(to_go + row[6], 0.0)
        out[5, v] = math.hypot(goal_m[v, 0] - north, goal_m[v, 1] - east)
        past_final[v] = segment[v] == last_segment[v] and to_go <= 0.0


@_jit
def screen_targets(
    rng: np.random.Generator,
    attempts: int,
    kind: int,
    operands: tuple[int, int, NDArray[np.float64], NDArray[np.float64]],
    ego: tuple[float, float],
    tracks: NDArray[np.float64],
    draws: NDArray[np.float64],
) -> tuple[int, int]:
    """The encounter generator's target draws up to the first that its screen keeps
    (:meth:`~eadrl.envs.maritime.generator.EncounterGenerator._draw_target` without building the target): the same
    draws from ``rng`` (numba's Generator gives numpy's values), the same screen on plain floats.

    :param rng: the generator's random generator, advanced in place
    :param attempts: most candidates to draw
    :param kind: the pair kind's index in ``operands``' table, or -1 to draw one of the first ``n_random`` per candidate
    :param operands: (``n_random``, index of the slow vessel's kind, (K, 4) table of the kinds' intersection angle
        [deg] and speed-ratio ranges (the slow vessel's: its speed range [m/s]), (8,) conflict-time range [s],
        miss-distance range [m], smallest start separation [m], smallest target-target DCPA [m], screen tolerance,
        CPA horizon [s])
    :param ego: the ego's course [rad] and speed [m/s]
    :param tracks: (P, 4) start north, east [m] and velocity north, east [m/s] of the ego (row 0) and the placed targets
    :param draws: (5,) receives the kept candidate's standard uniforms in draw order (conflict time, intersection angle
        or slow speed, speed ratio except for the slow vessel, miss distance, its side)
    :return: (candidates drawn, the kept candidate's kind index, or -1 if every one was screened out)
    """
    n_random, slow, table, limits = operands
    time_low, time_high, miss_low, miss_high, min_separation, min_dcpa, tolerance, horizon = limits
    ego_course, ego_speed = ego
    start_north0, start_east0, ego_north, ego_east = tracks[0, 0], tracks[0, 1], tracks[0, 2], tracks[0, 3]
    used = 0
    while used < attempts:
        used += 1
        k = kind if kind >= 0 else int(rng.integers(0, n_random))
        count = 4 if k == slow else 5
        for d in range(count):
            draws[d] = rng.random()
        time_s = time_low + (time_high - time_low) * draws[0]
        low, high = table[k, 0], table[k, 1]
        if k == slow:
            intersection, speed = 0.0, low + (high - low) * draws[1]
        else:
            intersection = low + (high - low) * draws[1]
            speed = ego_speed * (table[k, 2] + (table[k, 3] - table[k, 2]) * draws[2])
        miss = (miss_low + (miss_high - miss_low) * draws[count - 2]) * (1.0 if draws[count - 1] < 0.5 else -1.0)
        course = ego_course + math.radians(intersection)
        north, east = speed * math.cos(course), speed * math.sin(course)
        rel_north, rel_east = north - ego_north, east - ego_east
        rel_speed = math.hypot(rel_north, rel_east)
        if rel_speed == 0.0:
            return used, k
        offset = miss / rel_speed
        start_north = start_north0 + ((ego_north - north) * time_s - offset * rel_east)
        start_east = start_east0 + ((ego_east - east) * time_s + offset * rel_north)
        rejected = False
        for p in range(tracks.shape[0]):
            gap_north, gap_east = start_north - tracks[p, 0], start_east - tracks[p, 1]
            if math.hypot(gap_north, gap_east) < min_separation - tolerance:
                rejected = True
                break
            if p > 0:
                closing_north, closing_east = north - tracks[p, 2], east - tracks[p, 3]
                speed_sq = closing_north * closing_north + closing_east * closing_east
                if speed_sq == 0.0:
                    continue
                tcpa = -(gap_north * closing_north + gap_east * closing_east) / speed_sq
                dcpa = math.hypot(gap_north + tcpa * closing_north, gap_east + tcpa * closing_east)
                if tolerance <= tcpa <= horizon - tolerance and dcpa < min_dcpa - tolerance:
                    rejected = True
                    break
        if not rejected:
            return used, k
    return used, -1
