"""Pairwise collision-risk geometry: DCPA/TCPA, the Chun et al. (2021) ship domain and collision-risk index.

Everything is vectorised over all ordered vessel pairs of a scene at once; entry ``[i, j]`` of a pairwise
array describes target ``j`` as seen from own ship ``i``.

Sources:

* DCPA/TCPA: Lenart (1983, Journal of Navigation).
* Ship domain and collision-risk index: Chun et al. (2021, Ocean Engineering), as ported in
  ``MarWaltz/TUD_RL`` (``VesselFnc.get_ship_domain``, ``MMG_Env._get_CR``); restated in the project reference
  (``maritime.md`` §6, §7).

Conventions: NED, positions and velocities (north, east); bearings clockwise from the bow.

Time unit of the CR index: the TCPA term of ``cr_cpa`` adds ``1.5 * TCPA`` (``20 * |TCPA|`` once the CPA
has passed) to a distance in metres. The port of this index in ``MarWaltz/TUD_RL``
(``tud_rl/envs/_envs/MMG_Env.py``, ``_get_CR``) feeds TCPA in **seconds** (its ``tcpa`` works on metres and
m/s) with ``d_R = 3704 m``. The same is done here, i.e. the weights are read as speeds in m/s: TCPA alone
brings ``cr_cpa`` down to 0.1 at ``d_R / 1.5 = 2469 s`` (≈ 41 min) ahead, and to 0.1 at 185 s after the CPA.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Relative speeds below this (squared) count as "no relative motion": TCPA = 0, DCPA = range [m²/s²].
MIN_REL_SPEED_SQ_M2_S2 = 1e-9
#: Distance at which ``cr_cpa`` equals :data:`CR_AT_RISK_DISTANCE` (2 NM, Chun et al. 2021) [m].
DEFAULT_RISK_DISTANCE_M = 3704.0
#: ``cr_cpa`` at DCPA' = ``risk_distance_m`` and TCPA = 0 (Chun et al. 2021).
CR_AT_RISK_DISTANCE = 0.1
#: Weight of a positive TCPA in ``cr_cpa`` (Chun et al. 2021; TCPA in s, see module docstring) [m/s].
TCPA_WEIGHT_M_S = 1.5
#: Weight of ``|TCPA|`` once the CPA has passed (TCPA < 0) (Chun et al. 2021) [m/s].
PAST_TCPA_WEIGHT_M_S = 20.0
#: ``cr_ed`` decays with the distance beyond the domain on a scale of this fraction of ``risk_distance_m``.
ED_SCALE_FRACTION = 0.3
#: Bow-crossing inflation applies while the own ship is within this angle of the target's bow at CPA [rad].
BOW_CROSSING_SECTOR_RAD = np.deg2rad(30.0)

_LN_CR_AT_RISK_DISTANCE = float(np.log(CR_AT_RISK_DISTANCE))
# Inflation factor 1.2 - exp(-ln(5) |alpha| / 30°): 0.2 dead ahead, 1.0 at 30° (Chun et al. 2021).
_BOW_CROSSING_DECAY_PER_RAD = float(np.log(5.0) / BOW_CROSSING_SECTOR_RAD)
# Floor of range / domain radius before dividing by it (only 0 for coincident points).
_TINY = 1e-300
# 0-d array operands: a ufunc call with one is ~0.15 µs faster than with a Python float.
_ZERO, _ONE, _BOW_FACTOR_MAX = np.array(0.0), np.array(1.0), np.array(1.2)
_NEG_BOW_DECAY, _MINUS_I = np.array(-_BOW_CROSSING_DECAY_PER_RAD), np.array(-1j)
_TCPA_WEIGHT, _NEG_PAST_TCPA_WEIGHT = np.array(TCPA_WEIGHT_M_S), np.array(-PAST_TCPA_WEIGHT_M_S)


class PairwiseRisk(NamedTuple):
    """Pairwise risk geometry of a scene; every field has shape (N, N), ``[i, j]`` = target j seen from own ship i.

    Diagonal (a vessel and itself), treated as a target infinitely far dead ahead with no relative motion:
    ``distance_m = dcpa_m = inf``, ``relative_bearing_rad = 0``, ``tcpa_s = 0``, ``domain_radius_m`` = the bow
    semi-axis, ``in_domain = False``, ``collision_risk = 0``.

    :param distance_m: current range [m]; symmetric
    :param relative_bearing_rad: bearing of j from i's bow (heading, not course), clockwise, in (-pi, pi] [rad]
    :param dcpa_m: distance at the closest point of approach (constant velocities) [m]; symmetric
    :param tcpa_s: time to the CPA [s], negative once it has passed; symmetric
    :param domain_radius_m: radius of i's ship domain towards j's current bearing [m] (0 if i and j coincide)
    :param in_domain: j lies inside (or on the boundary of) i's ship domain
    :param collision_risk: Chun et al. (2021) collision-risk index CR in [0, 1] of j for i (1 inside the domain)
    """

    distance_m: NDArray[np.float64]
    relative_bearing_rad: NDArray[np.float64]
    dcpa_m: NDArray[np.float64]
    tcpa_s: NDArray[np.float64]
    domain_radius_m: NDArray[np.float64]
    in_domain: NDArray[np.bool_]
    collision_risk: NDArray[np.float64]


def _tcpa_s(pos_and_vel: NDArray[np.complex128]) -> NDArray[np.float64]:
    """TCPA = -Re(p conj v) / |v|², 0 where |v|² < :data:`MIN_REL_SPEED_SQ_M2_S2` (vectors as north + i east).

    :param pos_and_vel: (2, ...) relative positions p and relative velocities v
    :return: (...) TCPA [s]
    """
    dots = (pos_and_vel * pos_and_vel[1].conj()).real  # [Re(p conj v), |v|²] in one product
    vv = dots[1]
    tcpa = np.divide(dots[0], vv, out=np.zeros(vv.shape), where=vv >= MIN_REL_SPEED_SQ_M2_S2)
    return np.negative(tcpa, out=tcpa)


def cpa(rel_pos_m: ArrayLike, rel_vel_m_s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """DCPA and TCPA (Lenart 1983): TCPA = -(p·v)/|v|², DCPA = |p + v·TCPA|.

    With no relative motion (|v|² < :data:`MIN_REL_SPEED_SQ_M2_S2`) the range never changes: TCPA = 0 and
    DCPA = range. A negative TCPA means the CPA lies in the past (the vessels are diverging).

    :param rel_pos_m: (..., 2) target minus own position, north/east [m]
    :param rel_vel_m_s: (..., 2) target minus own ground velocity, north/east [m/s]; broadcast with ``rel_pos_m``
    :return: DCPA [m] and TCPA [s], each of the broadcast shape without the last axis
    """
    p = np.asarray(rel_pos_m, dtype=np.float64)
    v = np.asarray(rel_vel_m_s, dtype=np.float64)
    if p.ndim == 0 or v.ndim == 0 or p.shape[-1] != 2 or v.shape[-1] != 2:
        raise ValueError(f"cpa: expected (..., 2) relative position and velocity, got shapes {p.shape} and {v.shape}")
    try:
        np.broadcast_shapes(p.shape, v.shape)
    except ValueError as err:
        raise ValueError(f"cpa: shapes {p.shape} and {v.shape} do not broadcast") from err
    p_c, v_c = np.broadcast_arrays(p[..., 0] + 1j * p[..., 1], v[..., 0] + 1j * v[..., 1])
    tcpa = _tcpa_s(np.stack((p_c, v_c)))
    return np.abs(p_c + v_c * tcpa), tcpa


# Rows: bow A, starboard D, stern C, port B; columns: coefficients of (L, B_ship) (Chun et al. 2021).
_SEMI_AXES_COEF = np.array([[3.5, 0.0], [3.0, 0.5], [1.5, 0.0], [1.0, 0.5]])


def _semi_axes_m(length_and_beam_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, N) semi-axes (bow, starboard, stern, port) from a (2, N) stack of lengths and beams [m], validated."""
    # min() > 0 also rejects NaN.
    if not (length_and_beam_m.size and length_and_beam_m.min() > 0.0 and length_and_beam_m.max() < np.inf):
        raise ValueError(
            f"ship domain: length_m and beam_m must be finite and > 0, got {length_and_beam_m[0]} and {length_and_beam_m[1]}"
        )
    return _SEMI_AXES_COEF @ length_and_beam_m


def ship_domain_semi_axes_m(
    length_m: ArrayLike, beam_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Semi-axes of the Chun et al. (2021) four-quadrant elliptical ship domain.

    Bow A = 3.5 L, port B = L + 0.5 B_ship, stern C = 1.5 L, starboard D = 3 L + 0.5 B_ship
    (e.g. KVLCC2, L 320 m, B 58 m: A 1120, B 349, C 480, D 989 m). Always A > C and D > B.

    :param length_m: length between perpendiculars L [m], finite and > 0
    :param beam_m: beam B_ship [m], finite and > 0; broadcast with ``length_m``
    :return: (bow A, port B, stern C, starboard D) [m], each of the broadcast shape
    """
    try:
        length, beam = np.broadcast_arrays(np.asarray(length_m, dtype=np.float64), np.asarray(beam_m, dtype=np.float64))
    except ValueError as err:
        raise ValueError(f"ship domain: length_m and beam_m do not broadcast: {length_m!r}, {beam_m!r}") from err
    bow, starboard, stern, port = _semi_axes_m(np.array((length.ravel(), beam.ravel()))).reshape((4, *length.shape))
    return bow, port, stern, starboard


def _range_over_radius(
    body: NDArray[np.complex128], inv_ahead_starboard: NDArray[np.float64], inv_astern_port: NDArray[np.float64]
) -> NDArray[np.float64]:
    """d / r(theta) for points ``body`` = d exp(i theta) in a ship's body frame (real ahead, imaginary to starboard).

    d / r = [(d sin theta / a)² + (d cos theta / b)²]^(1/2) with Chun et al.'s quadrant semi-axes: a = D to
    starboard, B to port; b = A ahead, C astern. Since A > C and D > B, the quadrant's scaled coordinate is the
    smaller (more negative) of the two products, so no branch is needed.

    :param body: C-contiguous complex array (...)
    :param inv_ahead_starboard: (1/A, 1/D), shape broadcasting with (..., 2) [1/m]
    :param inv_astern_port: (1/C, 1/B), same shape [1/m]
    :return: array (...); <= 1 inside the domain
    """
    along_across = body.view(np.float64).reshape((*body.shape, 2))
    scaled = np.minimum(along_across * inv_ahead_starboard, along_across * inv_astern_port)
    return np.abs(scaled.view(np.complex128)[..., 0])


def ship_domain_radius_m(relative_bearing_rad: ArrayLike, length_m: ArrayLike, beam_m: ArrayLike) -> NDArray[np.float64]:
    """Radius of the Chun et al. (2021) ship domain towards a relative bearing.

    r(theta) = [(sin theta / a)² + (cos theta / b)²]^(-1/2) with (a, b) = (D, A) on the starboard bow,
    (D, C) starboard quarter, (B, C) port quarter, (B, A) port bow (see :func:`ship_domain_semi_axes_m`);
    so r(0) = A, r(90°) = D, r(180°) = C, r(270°) = B.

    :param relative_bearing_rad: bearing clockwise from the bow [rad] (any range)
    :param length_m: length L [m]
    :param beam_m: beam [m]; all three broadcast together
    :return: radius [m]
    """
    theta, length, beam = np.broadcast_arrays(
        np.asarray(relative_bearing_rad, dtype=np.float64),
        np.asarray(length_m, dtype=np.float64),
        np.asarray(beam_m, dtype=np.float64),
    )
    inv = 1.0 / _semi_axes_m(np.array((length.ravel(), beam.ravel())))
    return 1.0 / _range_over_radius(np.exp(1j * theta.ravel()), inv[:2].T, inv[2:].T).reshape(theta.shape)


@functools.lru_cache(maxsize=32)
def _domain_coefficients(
    length_and_beam_bytes: bytes, n: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Bow semi-axes and inverse semi-axes of a scene's ships, from its (2, N) lengths/beams given as bytes.

    Memoised: vessel dimensions rarely change within a scene, and this saves a few µs per env step. The inverse
    semi-axes are laid out for the (2, N, N, 2) float view of the pairwise [now, CPA] body-frame positions in
    :func:`pairwise_risk` (same-shape products are faster than broadcasting ones). The arrays are read-only.

    :return: (N,) bow semi-axes A [m]; (2, N, N, 2) (1/A, 1/D) and (1/C, 1/B) of own ship i [1/m]
    """
    semi_axes = _semi_axes_m(np.frombuffer(length_and_beam_bytes, dtype=np.float64).reshape(2, n))
    inv = 1.0 / semi_axes
    out = (
        semi_axes[0],
        np.ascontiguousarray(np.broadcast_to(inv[:2].T[:, None, :], (2, n, n, 2))),
        np.ascontiguousarray(np.broadcast_to(inv[2:].T[:, None, :], (2, n, n, 2))),
    )
    for array in out:
        array.flags.writeable = False
    return out


def _vessel_arrays(
    position_m: ArrayLike, velocity_m_s: ArrayLike, heading_rad: ArrayLike
) -> tuple[NDArray[np.complex128], NDArray[np.float64]]:
    """Validated (2, N) complex [positions; velocities] (north + i east) and (N,) float headings.

    :raises ValueError: unless the headings have shape (N,), N >= 1, and positions and velocities (N, 2)
    """
    psi = np.asarray(heading_rad, dtype=np.float64)
    if psi.ndim != 1 or psi.shape[0] == 0:
        raise ValueError(f"heading_rad: expected shape (N,) with N >= 1, got {psi.shape}")
    n = psi.shape[0]
    pos = np.asarray(position_m, dtype=np.float64)
    vel = np.asarray(velocity_m_s, dtype=np.float64)
    if pos.shape != (n, 2) or vel.shape != (n, 2):
        raise ValueError(f"position_m and velocity_m_s: expected shape ({n}, 2), got {pos.shape} and {vel.shape}")
    return np.concatenate((pos, vel)).view(np.complex128).reshape(2, n), psi


def pairwise_risk(
    position_m: ArrayLike,
    velocity_m_s: ArrayLike,
    heading_rad: ArrayLike,
    length_m: ArrayLike,
    beam_m: ArrayLike,
    risk_distance_m: float = DEFAULT_RISK_DISTANCE_M,
) -> PairwiseRisk:
    """Range, bearing, DCPA/TCPA, ship domain and Chun et al. (2021) collision risk of every ordered pair.

    CR of target j for own ship i (reference ``maritime.md`` §7.2):

    * CR = 1 if j lies inside i's domain (radius r at j's current relative bearing);
    * otherwise DCPA' = max(0, DCPA - r_CPA), r_CPA = i's domain radius towards j's bearing at the CPA (both
      on constant velocities, i keeping its heading); if TCPA >= 0 and i passes within 30° of j's bow at the
      CPA (angle alpha from j's heading), DCPA' *= 1.2 - exp(-ln 5 · |alpha| / 30°);
    * cr_cpa = exp((DCPA' + 1.5·TCPA) ln(0.1) / d_R) for TCPA >= 0, 20·|TCPA| in place of 1.5·TCPA after the
      CPA (TCPA in s, weights in m/s, see the module docstring); cr_ed = exp(-(range - r) / (0.3 d_R));
    * CR = min(1, max(cr_cpa, cr_ed)) (computed as exp(min(0, max of the two exponents))).

    Positions and velocities are not checked for NaN (they propagate).

    :param position_m: (N, 2) north/east positions [m]
    :param velocity_m_s: (N, 2) ground velocities, north/east (so DCPA/TCPA follow the course over ground) [m/s]
    :param heading_rad: (N,) headings, clockwise from north [rad] (orient the ship domains and bearings)
    :param length_m: (N,) lengths L [m], > 0
    :param beam_m: (N,) beams [m], > 0
    :param risk_distance_m: d_R, distance at which cr_cpa = 0.1 (2 NM in Chun et al. 2021) [m], > 0
    :return: :class:`PairwiseRisk` with (N, N) fields
    """
    positions_and_velocities, psi = _vessel_arrays(position_m, velocity_m_s, heading_rad)
    n = psi.shape[0]
    if np.shape(length_m) != (n,) or np.shape(beam_m) != (n,):
        raise ValueError(f"length_m and beam_m: expected shape ({n},) each, got {np.shape(length_m)} and {np.shape(beam_m)}")
    return pairwise_risk_of(positions_and_velocities, psi, domain_coefficients(length_m, beam_m), risk_distance_m)


def domain_coefficients(
    length_m: ArrayLike, beam_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The ship-domain operands of :func:`pairwise_risk_of` for a scene's (N,) lengths and beams (read-only arrays).

    :raises ValueError: unless lengths and beams are finite and > 0
    """
    n = np.shape(length_m)[0]
    dimensions = np.asarray(length_m, dtype=np.float64).tobytes() + np.asarray(beam_m, dtype=np.float64).tobytes()
    return _domain_coefficients(dimensions, n)


def vessel_arrays(position_m: NDArray[np.float64], velocity_m_s: NDArray[np.float64]) -> NDArray[np.complex128]:
    """(2, N) complex [positions; velocities] (north + i east) from (N, 2) float arrays, unchecked: the first
    operand of :func:`pairwise_risk_of` and of :func:`~eadrl.envs.maritime.colregs.classify_encounters_of`."""
    return np.concatenate((position_m, velocity_m_s)).view(np.complex128).reshape(2, -1)


def pairwise_risk_of(
    positions_and_velocities: NDArray[np.complex128],
    heading_rad: NDArray[np.float64],
    domain: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    risk_distance_m: float = DEFAULT_RISK_DISTANCE_M,
) -> PairwiseRisk:
    """:func:`pairwise_risk` on prepared operands, without checking shapes (the per-step call of the sea task).

    Leading axes before the vessel axis are scenes: (2, ..., N) operands give (..., N, N) fields, each scene's
    computed as it would be alone.

    :param positions_and_velocities: (2, ..., N) complex from :func:`vessel_arrays`
    :param heading_rad: (..., N) float headings [rad]
    :param domain: :func:`domain_coefficients` of the N vessels (per scene: bow semi-axes broadcasting with (..., N),
        inverse semi-axes with (2, ..., N, N, 2))
    :param risk_distance_m: d_R [m], > 0
    :return: :class:`PairwiseRisk` with (..., N, N) fields
    """
    if not 0.0 < risk_distance_m < np.inf:
        raise ValueError(f"risk_distance_m must be finite and > 0, got {risk_distance_m}")
    psi = heading_rad
    n = psi.shape[-1]
    bow_m, inv_ahead_starboard, inv_astern_port = domain

    # Complex plane: north + i east. Multiplying by conj(exp(i psi)) turns a world vector into a ship's
    # body frame (real part ahead, imaginary part to starboard).
    heading_conj = np.exp(psi * _MINUS_I)
    # rel[0]: relative position, rel[1]: relative velocity, then (in place) the relative position at the CPA.
    rel = positions_and_velocities[..., None, :] - positions_and_velocities[..., :, None]
    tcpa = _tcpa_s(rel)
    rel_now, rel_cpa = rel
    np.multiply(rel_cpa, tcpa, out=rel_cpa)
    rel_cpa += rel_now
    range_now_and_cpa = np.abs(rel)  # before the rotation: exactly symmetric in i, j
    cpa_in_target_frame = rel_cpa * heading_conj[..., None, :]
    rel *= heading_conj[..., :, None]
    # range / radius at the current bearing and at the bearing of the CPA; 0 only for coincident points.
    range_over_radius = _range_over_radius(rel, inv_ahead_starboard, inv_astern_port)
    # Domain radius; coincident points give 0 here (the diagonal is set to the bow semi-axis below); at the CPA,
    # DCPA = 0 makes DCPA' = 0 whatever the radius.
    radius_now_and_cpa = range_now_and_cpa / np.maximum(range_over_radius, _TINY)
    distance, dcpa = range_now_and_cpa
    radius, radius_cpa = radius_now_and_cpa
    # Diagonal: infinitely far (set here, so that the CR below comes out as exp(-inf) = 0 there).
    diagonal = slice(None, None, n + 1)
    pairs = (*range_now_and_cpa.shape[1:-2], n * n)  # per scene, the N * N pairs in a row
    range_now_and_cpa.reshape(2, *pairs)[..., diagonal] = np.inf
    dcpa_prime = np.maximum(dcpa - radius_cpa, _ZERO)

    # Bow crossing: |alpha| of the own ship (vector -c) from the target's bow at the CPA. The factor
    # min(1, 1.2 - exp(-ln 5 |alpha| / 30°)) is exactly 1 from 30° on; it applies only before the CPA.
    before_cpa = tcpa >= _ZERO
    alpha = np.arctan2(np.abs(cpa_in_target_frame.imag), -cpa_in_target_frame.real)
    dcpa_prime *= np.minimum(_BOW_FACTOR_MAX - np.exp(alpha * _NEG_BOW_DECAY) * before_cpa, _ONE)
    # 1.5·TCPA before the CPA, 20·|TCPA| after it.
    time_term_m = np.maximum(_TCPA_WEIGHT * tcpa, _NEG_PAST_TCPA_WEIGHT * tcpa)
    # CR = min(1, max(cr_cpa, cr_ed)) = exp(min(0, max(ln cr_cpa, ln cr_ed))).
    exponent = np.maximum(
        (dcpa_prime + time_term_m) * (_LN_CR_AT_RISK_DISTANCE / risk_distance_m),
        (radius - distance) * (1.0 / (ED_SCALE_FRACTION * risk_distance_m)),
    )
    risk = np.exp(np.minimum(exponent, _ZERO, out=exponent), out=exponent)
    in_domain = range_over_radius[0] <= _ONE
    # + 0.0 turns -0.0 into +0.0: dead astern is +pi (range (-pi, pi]) and coincident points read 0.
    rel_pos_body = rel_now + 0.0
    bearing = np.arctan2(rel_pos_body.imag, rel_pos_body.real)

    radius.reshape(pairs)[..., diagonal] = bow_m
    in_domain.reshape(pairs)[..., diagonal] = False
    return PairwiseRisk(
        distance_m=distance,
        relative_bearing_rad=bearing,
        dcpa_m=dcpa,
        tcpa_s=tcpa,
        domain_radius_m=radius,
        in_domain=in_domain,
        collision_risk=risk,
    )


@functools.lru_cache(maxsize=8)
def kernel_constants(risk_distance_m: float) -> NDArray[np.float64]:
    """The constants of the compiled risk kernel for a d_R (:func:`eadrl.envs.maritime.compiled.pairwise_risk`, run
    by :func:`eadrl.envs.maritime.colregs.sense_compiled`)."""
    constants = np.array(
        [
            MIN_REL_SPEED_SQ_M2_S2, _TINY, _BOW_CROSSING_DECAY_PER_RAD, 1.2, TCPA_WEIGHT_M_S, PAST_TCPA_WEIGHT_M_S,
            _LN_CR_AT_RISK_DISTANCE / risk_distance_m, 1.0 / (ED_SCALE_FRACTION * risk_distance_m),
        ]
    )  # fmt: skip
    constants.flags.writeable = False
    return constants
