"""COLREGs Rules 13–17: encounter classification of every vessel pair and a compliance monitor.

Classification (:func:`classify_encounters`) uses the sectors that the rules themselves fix (reference
``maritime-2.md`` §1.1; sector sets compared in §1.2), so that **every** pair with a developing risk of collision
gets a role (threshold set A of Xu et al. 2020/2022, as in ``MarWaltz/TUD_RL``, leaves converging targets with a
course difference under 67.5° roleless, §1.2):

* **head-on** (Rule 14): nearly reciprocal courses, one ship nearly ahead of the other; both give way;
* **overtaking** (Rule 13(b)): a ship more than 22.5° abaft the other's beam that closes on her gives way
  (OVERTAKING), the other stands on (OVERTAKEN);
* **crossing** (Rules 15, 17): every other closing pair. The ship with the other on her own starboard side gives
  way (CROSSING_GIVE_WAY), the other stands on (CROSSING_STAND_ON).

Angles: beta = bearing of the target from the own ship, alpha = bearing of the own ship from the target (each
relative to that ship's course, clockwise), C_T = target course - own course. Courses come from the ground
velocity where the speed exceeds ``course_min_speed_m_s``, the heading otherwise (the geometry of an encounter,
as seen on radar/AIS, follows the course over ground; with drift in a current the heading can differ by several
degrees). The sectors and their sources are listed in :class:`ColregsThresholds`.

Compliance practice (what :class:`ColregsMonitor` checks) follows the reference §16: give-way action initiated
before a TCPA threshold and large enough to be readily apparent (Rule 8(b)), no port turn in head-on / crossing
give-way (Rules 14, 15), stand-on keeps course and speed until the give-way vessel fails to act (Rule 17(a)),
then does not turn to port for a vessel on her own port side in a crossing (Rule 17(c)). Manoeuvres are judged
against each vessel's planned course (its path's direction), and an overtaking duty holds until the overtaking
vessel is finally past and clear (Rule 13(d)).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eadrl.envs.maritime.compiled import monitor_step, require_numba
from eadrl.envs.maritime.geometry import wrap_angle_rad
from eadrl.envs.maritime.risk import PairwiseRisk, _vessel_arrays
from eadrl.envs.maritime.risk import kernel_constants as risk_kernel_constants


class Encounter(IntEnum):
    """COLREGs situation of an own ship with respect to one target."""

    NONE = 0
    HEAD_ON = 1  #: Rule 14, both give way (alter to starboard)
    CROSSING_GIVE_WAY = 2  #: Rule 15, target on own starboard side
    CROSSING_STAND_ON = 3  #: Rule 17, target on own port side
    OVERTAKING = 4  #: Rule 13, own ship overtakes the target (keeps clear)
    OVERTAKEN = 5  #: Rule 13/17, own ship is being overtaken (stands on)


class Role(IntEnum):
    """Duty of the own ship in an encounter."""

    NONE = 0
    GIVE_WAY = 1
    STAND_ON = 2


#: Role of the own ship per encounter (head-on: both give way).
ROLE_OF: Mapping[Encounter, Role] = MappingProxyType(
    {
        Encounter.NONE: Role.NONE,
        Encounter.HEAD_ON: Role.GIVE_WAY,
        Encounter.CROSSING_GIVE_WAY: Role.GIVE_WAY,
        Encounter.CROSSING_STAND_ON: Role.STAND_ON,
        Encounter.OVERTAKING: Role.GIVE_WAY,
        Encounter.OVERTAKEN: Role.STAND_ON,
    }
)
#: the own ship's Role value per Encounter value, for arrays of encounters (``ROLE_TABLE[encounters]``)
ROLE_TABLE: NDArray[np.intp] = np.array([int(ROLE_OF[Encounter(k)]) for k in range(len(Encounter))], dtype=np.intp)
# Plain ints and lookup tables indexed by Encounter value for array work (IntEnum operands are slow).
_NONE = int(Encounter.NONE)
_GIVES_WAY = np.array([ROLE_OF[e] == Role.GIVE_WAY for e in Encounter])
_STANDS_ON = np.array([ROLE_OF[e] == Role.STAND_ON for e in Encounter])
_STARBOARD_DUTY = np.array([e in (Encounter.HEAD_ON, Encounter.CROSSING_GIVE_WAY) for e in Encounter])
#: whether each Encounter value gives the own ship a give-way and a stand-on role (for the compiled kernels)
ROLE_FLAGS: tuple[NDArray[np.bool_], NDArray[np.bool_]] = (_GIVES_WAY, _STANDS_ON)
_IS_CROSSING_STAND_ON = np.array([e == Encounter.CROSSING_STAND_ON for e in Encounter])
_IS_OVERTAKING_PAIR = np.array([e in (Encounter.OVERTAKING, Encounter.OVERTAKEN) for e in Encounter])
# The monitor's tables for the compiled kernel (compiled.monitor_step).
_MONITOR_TABLES = np.stack([_GIVES_WAY, _STANDS_ON, _STARBOARD_DUTY, _IS_CROSSING_STAND_ON, _IS_OVERTAKING_PAIR])
# The stand-on situation of the target in a give-way situation of the own ship (HEAD_ON is its own mirror and is
# already in both views), indexed by the give-way value (see classify_encounters).
_STAND_ON_MIRROR = np.zeros(max(Encounter) + 1, dtype=np.int64)
_STAND_ON_MIRROR[Encounter.CROSSING_GIVE_WAY] = Encounter.CROSSING_STAND_ON
_STAND_ON_MIRROR[Encounter.OVERTAKING] = Encounter.OVERTAKEN
# 0-d array operands: a ufunc call with one is ~0.15 µs faster than with a Python scalar.
_ZERO, _I = np.array(0.0), np.array(1j)
_HEAD_ON_VALUE = np.array(int(Encounter.HEAD_ON))
_CROSSING_GIVE_WAY_VALUE = np.array(int(Encounter.CROSSING_GIVE_WAY))
_OVERTAKING_VALUE = np.array(int(Encounter.OVERTAKING))


def _is_finite_positive(value: float) -> bool:
    return math.isfinite(value) and value > 0.0


@dataclass(frozen=True)
class ColregsThresholds:
    """Sector limits and risk gate of :func:`classify_encounters` (beta, alpha, C_T as in the module docstring).

    Situations of a gated pair, in this order (each is decided from both ships, so the two views always agree):

    * head-on: |C_T - 180°| <= ``head_on_course_diff_deg`` and |beta| <= ``head_on_bearing_deg`` or
      |alpha| <= ``head_on_bearing_deg`` (either ship sees the other nearly ahead; Rule 14(c): in doubt,
      assume head-on);
    * overtaking: the own ship is more than 22.5° abaft the target's beam, |alpha| > ``overtaking_bearing_deg``
      (Rule 13(b): only the target's sternlight is visible, alpha in (112.5°, 247.5°)); the gate makes it closing.
      Overtaken: the mirror image;
    * crossing: every other gated pair. Side of the target: starboard for beta in (0°, ``overtaking_bearing_deg``],
      port for beta in [-``overtaking_bearing_deg``, 0°) (the sidelight sectors, Rule 21). The own ship gives
      way when it sees the target further to starboard than the target sees it (target to starboard and own ship
      not to the target's starboard, or own ship to the target's port and target not to own port: Rule 15 from
      either ship), and stands on in the mirror case. When both see the other on the same side (possible only off
      a collision course, e.g. nearly reciprocal courses passing starboard to starboard) the ship whose course the
      other crosses from starboard to port, C_T in (180°, 360°), gives way (on exactly reciprocal courses, a
      boundary of zero width, that sign is rounding noise; the result stays consistent).

    Sources (reference ``maritime-2.md`` §1.1–1.2): no distance, time or course window is given by the rules
    themselves; 112.5° is the Rule 13(b)/Rule 21 boundary. The head-on window is the colav-simulator scenario
    generator's head-on set (bearing ±20°, course 180° ± 15°); Kuwata et al. (2014) as coded in colav-simulator
    use the same 15° from reciprocal (``head_on_width`` 30°) with no bearing limit. Xu/TUD_RL's ±5° / ±5° and
    Annex I's ±3° for seeing both sidelights are narrower, but with them nearly reciprocal collision courses
    become crossings with a stand-on ship, against Rule 14(c) (in doubt, assume head-on).

    Gate: a pair gets a situation only while the range is closing (TCPA > 0) and either the CPA is close and near
    (DCPA <= ``max_dcpa_m`` and TCPA <= ``max_tcpa_s``) or the ships are already within ``close_range_m``. Gate
    values may be ``inf``. (TCPA = 0, no relative motion, is not closing: two ships on the same course at the same
    speed are not overtaking.)

    :param head_on_bearing_deg: half-width of the head-on bearing sector [deg] (20, colav-simulator generator)
    :param head_on_course_diff_deg: max deviation of C_T from reciprocal in head-on [deg] (15, Kuwata et al. 2014
        in colav-simulator)
    :param overtaking_bearing_deg: bearing from the bow beyond which a ship is more than 22.5° abaft the other's
        beam, also the aft limit of the crossing sectors [deg] (112.5, Rule 13(b))
    :param course_min_speed_m_s: below this speed the heading stands in for the course [m/s]
        (0.25 ≈ 0.5 kn, project choice: the course over ground of a nearly stopped ship is noise)
    :param max_tcpa_s: latest CPA considered [s] (1500 = 25 min, TUD_RL's critical TCPA)
    :param max_dcpa_m: largest DCPA considered a risk of collision [m] (1852 = 1 NM, common close-quarters limit)
    :param close_range_m: range within which any closing pair is gated in [m] (926 = 0.5 NM, project choice)
    """

    head_on_bearing_deg: float = 20.0
    head_on_course_diff_deg: float = 15.0
    overtaking_bearing_deg: float = 112.5
    course_min_speed_m_s: float = 0.25
    max_tcpa_s: float = 1500.0
    max_dcpa_m: float = 1852.0
    close_range_m: float = 926.0

    def __post_init__(self) -> None:
        if not (0.0 < self.head_on_bearing_deg < self.overtaking_bearing_deg < 180.0):
            raise ValueError(
                "ColregsThresholds: expected 0 < head_on_bearing_deg < overtaking_bearing_deg < 180, got "
                f"{self.head_on_bearing_deg} and {self.overtaking_bearing_deg}"
            )
        if not 0.0 < self.head_on_course_diff_deg < 90.0:
            raise ValueError(
                f"ColregsThresholds: head_on_course_diff_deg must be in (0, 90), got {self.head_on_course_diff_deg}"
            )
        if not (math.isfinite(self.course_min_speed_m_s) and self.course_min_speed_m_s >= 0.0):
            raise ValueError(
                f"ColregsThresholds: course_min_speed_m_s must be finite and >= 0, got {self.course_min_speed_m_s}"
            )
        for name in ("max_tcpa_s", "max_dcpa_m"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"ColregsThresholds: {name} must be > 0 (inf allowed), got {value}")
        if not self.close_range_m >= 0.0:
            raise ValueError(f"ColregsThresholds: close_range_m must be >= 0 (inf allowed), got {self.close_range_m}")

    @functools.cached_property
    def _operands(self) -> tuple[NDArray[np.float64], ...]:
        """0-d arrays for :func:`classify_encounters`: max_tcpa_s, max_dcpa_m, close_range_m, course_min_speed_m_s,
        cos of head_on_bearing and overtaking_bearing, and -cos of head_on_course_diff."""
        values = (self.max_tcpa_s, self.max_dcpa_m, self.close_range_m, self.course_min_speed_m_s)
        cosines = [math.cos(math.radians(angle)) for angle in (self.head_on_bearing_deg, self.overtaking_bearing_deg)]
        cosines.append(-math.cos(math.radians(self.head_on_course_diff_deg)))
        return tuple(np.array(value) for value in (*values, *cosines))


def _check_risk(risk: PairwiseRisk, pairs: tuple[int, ...]) -> None:
    for name in ("distance_m", "relative_bearing_rad", "dcpa_m", "tcpa_s", "domain_radius_m"):
        shape = np.shape(getattr(risk, name))
        if shape != pairs:
            raise ValueError(f"risk.{name}: expected shape {pairs}, got {shape}")


def classify_encounters(
    position_m: ArrayLike,
    heading_rad: ArrayLike,
    velocity_m_s: ArrayLike,
    risk: PairwiseRisk,
    thresholds: ColregsThresholds = ColregsThresholds(),
) -> NDArray[np.int64]:
    """COLREGs encounter of every own ship i with respect to every target j (sectors: :class:`ColregsThresholds`).

    Every gated pair that is not head-on or overtaking is a crossing, so every closing pair at risk gets a role.
    The result is exactly consistent: ``result[j, i]`` is the mirror of ``result[i, j]`` (HEAD_ON <-> HEAD_ON,
    CROSSING_GIVE_WAY <-> CROSSING_STAND_ON, OVERTAKING <-> OVERTAKEN). The diagonal is NONE.

    :param position_m: (N, 2) north/east positions [m]
    :param heading_rad: (N,) headings [rad] (stand in for the course of ships slower than
        ``thresholds.course_min_speed_m_s``)
    :param velocity_m_s: (N, 2) north/east ground velocities [m/s]
    :param risk: :func:`~eadrl.envs.maritime.risk.pairwise_risk` of the same scene (range, DCPA, TCPA gate)
    :param thresholds: sector limits and gate
    :return: (N, N) int array of :class:`Encounter` values
    """
    positions_and_velocities, psi = _vessel_arrays(position_m, velocity_m_s, heading_rad)
    _check_risk(risk, (psi.shape[0], psi.shape[0]))
    return classify_encounters_of(positions_and_velocities, psi, risk, thresholds)


def classify_encounters_of(
    positions_and_velocities: NDArray[np.complex128],
    heading_rad: NDArray[np.float64],
    risk: PairwiseRisk,
    thresholds: ColregsThresholds = ColregsThresholds(),
) -> NDArray[np.int64]:
    """:func:`classify_encounters` on prepared operands, without checks (the per-step call of the sea task).

    Leading axes before the vessel axis are scenes, each classified as it would be alone.

    :param positions_and_velocities: (2, ..., N) complex from :func:`~eadrl.envs.maritime.risk.vessel_arrays`
    :param heading_rad: (..., N) float headings [rad]
    :param risk: the scenes' pairwise risk, (..., N, N) fields
    :param thresholds: sector limits and gate
    :return: (..., N, N) int array of :class:`Encounter` values
    """
    psi = heading_rad
    max_tcpa, max_dcpa, close_range, min_speed, cos_head_on_bearing, cos_abaft_beam, neg_cos_reciprocal = thresholds._operands
    tcpa = risk.tcpa_s
    gate = (tcpa > _ZERO) & (((tcpa <= max_tcpa) & (risk.dcpa_m <= max_dcpa)) | (risk.distance_m <= close_range))
    if not gate.any():
        return np.zeros(tcpa.shape, dtype=np.int64)

    z, w = positions_and_velocities
    speed = np.abs(w)
    # Unit course vectors (north + i east): velocity direction, heading where nearly stopped.
    course = np.divide(w, speed, out=np.exp(psi * _I), where=speed > min_speed)
    course_conj = course.conj()

    # Target position in the own ship's course frame: real = d cos(beta), imag = d sin(beta). Sectors: nearly
    # ahead |beta| <= head-on limit; abaft |beta| > the 22.5°-abaft-the-beam limit; starboard/port sides otherwise.
    rel = (z[..., None, :] - z[..., :, None]) * course_conj[..., :, None]
    distance = np.abs(rel)
    nearly_ahead = rel.real >= distance * cos_head_on_bearing
    abaft = rel.real < distance * cos_abaft_beam
    starboard = ~abaft & (rel.imag > _ZERO)
    port = ~abaft & (rel.imag < _ZERO)

    # exp(i C_T): real = cos(C_T), imag = sin(C_T) < 0 for C_T in (180°, 360°) (target heading across to own port).
    course_diff = course[..., None, :] * course_conj[..., :, None]
    head_on = (course_diff.real <= neg_cos_reciprocal) & (nearly_ahead | nearly_ahead.swapaxes(-1, -2))
    # Only the give-way situations of i are built; each stand-on situation is the mirror of the other ship's
    # give-way one. Overtaking (4): i abaft j's beam; the second term only matters where a stopped ship's heading
    # stands in for its course (with true courses two closing ships are never both abaft each other's beam).
    overtaking = abaft.swapaxes(-1, -2) & ~abaft & ~head_on
    # Crossing give-way (2): j further to i's starboard than i to j's; on a tie, j crosses i's course to port
    # (sin C_T < 0; compared with the mirror entry, -sin C_T up to rounding, so that exactly one ship gives way).
    starboard_mirror, port_mirror = starboard.swapaxes(-1, -2), port.swapaxes(-1, -2)
    by_side = (starboard & ~starboard_mirror) | (port_mirror & ~port)
    tie = (starboard == starboard_mirror) & (port == port_mirror)
    sin_ct = course_diff.imag
    crossing_give_way = ~(head_on | overtaking | overtaking.swapaxes(-1, -2)) & (
        by_side | (tie & (sin_ct < sin_ct.swapaxes(-1, -2)))
    )
    # The three give-way relations exclude each other, and overtaking and crossing give-way hold for at most one
    # ship of a pair (by_side and sin_ct < sin_ct.T are antisymmetric), so adding the mirrors of j's gives each
    # entry one situation, and result[j, i] is exactly the mirror of result[i, j].
    encounter = head_on * _HEAD_ON_VALUE
    encounter += crossing_give_way * _CROSSING_GIVE_WAY_VALUE
    encounter += overtaking * _OVERTAKING_VALUE
    encounter *= gate
    encounter += _STAND_ON_MIRROR[encounter.swapaxes(-1, -2)]
    return encounter


#: the constant operands of :func:`sense_compiled` (:func:`sense_operands`)
SenseOperands = tuple[
    tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.int64],
]


def sense_operands(
    domain: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    risk_distance_m: float,
    thresholds: ColregsThresholds = ColregsThresholds(),
) -> SenseOperands:
    """The operands of :func:`sense_compiled` that stay the same over an episode (built once per reset).

    :param domain: :func:`~eadrl.envs.maritime.risk.domain_coefficients` of the N vessels, the same for every scene
        or one per scene
    :param risk_distance_m: d_R [m], > 0
    :param thresholds: sector limits and gate
    :raises ValueError: on a d_R that is not finite and > 0
    """
    if not 0.0 < risk_distance_m < np.inf:
        raise ValueError(f"risk_distance_m must be finite and > 0, got {risk_distance_m}")
    bow_m, inv_ahead_starboard, inv_astern_port = domain
    n = bow_m.shape[-1]
    kernel_domain = (
        bow_m.reshape(-1, n),
        inv_ahead_starboard.reshape(2, -1, n, n, 2),
        inv_astern_port.reshape(2, -1, n, n, 2),
    )
    return (
        kernel_domain, risk_kernel_constants(risk_distance_m), _gate_constants(thresholds), _kernel_constants(thresholds),
        _STAND_ON_MIRROR,
    )  # fmt: skip


def sense_compiled(
    state: NDArray[np.float64], velocity_m_s: NDArray[np.float64], alive: NDArray[np.bool_], operands: SenseOperands
) -> tuple[PairwiseRisk, NDArray[np.int64]]:
    """:func:`~eadrl.envs.maritime.risk.pairwise_risk_of` and :func:`classify_encounters_of` in one call of the
    compiled kernel (needs numba; the same fields up to rounding, :mod:`eadrl.envs.maritime.compiled`), the pairs with
    a vessel not ``alive`` masked: infinitely far, no risk, not in the domain, no encounter.

    :param state: (..., N, 6) vessel states [m, rad, m/s, rad/s]
    :param velocity_m_s: (..., N, 2) velocities over ground (north, east) [m/s]
    :param alive: (..., N) vessels in the scene
    :param operands: :func:`sense_operands` of the scenes' domains, d_R and thresholds
    :return: the :class:`~eadrl.envs.maritime.risk.PairwiseRisk` with (..., N, N) fields and the (..., N, N) int
        array of :class:`Encounter` values
    """
    from eadrl.envs.maritime.compiled import sense as kernel

    shape = alive.shape
    n = shape[-1]
    out = np.empty((6, *shape, n))
    in_domain = np.empty((*shape, n), dtype=bool)
    encounters = np.empty((*shape, n), dtype=np.int64)
    kernel(
        state.reshape(-1, n, 6), velocity_m_s.reshape(-1, n, 2), alive.reshape(-1, n), *operands,
        out.reshape(6, -1, n, n), in_domain.reshape(-1, n, n), encounters.reshape(-1, n, n),
    )  # fmt: skip
    distance, bearing, dcpa, tcpa, radius, risk = out
    return PairwiseRisk(distance, bearing, dcpa, tcpa, radius, in_domain, risk), encounters


@functools.lru_cache(maxsize=8)
def _gate_constants(thresholds: ColregsThresholds) -> NDArray[np.float64]:
    """The encounter gate's max_tcpa_s, max_dcpa_m and close_range_m for the compiled sense kernel."""
    constants = np.array([float(value) for value in thresholds._operands[:3]])
    constants.flags.writeable = False
    return constants


@functools.lru_cache(maxsize=8)
def _kernel_constants(thresholds: ColregsThresholds) -> NDArray[np.float64]:
    """course_min_speed_m_s and the cosines of :attr:`ColregsThresholds._operands` for the compiled kernel."""
    constants = np.array([float(value) for value in thresholds._operands[3:]])
    constants.flags.writeable = False
    return constants


# Per-pair flags of a latched encounter, and the per-vessel counters reported by ColregsMonitor.summary
# (those starting with "_" only feed the rates).
_FLAG_NAMES = ("acted", "acted_early", "failed", "port_turn", "stand_on_violation", "stand_on_port_turn")
_COUNT_NAMES = (
    "n_encounters",
    "n_head_on",
    "n_crossing_give_way",
    "n_crossing_stand_on",
    "n_overtaking",
    "n_overtaken",
    "n_give_way",
    "n_give_way_compliant",
    "n_give_way_late",
    "n_give_way_failed_to_act",
    "n_port_turns",
    "n_stand_on",
    "n_stand_on_violations",
    "n_stand_on_port_turns",
    "_give_way_decided",
    "_give_way_acted",
    "_stand_on_noncompliant",
)


class ColregsMonitor:
    """Latches each pair's encounter until it is resolved and checks Rules 8, 13–17 on the way.

    An encounter starts when :func:`classify_encounters` reports one for a pair with none latched; it keeps its
    type (and the own ship's reference speed, that of the previous step) until it is released:

    * head-on and crossing: once the CPA has passed (TCPA < 0, range opening), as in TUD_RL and colav-simulator
      (reference ``maritime-2.md`` §1.3);
    * overtaking / overtaken: only once the overtaking ship is *finally past and clear* (Rule 13(d)), so that a
      later change of bearing cannot turn her into a crossing vessel: the range is opening (TCPA < 0), it exceeds
      both ships' domains towards each other (``risk.domain_radius_m``, Chun et al. 2021: 3.5 L ahead of the
      overtaken ship, 1.5 L astern of the overtaker) and one ship is more than 22.5° abaft the other's beam
      (``thresholds.overtaking_bearing_deg`` from the bow, relative to the heading): the overtaken ship has
      fallen into the overtaker's sternlight sector (she has drawn ahead), or the overtaker is still in the
      overtaken ship's (she has fallen back, and a new approach from there would again be overtaking). Alongside,
      or at CPA, the duty holds;
    * any encounter: when the range exceeds ``release_distance_m``.

    Manoeuvres are judged against the *planned course*, the direction of the vessel's path where it is: the
    deviation is heading minus the planned course of the previous update (the course the vessel was steering for
    during the step), and a deviation that shrank since the previous update (the vessel turning back towards
    its plan, e.g. lagging behind a bend of its path) counts as neither an action nor a turn away.

    Deadlines are read on the encounter's clock, tau = TCPA_start - (time - time_start) (the TCPA had nobody
    manoeuvred), so that a manoeuvre's own effect on TCPA does not move them. Checks per latched pair, own
    ship i with role:

    * give-way (head-on, crossing give-way, overtaking): *acts* once it deviates from its planned course by at
      least ``min_course_change_deg`` (to starboard in head-on / crossing; either side when overtaking) or has
      slowed by at least ``min_speed_reduction_fraction`` relative to the reference speed; the action is *early*
      if taken while tau >= the early deadline ``min(early_action_tcpa_s, TCPA_start - reaction_time_s)``; it has
      *failed to act* if it has not acted by the time tau < ``min(give_way_failed_tcpa_s, TCPA_start -
      reaction_time_s)`` while DCPA <= ``thresholds.max_dcpa_m`` and the CPA is still ahead; a heading more than
      ``port_turn_tolerance_deg`` to port of the planned course in head-on / crossing give-way is a *port turn*;
    * stand-on (crossing stand-on, overtaken): a deviation from the planned course beyond
      ``stand_on_course_tolerance_deg`` or a speed change beyond ``stand_on_speed_tolerance_fraction`` before
      the give-way ship has failed to act is a *stand-on violation* (not counted while i has a give-way duty
      towards another ship); after that, in a crossing, a port deviation beyond ``port_turn_tolerance_deg``
      while the other ship is on i's port side is a *stand-on port turn* (Rule 17(c)).

    Step penalty per pair: 1 for a port turn, a failed give-way, a stand-on violation or a stand-on port turn
    in progress; ``late_action_penalty`` while a give-way ship past the early deadline has not acted
    (DCPA still <= ``thresholds.max_dcpa_m``, CPA ahead); 0 otherwise. The per-vessel penalty is the maximum
    over targets.

    :param n_vessels: number of vessels N
    :param thresholds: classification thresholds (``max_dcpa_m`` also decides whether a risk persists,
        ``overtaking_bearing_deg`` whether an overtaking ship is past)
    :param early_action_tcpa_s: give-way action after TCPA falls below this is late [s] (600 = 10 min,
        project choice)
    :param give_way_failed_tcpa_s: no give-way action by this TCPA = failed to act; the stand-on ship may then
        act (Rule 17(a)(ii)) [s] (300 = 5 min, project choice); <= ``early_action_tcpa_s``
    :param reaction_time_s: time granted after an encounter begins late (TCPA_start close to the deadlines)
        [s] (60, project choice)
    :param min_course_change_deg: course change readily apparent to the other ship [deg] (30, a literature
        convention, UNCONFIRMED as a rule; Cockcroft & Lameijer: under 10° is unlikely to be apparent; reference
        ``maritime-2.md`` §1.1)
    :param min_speed_reduction_fraction: speed reduction readily apparent, fraction of the reference speed
        (0.5, project choice)
    :param port_turn_tolerance_deg: deviation to port of the planned course tolerated before it counts as a
        port turn [deg] (10, project choice: path-following noise)
    :param stand_on_course_tolerance_deg: deviation from the planned course tolerated for a stand-on ship [deg]
        (10, project choice)
    :param stand_on_speed_tolerance_fraction: speed change tolerated for a stand-on ship, fraction of the
        reference speed (0.2, project choice)
    :param release_distance_m: an encounter is dropped beyond this range [m] (37040 = 20 NM, TUD_RL's sight)
    :param late_action_penalty: step penalty while give-way action is late, in [0, 1] (0.5, project choice)
    :param compiled: run the update in the compiled kernel (:func:`eadrl.envs.maritime.compiled.monitor_step`, needs
        numba; the same flags and penalties, the episode's TCPA and duration sums up to rounding)
    :ivar latched: (N, N) int, the :class:`Encounter` latched for own ship i and target j (NONE if none);
        read-only for callers
    """

    #: leading axes of the state arrays (scenes of :class:`StackedColregsMonitor`); none for one scene
    _scene_shape: tuple[int, ...] = ()

    def __init__(
        self,
        n_vessels: int,
        thresholds: ColregsThresholds = ColregsThresholds(),
        early_action_tcpa_s: float = 600.0,
        give_way_failed_tcpa_s: float = 300.0,
        reaction_time_s: float = 60.0,
        min_course_change_deg: float = 30.0,
        min_speed_reduction_fraction: float = 0.5,
        port_turn_tolerance_deg: float = 10.0,
        stand_on_course_tolerance_deg: float = 10.0,
        stand_on_speed_tolerance_fraction: float = 0.2,
        release_distance_m: float = 37040.0,
        late_action_penalty: float = 0.5,
        compiled: bool = False,
    ) -> None:
        if isinstance(n_vessels, bool) or not isinstance(n_vessels, int | np.integer) or n_vessels < 1:
            raise ValueError(f"ColregsMonitor: n_vessels must be an int >= 1, got {n_vessels!r}")
        if not _is_finite_positive(early_action_tcpa_s):
            raise ValueError(f"ColregsMonitor: early_action_tcpa_s must be finite and > 0, got {early_action_tcpa_s}")
        if not 0.0 <= give_way_failed_tcpa_s <= early_action_tcpa_s:
            raise ValueError(
                f"ColregsMonitor: expected 0 <= give_way_failed_tcpa_s <= early_action_tcpa_s, got {give_way_failed_tcpa_s} "
                f"and {early_action_tcpa_s}"
            )
        if not (math.isfinite(reaction_time_s) and reaction_time_s >= 0.0):
            raise ValueError(f"ColregsMonitor: reaction_time_s must be finite and >= 0, got {reaction_time_s}")
        if not 0.0 < min_course_change_deg < 180.0:
            raise ValueError(f"ColregsMonitor: min_course_change_deg must be in (0, 180), got {min_course_change_deg}")
        if not 0.0 < min_speed_reduction_fraction <= 1.0:
            raise ValueError(
                f"ColregsMonitor: min_speed_reduction_fraction must be in (0, 1], got {min_speed_reduction_fraction}"
            )
        for name, value in (
            ("port_turn_tolerance_deg", port_turn_tolerance_deg),
            ("stand_on_course_tolerance_deg", stand_on_course_tolerance_deg),
        ):
            if not 0.0 <= value < 180.0:
                raise ValueError(f"ColregsMonitor: {name} must be in [0, 180), got {value}")
        if not (math.isfinite(stand_on_speed_tolerance_fraction) and stand_on_speed_tolerance_fraction >= 0.0):
            raise ValueError(
                "ColregsMonitor: stand_on_speed_tolerance_fraction must be finite and >= 0, got "
                f"{stand_on_speed_tolerance_fraction}"
            )
        if not release_distance_m > 0.0:
            raise ValueError(f"ColregsMonitor: release_distance_m must be > 0, got {release_distance_m}")
        if not 0.0 <= late_action_penalty <= 1.0:
            raise ValueError(f"ColregsMonitor: late_action_penalty must be in [0, 1], got {late_action_penalty}")
        self.n_vessels = int(n_vessels)
        self.thresholds = thresholds
        self.early_action_tcpa_s = float(early_action_tcpa_s)
        self.give_way_failed_tcpa_s = float(give_way_failed_tcpa_s)
        self.reaction_time_s = float(reaction_time_s)
        self.min_course_change_rad = math.radians(min_course_change_deg)
        self.min_speed_reduction_fraction = float(min_speed_reduction_fraction)
        self.port_turn_tolerance_rad = math.radians(port_turn_tolerance_deg)
        self.stand_on_course_tolerance_rad = math.radians(stand_on_course_tolerance_deg)
        self.stand_on_speed_tolerance_fraction = float(stand_on_speed_tolerance_fraction)
        self.release_distance_m = float(release_distance_m)
        self._abaft_beam_rad = math.radians(thresholds.overtaking_bearing_deg)
        self.late_action_penalty = float(late_action_penalty)
        if compiled:
            require_numba("ColregsMonitor(compiled=True)")
        self.compiled = bool(compiled)
        self._kernel_settings = np.array(
            [
                self.release_distance_m, self._abaft_beam_rad, self.reaction_time_s, self.early_action_tcpa_s,
                self.give_way_failed_tcpa_s, self.min_course_change_rad, self.min_speed_reduction_fraction,
                self.port_turn_tolerance_rad, self.stand_on_course_tolerance_rad, self.stand_on_speed_tolerance_fraction,
                self.late_action_penalty, thresholds.max_dcpa_m,
            ]
        )  # fmt: skip
        vessels = (*self._scene_shape, self.n_vessels)
        self.reset(np.zeros(vessels), np.zeros(vessels))

    # ------------------------------------------------------------------ state

    def reset(self, heading_rad: ArrayLike, speed_m_s: ArrayLike) -> None:
        """Forget all encounters and counters; start from these headings and speeds.

        :param heading_rad: (N,) headings [rad] (whether the first update's heading turned back towards the plan)
        :param speed_m_s: (N,) speeds [m/s] (reference for encounters that start at the first update)
        """
        heading, speed = self._check_vectors(heading_rad=heading_rad, speed_m_s=speed_m_s)
        vessels = (*self._scene_shape, self.n_vessels)
        pairs = (*vessels, self.n_vessels)
        self.latched = np.zeros(pairs, dtype=np.int64)
        self._prev_heading_rad = heading.copy()
        self._prev_speed_m_s = speed.copy()
        self._prev_planned_course_rad: NDArray[np.float64] | None = None  # none before the first update
        self._prev_time_s: float | NDArray[np.float64] = -math.inf
        self._ref_speed_m_s = np.zeros(pairs)
        self._early_deadline_tcpa_s = np.zeros(pairs)
        self._failed_deadline_tcpa_s = np.zeros(pairs)
        self._start_time_s = np.zeros(pairs)
        self._nominal_cpa_time_s = np.zeros(pairs)
        self._action_tcpa_s = np.zeros(pairs)
        self._refresh_roles()
        # One array each (the compiled kernel's operands), named by views.
        self._flag_stack = np.zeros((len(_FLAG_NAMES), *pairs), dtype=bool)
        self._flags = dict(zip(_FLAG_NAMES, self._flag_stack, strict=True))
        self._finished_stack = np.zeros((len(_COUNT_NAMES), *vessels))
        self._finished = dict(zip(_COUNT_NAMES, self._finished_stack, strict=True))
        self._finished_action_tcpa_sum_s = np.zeros(vessels)
        self._finished_duration_sum_s = np.zeros(vessels)
        self._kernel_state: tuple[Any, ...] | None = None  # the compiled kernel's views of the arrays above

    def _check_vectors(self, **vectors: ArrayLike) -> list[NDArray[np.float64]]:
        """The named per-vessel arguments as float arrays, each checked to have shape (N,) (per scene)."""
        arrays = [np.asarray(value, dtype=np.float64) for value in vectors.values()]
        shape = (*self._scene_shape, self.n_vessels)
        for name, array in zip(vectors, arrays, strict=True):
            if array.shape != shape:
                raise ValueError(f"ColregsMonitor: expected {name} of shape {shape}, got {array.shape}")
        return arrays

    # ------------------------------------------------------------------ step

    def update(
        self,
        encounters: ArrayLike,
        risk: PairwiseRisk,
        heading_rad: ArrayLike,
        speed_m_s: ArrayLike,
        time_s: float,
        planned_course_rad: ArrayLike,
    ) -> NDArray[np.float64]:
        """Advance the latches by one step and score it.

        :param encounters: (N, N) :class:`Encounter` values of this step (:func:`classify_encounters`)
        :param risk: pairwise risk of this step (TCPA, DCPA, range, bearings, ship domains)
        :param heading_rad: (N,) headings now [rad]
        :param speed_m_s: (N,) speeds now [m/s]
        :param time_s: simulation time now [s], non-decreasing
        :param planned_course_rad: (N,) planned courses now: the direction of each vessel's path at its position
            [rad] (the reference of the next update's manoeuvre checks; this update uses the previous one's)
        :return: (N,) step penalty per vessel in [0, 1] (0 = compliant)
        """
        heading, speed, planned = self._check_vectors(
            heading_rad=heading_rad, speed_m_s=speed_m_s, planned_course_rad=planned_course_rad
        )
        pairs = (*self._scene_shape, self.n_vessels, self.n_vessels)
        enc = np.asarray(encounters)
        if enc.shape != pairs:
            raise ValueError(f"ColregsMonitor.update: expected encounters of shape {pairs}, got {enc.shape}")
        _check_risk(risk, pairs)
        return self.update_of(enc, risk, heading, speed, time_s, planned)

    def update_of(
        self,
        enc: NDArray[np.int64],
        risk: PairwiseRisk,
        heading: NDArray[np.float64],
        speed: NDArray[np.float64],
        time_s: float,
        planned: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """:meth:`update` with arrays of the right shapes and dtypes, unchecked (the per-step call of the sea task)."""
        if not time_s >= self._prev_time_s:
            raise ValueError(f"ColregsMonitor.update: time_s must not decrease, got {time_s} after {self._prev_time_s}")
        return self._advance(enc, risk, heading, speed, time_s, planned)

    def _advance(
        self,
        enc: NDArray[np.int64],
        risk: PairwiseRisk,
        heading: NDArray[np.float64],
        speed: NDArray[np.float64],
        time_s: float | NDArray[np.float64],
        planned: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The step of :meth:`update_of` once the time has been checked (per scene with a leading scene axis)."""
        if self.compiled:
            return self._advance_compiled(enc, risk, heading, speed, time_s, planned)
        tcpa = risk.tcpa_s
        latched = self.latched

        # Fast paths: with nothing latched nothing is released. A pair released now does not start again in the
        # same step: new encounters start only where nothing was latched before the release.
        any_latched, inactive = self._any_latched, self._inactive
        if any_latched:
            opening = tcpa < _ZERO
            if self._any_overtaking:
                opening &= ~self._overtaking_pair | self._past_and_clear(risk)
            released = self._active & (opening | (risk.distance_m > self.release_distance_m))
            if released.any():
                self._accumulate(released, time_s)
                latched[released] = _NONE
                self._refresh_roles()
                any_latched = self._any_latched
        starting = (enc != _NONE) & inactive
        if starting.any():
            self._start(starting, enc, tcpa, time_s)
            any_latched = True

        reference = planned if self._prev_planned_course_rad is None else self._prev_planned_course_rad
        deviation = wrap_angle_rad(heading - reference)
        returning = np.abs(deviation) < np.abs(wrap_angle_rad(self._prev_heading_rad - reference))
        np.copyto(self._prev_heading_rad, heading)
        np.copyto(self._prev_speed_m_s, speed)
        self._prev_planned_course_rad = planned.copy()
        self._prev_time_s = time_s
        if not any_latched:
            return np.zeros(heading.shape)
        return self._score(risk, deviation, returning, speed, time_s).max(axis=-1)

    def _advance_compiled(
        self,
        enc: NDArray[np.int64],
        risk: PairwiseRisk,
        heading: NDArray[np.float64],
        speed: NDArray[np.float64],
        time_s: float | NDArray[np.float64],
        planned: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """:meth:`_advance` by the compiled kernel, the scenes (none or a leading axis) as (S, ...) views."""
        n = self.n_vessels
        first = self._prev_planned_course_rad is None
        if first:
            self._prev_planned_course_rad = np.zeros(heading.shape)
        if self._kernel_state is None:
            self._kernel_state = self._kernel_views()
        latched, pair_state, flags, vessel_state, finished = self._kernel_state
        vessels, pairs = (-1, n), (-1, n, n)
        penalty = np.empty(heading.shape)
        risk_fields = (risk.distance_m, risk.relative_bearing_rad, risk.dcpa_m, risk.tcpa_s, risk.domain_radius_m)
        changed = monitor_step(
            latched,
            pair_state,
            flags,
            vessel_state,
            finished,
            enc.reshape(pairs),
            tuple(field.reshape(pairs) for field in risk_fields),
            (heading.reshape(vessels), speed.reshape(vessels), planned.reshape(vessels)),
            time_s.reshape(-1) if isinstance(time_s, np.ndarray) else np.full(1, time_s),
            first,
            self._kernel_settings,
            _MONITOR_TABLES,
            penalty.reshape(vessels),
        )
        self._prev_time_s = time_s
        if changed:
            self._refresh_roles()
        return penalty

    def _kernel_views(self) -> tuple[Any, ...]:
        """The state arrays as the compiled kernel's (S, ...) views: latched, the per-pair times and speeds, the flags,
        the per-vessel state and the finished counters (valid until the next :meth:`reset`)."""
        n = self.n_vessels
        vessels, pairs = (-1, n), (-1, n, n)
        assert self._prev_planned_course_rad is not None  # allocated before the first compiled update
        pair_state = (
            self._ref_speed_m_s, self._early_deadline_tcpa_s, self._failed_deadline_tcpa_s, self._start_time_s,
            self._nominal_cpa_time_s, self._action_tcpa_s,
        )  # fmt: skip
        vessel_state = (
            self._prev_heading_rad, self._prev_speed_m_s, self._prev_planned_course_rad, self._finished_action_tcpa_sum_s,
            self._finished_duration_sum_s,
        )  # fmt: skip
        return (
            self.latched.reshape(pairs),
            tuple(array.reshape(pairs) for array in pair_state),
            self._flag_stack.reshape(len(_FLAG_NAMES), *pairs),
            tuple(array.reshape(vessels) for array in vessel_state),
            self._finished_stack.reshape(len(_COUNT_NAMES), *vessels),
        )

    @property
    def gives_way(self) -> NDArray[np.bool_]:
        """(N, N) pairs whose latched encounter gives the own ship (row) a give-way role; read-only for callers."""
        return self._gives_way

    @property
    def has_give_way_duty(self) -> NDArray[np.bool_]:
        """(N, 1) vessels with a give-way role latched towards any target; read-only for callers."""
        return self._has_give_way_duty

    def _past_and_clear(self, risk: PairwiseRisk) -> NDArray[np.bool_]:
        """(N, N) pairs whose overtaking ship is finally past and clear, given an opening range (class docstring)."""
        abaft = np.abs(risk.relative_bearing_rad) > self._abaft_beam_rad
        domain = risk.domain_radius_m
        return (abaft | abaft.swapaxes(-1, -2)) & (risk.distance_m > np.maximum(domain, domain.swapaxes(-1, -2)))

    def _refresh_roles(self) -> None:
        """Per-pair masks of the latched encounters (they change only when an encounter starts or ends)."""
        latched = self.latched
        self._active = latched != _NONE
        self._inactive = ~self._active
        self._any_latched = bool(self._active.any())
        self._gives_way: NDArray[np.bool_] = _GIVES_WAY[latched]
        self._stands_on: NDArray[np.bool_] = _STANDS_ON[latched]
        self._starboard_duty: NDArray[np.bool_] = _STARBOARD_DUTY[latched]  # head-on or crossing give-way
        self._crossing_stand_on: NDArray[np.bool_] = _IS_CROSSING_STAND_ON[latched]
        self._overtaking_pair: NDArray[np.bool_] = _IS_OVERTAKING_PAIR[latched]
        self._any_overtaking = bool(self._overtaking_pair.any())
        self._has_give_way_duty: NDArray[np.bool_] = self._gives_way.any(axis=-1, keepdims=True)  # type: ignore[assignment]

    def _start(
        self,
        starting: NDArray[np.bool_],
        enc: NDArray[np.integer],
        tcpa: NDArray[np.float64],
        time_s: float | NDArray[np.float64],
    ) -> None:
        self.latched[starting] = enc[starting]
        ref_speed = np.broadcast_to(self._prev_speed_m_s[..., None], starting.shape)
        self._ref_speed_m_s[starting] = ref_speed[starting]
        grace_tcpa = np.maximum(tcpa[starting] - self.reaction_time_s, 0.0)
        self._early_deadline_tcpa_s[starting] = np.minimum(self.early_action_tcpa_s, grace_tcpa)
        self._failed_deadline_tcpa_s[starting] = np.minimum(self.give_way_failed_tcpa_s, grace_tcpa)
        start_time = np.broadcast_to(time_s, starting.shape)[starting]
        self._start_time_s[starting] = start_time
        self._nominal_cpa_time_s[starting] = start_time + tcpa[starting]
        self._action_tcpa_s[starting] = 0.0
        for flag in self._flags.values():
            flag[starting] = False
        self._refresh_roles()

    def _score(
        self,
        risk: PairwiseRisk,
        deviation: NDArray[np.float64],
        returning: NDArray[np.bool_],
        speed: NDArray[np.float64],
        time_s: float | NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Update the flags of the latched pairs and return the (N, N) step penalty.

        :param deviation: (N,) heading minus planned course, wrapped [rad] (> 0: to starboard)
        :param returning: (N,) the deviation shrank since the previous update (turning back towards the plan)
        """
        flags = self._flags
        give_way, starboard_duty = self._gives_way, self._starboard_duty
        # Deadlines run on the encounter's clock (TCPA at the start minus the time since), so that a manoeuvre's
        # own effect on TCPA does not move them.
        tcpa = self._nominal_cpa_time_s - time_s
        holding = ~returning
        size = np.abs(deviation)
        to_port = (holding & (deviation <= -self.port_turn_tolerance_rad))[..., None]
        turned_starboard = (holding & (deviation >= self.min_course_change_rad))[..., None]
        turned = np.where(starboard_duty, turned_starboard, (holding & (size >= self.min_course_change_rad))[..., None])
        off_course = (holding & (size > self.stand_on_course_tolerance_rad))[..., None]
        speed_now = speed[..., None]
        slowed = speed_now <= (1.0 - self.min_speed_reduction_fraction) * self._ref_speed_m_s
        acting = give_way & (turned | slowed)
        acted = flags["acted"]
        first_action = acting & ~acted
        np.copyto(self._action_tcpa_s, tcpa, where=first_action)
        flags["acted_early"] |= first_action & (tcpa >= self._early_deadline_tcpa_s)
        acted |= acting
        at_risk = (risk.dcpa_m <= self.thresholds.max_dcpa_m) & (risk.tcpa_s >= _ZERO)  # an overtaking CPA may be past
        late_now = give_way & ~acted & at_risk & (tcpa < self._early_deadline_tcpa_s)
        failed_now = late_now & (tcpa < self._failed_deadline_tcpa_s)
        failed = flags["failed"]
        failed |= failed_now
        port_turn_now = starboard_duty & to_port  # head-on / crossing give-way are give-way roles
        flags["port_turn"] |= port_turn_now

        # Stand-on: the give-way ship of the same pair is the target (row j, column i).
        other_failed = failed.swapaxes(-1, -2)
        deviates = off_course | (
            np.abs(speed_now - self._ref_speed_m_s) > self.stand_on_speed_tolerance_fraction * self._ref_speed_m_s
        )
        stand_on_violation_now = self._stands_on & deviates & ~(other_failed | self._has_give_way_duty)
        flags["stand_on_violation"] |= stand_on_violation_now
        violation = failed_now | port_turn_now | stand_on_violation_now
        if failed.any():  # a stand-on port turn needs a give-way ship that has failed
            stand_on_port_turn_now = self._crossing_stand_on & other_failed & to_port & (risk.relative_bearing_rad < _ZERO)
            flags["stand_on_port_turn"] |= stand_on_port_turn_now
            violation |= stand_on_port_turn_now
        return np.where(violation, 1.0, late_now * self.late_action_penalty)

    # ------------------------------------------------------------------ metrics

    def _counts(self, mask: NDArray[np.bool_], decided: NDArray[np.bool_]) -> dict[str, NDArray[np.float64]]:
        """Per-vessel counts (:data:`_COUNT_NAMES`) over the pairs in ``mask``; ``decided``: known give-way outcome."""
        latched = self.latched
        flags = self._flags
        give_way = mask & _GIVES_WAY[latched]
        stand_on = mask & _STANDS_ON[latched]
        per_pair = {
            "n_encounters": mask,
            **{f"n_{e.name.lower()}": mask & (latched == int(e)) for e in Encounter if e != Encounter.NONE},
            "n_give_way": give_way,
            "n_give_way_compliant": give_way & flags["acted_early"] & ~flags["port_turn"],
            "n_give_way_late": give_way & flags["acted"] & ~flags["acted_early"],
            "n_give_way_failed_to_act": give_way & flags["failed"],
            "n_port_turns": give_way & flags["port_turn"],
            "n_stand_on": stand_on,
            "n_stand_on_violations": stand_on & flags["stand_on_violation"],
            "n_stand_on_port_turns": stand_on & flags["stand_on_port_turn"],
            "_give_way_decided": give_way & decided,
            "_give_way_acted": give_way & flags["acted"],
            "_stand_on_noncompliant": stand_on & (flags["stand_on_violation"] | flags["stand_on_port_turn"]),
        }
        return {name: per_pair[name].sum(axis=-1).astype(np.float64) for name in _COUNT_NAMES}

    def _action_tcpa_sum_s(self, mask: NDArray[np.bool_]) -> NDArray[np.float64]:
        """Per-vessel sum of tau at the first give-way action over the pairs in ``mask`` [s]."""
        acted = mask & self._flags["acted"] & _GIVES_WAY[self.latched]
        return np.where(acted, self._action_tcpa_s, 0.0).sum(axis=-1)

    def _accumulate(self, finished: NDArray[np.bool_], time_s: float | NDArray[np.float64]) -> None:
        """Add the encounters in ``finished`` (about to be released) to the episode counters."""
        for name, values in self._counts(finished, finished).items():
            self._finished[name] += values
        self._finished_action_tcpa_sum_s += self._action_tcpa_sum_s(finished)
        self._finished_duration_sum_s += np.where(finished, time_s - self._start_time_s, 0.0).sum(axis=-1)

    def summary(self, vessels: ArrayLike | None = None) -> dict[str, float]:
        """Episode metrics over finished and ongoing encounters, one entry per vessel perspective.

        A head-on encounter between two monitored ships counts twice (once per ship). Rates and means are NaN
        when there is nothing to rate.

        * ``n_encounters``, ``n_head_on``, ``n_crossing_give_way``, ``n_crossing_stand_on``, ``n_overtaking``,
          ``n_overtaken``: encounters by type;
        * ``n_give_way``: give-way encounters; ``n_give_way_compliant``: acted early, substantially and in the
          right sense, without a port turn; ``give_way_compliance_rate`` = compliant / decided (decided:
          finished, or ongoing with an action, a failure or a port turn); ``n_give_way_late``: acted after the
          early deadline; ``n_give_way_failed_to_act``; ``n_port_turns`` (head-on / crossing give-way);
          ``mean_action_tcpa_s``: mean tau (encounter-clock TCPA) at the first give-way action;
        * ``n_stand_on``; ``n_stand_on_violations`` (course/speed change before the give-way ship failed);
          ``n_stand_on_port_turns`` (Rule 17(c)); ``stand_on_compliance_rate``: share of stand-on encounters
          with neither;
        * ``mean_encounter_duration_s``: mean duration of the finished encounters.

        :param vessels: indices (or an (N,) bool mask) of the own ships to report; all by default
        :return: metric name -> value
        """
        all_rows = np.arange(self.n_vessels)
        rows = all_rows if vessels is None else all_rows[np.asarray(vessels)]
        counts, action_tcpa_sum_s, duration_sum_s = self._per_vessel_totals()
        return self._rated(
            {name: float(values[rows].sum()) for name, values in counts.items()},
            float(action_tcpa_sum_s[rows].sum()),
            float(self._finished["n_encounters"][rows].sum()),
            float(duration_sum_s[rows].sum()),
        )

    def summaries(self) -> list[dict[str, float]]:
        """:meth:`summary` of each vessel alone (``[summary([i]) for i in range(n_vessels)]``, in one pass)."""
        counts, action_tcpa_sum_s, duration_sum_s = self._per_vessel_totals()
        names, columns = list(counts), [values.tolist() for values in counts.values()]
        finished_encounters = self._finished["n_encounters"].tolist()
        return [
            self._rated(
                dict(zip(names, (column[i] for column in columns), strict=True)),
                action_tcpa,
                finished_encounters[i],
                duration,
            )
            for i, (action_tcpa, duration) in enumerate(zip(action_tcpa_sum_s.tolist(), duration_sum_s.tolist(), strict=True))
        ]

    def _per_vessel_totals(
        self,
    ) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.float64], NDArray[np.float64]]:
        """Per vessel: the counts (finished and ongoing encounters), the sum of tau at the first give-way actions [s]
        and the sum of the finished encounters' durations [s]."""
        flags = self._flags
        ongoing = self.latched != _NONE
        current = self._counts(ongoing, ongoing & (flags["acted"] | flags["failed"] | flags["port_turn"]))
        counts = {name: self._finished[name] + current[name] for name in _COUNT_NAMES}
        return counts, self._finished_action_tcpa_sum_s + self._action_tcpa_sum_s(ongoing), self._finished_duration_sum_s

    @staticmethod
    def _rated(
        total: dict[str, float], action_tcpa_sum_s: float, finished_encounters: float, duration_sum_s: float
    ) -> dict[str, float]:
        """The summary's entries from the counts of its vessels (``total``, consumed) and the sums [s]."""
        decided = total.pop("_give_way_decided")
        acted = total.pop("_give_way_acted")
        stand_on_noncompliant = total.pop("_stand_on_noncompliant")
        stand_on = total["n_stand_on"]
        return {
            **total,
            "give_way_compliance_rate": total["n_give_way_compliant"] / decided if decided else math.nan,
            "mean_action_tcpa_s": action_tcpa_sum_s / acted if acted else math.nan,
            "stand_on_compliance_rate": 1.0 - stand_on_noncompliant / stand_on if stand_on else math.nan,
            "mean_encounter_duration_s": duration_sum_s / finished_encounters if finished_encounters else math.nan,
        }


#: the per-pair and per-vessel state arrays of a monitor (its flags and finished counters aside)
_PAIR_STATE = (
    "latched", "_ref_speed_m_s", "_early_deadline_tcpa_s", "_failed_deadline_tcpa_s", "_start_time_s",
    "_nominal_cpa_time_s", "_action_tcpa_s",
)  # fmt: skip
_VESSEL_STATE = (
    "_prev_heading_rad", "_prev_speed_m_s", "_prev_planned_course_rad", "_finished_action_tcpa_sum_s",
    "_finished_duration_sum_s",
)  # fmt: skip


class StackedColregsMonitor(ColregsMonitor):
    """The monitors of many scenes in stacked arrays, each scene latched and scored exactly as its own
    :class:`ColregsMonitor` would be.

    State arrays have a leading scene axis: (S, N, N) per pair, (S, N) per vessel; :meth:`update_of` takes (S, ...)
    operands and the scenes' times as an (S, 1, 1) array. A scene is loaded from a monitor that has had its first
    update (:meth:`load`) and stored back into it (:meth:`store`, e.g. for its :meth:`~ColregsMonitor.summary`).
    Vessels beyond a scene's count (padding) must never have an encounter (classify their pairs NONE).

    :param n_scenes: number of scenes S
    :param n_vessels: most vessels in a scene N
    :param settings: the :class:`ColregsMonitor` settings of every scene
    """

    def __init__(self, n_scenes: int, n_vessels: int, **settings: Any) -> None:
        self._scene_shape = (n_scenes,)
        super().__init__(n_vessels, **settings)

    def reset(self, heading_rad: ArrayLike, speed_m_s: ArrayLike) -> None:
        """Forget every scene's encounters and counters (as :meth:`ColregsMonitor.reset`, with (S, N) headings and
        speeds); load the scenes before the first update."""
        super().reset(heading_rad, speed_m_s)
        self._prev_planned_course_rad = np.zeros(self._prev_heading_rad.shape)
        self._prev_time_s = np.full((*self._scene_shape, 1, 1), -math.inf)

    def update_of(
        self,
        enc: NDArray[np.int64],
        risk: PairwiseRisk,
        heading: NDArray[np.float64],
        speed: NDArray[np.float64],
        time_s: float | NDArray[np.float64],
        planned: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """:meth:`ColregsMonitor.update_of` of every scene; ``time_s`` is the (S, 1, 1) array of the scenes' times."""
        time = np.array(time_s, dtype=np.float64)  # a copy: kept as the previous update's times
        if time.shape != self._prev_time_s.shape or not (time >= self._prev_time_s).all():  # type: ignore[union-attr]
            raise ValueError(
                f"StackedColregsMonitor.update: expected the scenes' times as an {np.shape(self._prev_time_s)} array, "
                f"none decreasing, got {time.ravel().tolist()} after {np.ravel(self._prev_time_s).tolist()}"
            )
        return self._advance(enc, risk, heading, speed, time, planned)

    def summary(self, vessels: ArrayLike | None = None) -> dict[str, float]:
        """Not per scene: :meth:`store` a scene into its own monitor and ask that one.

        :raises TypeError: always
        """
        raise TypeError("StackedColregsMonitor.summary: store the scene into its own ColregsMonitor and ask that one")

    def load(self, scene: int, monitor: ColregsMonitor) -> None:
        """Make scene ``scene`` carry on from ``monitor``'s encounters, flags and counters.

        :param scene: scene index
        :param monitor: a monitor of at most N vessels with the same settings, updated at least once
        :raises ValueError: on more vessels or a monitor never updated
        """
        n = monitor.n_vessels
        if n > self.n_vessels or monitor._scene_shape or monitor._prev_planned_course_rad is None:
            raise ValueError(
                f"StackedColregsMonitor.load: expected an updated monitor of at most {self.n_vessels} vessels, got one "
                f"of {n}{'' if monitor._prev_planned_course_rad is not None else ' never updated'}"
            )
        for mine, theirs in self._state_pairs(monitor):
            mine[scene] = 0
            mine[scene, :n, :n] = theirs
        for mine, theirs in self._state_vessels(monitor):
            mine[scene] = 0
            mine[scene, :n] = theirs
        self._prev_time_s[scene] = monitor._prev_time_s  # type: ignore[index]
        self._refresh_roles()

    def store(self, scene: int, monitor: ColregsMonitor) -> None:
        """Write scene ``scene``'s encounters, flags and counters into ``monitor`` (its vessels the scene's first ones).

        :param scene: scene index
        :param monitor: a monitor with the same settings (e.g. the one the scene was loaded from)
        """
        n = monitor.n_vessels
        for mine, theirs in self._state_pairs(monitor):
            theirs[...] = mine[scene, :n, :n]
        for mine, theirs in self._state_vessels(monitor):
            theirs[...] = mine[scene, :n]
        monitor._prev_time_s = float(self._prev_time_s[scene, 0, 0])  # type: ignore[index]
        monitor._refresh_roles()

    def _state_pairs(self, monitor: ColregsMonitor) -> list[tuple[NDArray[Any], NDArray[Any]]]:
        """(this stack's array, ``monitor``'s array) of every per-pair state."""
        pairs = [(getattr(self, name), getattr(monitor, name)) for name in _PAIR_STATE]
        return pairs + [(self._flags[name], monitor._flags[name]) for name in _FLAG_NAMES]

    def _state_vessels(self, monitor: ColregsMonitor) -> list[tuple[NDArray[Any], NDArray[Any]]]:
        """(this stack's array, ``monitor``'s array) of every per-vessel state."""
        vessels = [(getattr(self, name), getattr(monitor, name)) for name in _VESSEL_STATE]
        return vessels + [(self._finished[name], monitor._finished[name]) for name in _COUNT_NAMES]
