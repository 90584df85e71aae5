"""Optional compiled (numba) kernels of the sea simulator's step: the fleet dynamics' sub-step loop, the pairwise
risk, the COLREGs encounter classification and the observation.

The numpy path (:class:`~eadrl.envs.maritime.dynamics.FleetDynamics`' fused matrix products) is the reference and the
default; these kernels compute the same model in plain loops, one vessel at a time, and are switched on by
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
def _features(z: NDArray[np.float64], left: NDArray[np.intp], right: NDArray[np.intp], abs_left: tuple[int, int]) -> None:
    """Write the features ``p`` of the state ``z[:13]`` into ``z[13:]``: products of two rows (``|left|`` for the
    pairs in ``abs_left``), then the cubic (the last pair times its right factor)."""
    n_work, n_pairs = z.shape[0] - left.shape[0] - 1, left.shape[0]
    for f in range(n_pairs):
        factor = z[left[f]]
        if abs_left[0] <= f < abs_left[1]:
            factor = abs(factor)
        z[n_work + f] = factor * z[right[f]]
    z[n_work + n_pairs] = z[n_work + n_pairs - 1] * z[right[n_pairs - 1]]


@_jit
def _derivative(
    z: NDArray[np.float64],
    rows: NDArray[np.intp],
    cols: NDArray[np.intp],
    values: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """``out = A^T z`` for the nonzero entries ``A[rows, cols] = values`` of the quadratic form."""
    out[:] = 0.0
    for e in range(rows.shape[0]):
        out[cols[e]] += z[rows[e]] * values[e]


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
) -> None:
    """Advance the moving vessels of S scenes by ``n_steps`` sub-steps of ``dt_s``, in place: autopilot demand within
    the magnitude limits, rate limit, RK4 with the actuators held (cos/sin integrated); then the heading wrapped to
    [-pi, pi) and sway / yaw rate below 1e-150 flushed to 0. Vessel column j of every scene has the parameters of
    index j.

    :param work: (S, 13, N) working arrays (rows of :mod:`eadrl.envs.maritime.dynamics`)
    :param integrators: (S, 2, N) autopilot integrators, stored multiplied by their gains
    :param heading_ref: (S, N) heading set-points [rad]
    :param speed_ref: (S, N) surge-speed set-points [m/s]
    :param moving: (S, N) vessels that move (the others are left exactly as they are)
    :param counts: (S,) vessels per scene (the columns beyond are skipped)
    :param n_steps: sub-steps
    :param dt_s: sub-step [s]
    :param form: per column, the nonzero entries of the quadratic form A (29, 13): (N, K) rows, columns and values
        (padded with zero values)
    :param products: the features' (15,) left and right rows and the pairs with a ``|left|`` factor
    :param law: the autopilot's (N, 4, 4) feedback gains, (2, N) set-point gains, (N,) quadratic resistance, (4, N)
        lower and upper signal limits and (2, N) integration gains times ``dt_s``
        (:meth:`~eadrl.envs.maritime.autopilot.HeadingSpeedAutopilot.law`)
    :param rate_step: (2, N) largest rudder [rad] and thrust [N] change per sub-step
    """
    rows, cols, values = form
    left, right, abs_left = products
    feedback, reference_gains, quadratic_resistance, lower, upper, integration_gains = law
    n_work = work.shape[1]
    z = np.empty(n_work + left.shape[0] + 1)
    start = np.empty(n_work)
    total = np.empty(n_work)
    slope = np.empty(n_work)
    signal = np.empty(4)
    base = np.empty(2)
    two_pi = 2.0 * math.pi
    for s in range(work.shape[0]):
        for j in range(counts[s]):
            if not moving[s, j]:
                continue
            x = work[s, :, j]
            heading = x[2]
            x[9] = math.cos(heading)
            x[10] = math.cos(heading - 0.5 * math.pi)
            # Set-point part of the unsaturated demands (the heading set-point within pi of the heading).
            reference = heading + ((heading_ref[s, j] - heading + math.pi) % two_pi - math.pi)
            u_ref = speed_ref[s, j]
            base[0] = reference_gains[0, j] * reference
            base[1] = reference_gains[1, j] * u_ref + quadratic_resistance[j] * abs(u_ref) * u_ref
            for _ in range(n_steps):
                for k in range(4):
                    value = integrators[s, k, j] + base[k] if k < 2 else (reference if k == 2 else u_ref)
                    for m in range(4):
                        value += feedback[j, k, m] * x[2 + m]
                    signal[k] = value
                for c in range(2):
                    demand = min(max(signal[c], lower[c, j]), upper[c, j])
                    error = min(max(signal[2 + c], lower[2 + c, j]), upper[2 + c, j])
                    if demand == signal[c] and error == signal[2 + c]:  # conditional integration
                        integrators[s, c, j] += error * integration_gains[c, j]
                    actuator = x[7 + c]
                    x[7 + c] = min(max(demand, actuator - rate_step[c, j]), actuator + rate_step[c, j])
                # RK4 with the actuators (and the drift) held.
                start[:] = x
                z[:n_work] = x
                _features(z, left, right, abs_left)
                _derivative(z, rows[j], cols[j], values[j], slope)
                total[:] = slope
                for factor, weight in ((0.5, 2.0), (0.5, 2.0), (1.0, 1.0)):
                    for w in range(n_work):
                        z[w] = start[w] + factor * dt_s * slope[w]
                    _features(z, left, right, abs_left)
                    _derivative(z, rows[j], cols[j], values[j], slope)
                    for w in range(n_work):
                        total[w] += weight * slope[w]
                for w in range(n_work):
                    x[w] = start[w] + (dt_s / 6.0) * total[w]
            x[2] = (x[2] + math.pi) % two_pi - math.pi
            for w in (4, 5):
                if abs(x[w]) < 1e-150:
                    x[w] = 0.0


def warm_up() -> float:
    """Compile (or load from the cache) every kernel by running it once on a small fleet.

    :return: the time it took [s]
    :raises RuntimeError: without numba
    """
    if not AVAILABLE:
        raise RuntimeError("the compiled kernels need numba (pip install 'eadrl[fast]')")
    from eadrl.envs.maritime.colregs import classify_encounters_compiled
    from eadrl.envs.maritime.dynamics import FleetDynamics
    from eadrl.envs.maritime.envs import SeaEncounterEnv
    from eadrl.envs.maritime.risk import domain_coefficients, pairwise_risk_compiled, vessel_arrays
    from eadrl.envs.maritime.vessel import SUPPLY_VESSEL

    start = time.perf_counter()
    fleet = FleetDynamics([SUPPLY_VESSEL] * 2, compiled=True)
    fleet.reset(np.array([[0.0, 0.0, 0.0, 5.0, 0.0, 0.0], [1000.0, 0.0, math.pi, 5.0, 0.0, 0.0]]))
    fleet.advance(np.array([0.1, 0.0]), np.array([5.0, 5.0]), 1.0)
    length = np.full(2, SUPPLY_VESSEL.length_m)
    operands = vessel_arrays(fleet.state[:, :2], fleet.velocity_ned_m_s)
    risk = pairwise_risk_compiled(operands, fleet.state[:, 2], domain_coefficients(length, np.full(2, SUPPLY_VESSEL.beam_m)))
    classify_encounters_compiled(operands, fleet.state[:, 2], risk)
    SeaEncounterEnv(config={"kernels": "numba"}).reset(seed=0)  # the observation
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
    for s in range(n_scenes):
        own = s % bow_m.shape[0]  # the domains of scene s (shared by all scenes when given once)
        for i in range(n):
            cos_i, sin_i = math.cos(heading_rad[s, i]), math.sin(heading_rad[s, i])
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
                cos_j, sin_j = math.cos(heading_rad[s, j]), math.sin(heading_rad[s, j])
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
