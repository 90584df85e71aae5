"""Conflicts of the ego with every nearby car: encounter kind, time to collision and post-encroachment time.

Pure plane geometry on the cars' poses (no SUMO), cheap enough to run at every 0.1 s SUMO step for the ego and
the cars within ~50 m: :meth:`ConflictTracker.update` costs about 3 us per car (CPython 3.11, one core of a busy
2-core machine).

Conventions: body-centre ``x``, ``y`` [m] (SUMO reports the front-bumper centre; see
:func:`eadrl.envs.road.crash.centre_from_front`), heading [rad] counter-clockwise from east (SUMO's angle is
degrees clockwise from north: ``heading = radians(90 - angle)``), speed [m/s] along the heading, length and
width [m]. Every car is an oriented rectangle (its footprint).

**Encounter kind** from the heading difference ``dh`` in [0, 180] deg (FHWA SSAM, FHWA-HRT-08-051, types a conflict
by its angle: < 30 deg rear-end, > 85 deg crossing, lane change in between):

* ``dh < 30``: same direction -- ``lead`` when the other car's centre is ahead of the ego's (along the ego's
  heading), ``follow`` when behind;
* ``30 <= dh <= 150``: ``crossing`` (SSAM's lane-change band 30-85 deg is folded in: SSAM's 85 deg cut sits
  5 deg from the right-angle junction, and a merging car at 30-85 deg is on a crossing path too);
* ``dh > 150``: ``oncoming`` (the mirror of the 30 deg cut; SSAM has no such class).

The cuts lie 30 deg away from the usual configurations (0, 90, 180 deg). Against flicker while a heading hovers at
a cut (a Y-junction, a car mid-turn), :class:`ConflictTracker` classifies with a hysteresis of
:data:`HYSTERESIS_DEG`: a car keeps its previous kind until ``dh`` passes the cut by that much.

**TTC** (:func:`time_to_collision`) is the first time at which the two footprints touch when both cars keep their
velocity (Hayward's collision-course TTC), exactly: under pure translation two convex polygons overlap exactly
when their projections overlap on each of the four edge normals (separating-axis theorem), each projection overlap
is one time interval, and their intersection starts at the TTC. It is 0 for footprints that touch now and inf
when they do not meet within the horizon. For two cars in line it is the classic bumper-to-bumper gap / closing
speed; for any kind it is the same formula, so lead, follow, crossing and oncoming TTCs are comparable. The
straight-line extrapolation ignores the road's curvature: on a 200 m curve a car 30 m ahead lies 2.25 m off the
ego's heading line and reads as no conflict, so for car following on bends a lane-based TTC (SUMO's
``getLeader`` gap) remains the better measure.

The **gap** (:attr:`Encounter.gap_m`) is the largest separation of the two footprints' projections over the four
axes: the bumper-to-bumper gap for cars in line, the lateral clearance for cars abreast, a lower bound on the true
distance otherwise (corner to corner); <= 0 when the footprints overlap.

**PET** (post-encroachment time, :class:`ConflictTracker`): for a car on a crossing path, the conflict area is the
overlap of the two cars' straight paths -- strips as wide as each car along its heading -- centred on the conflict
point ``P``, the intersection of the two heading lines. ``P`` follows the current headings while both cars
approach and is frozen from the moment one car reaches the area (or is first seen inside or past it) until both
have left. A car occupies the area while ``P`` lies within ``a`` of its centre along its heading and ``b`` across
it, with ``a = L/2 + (W_other/2 + W/2 |cos dh|) / sin dh`` (half the area's extent along the car's path plus half
the car) and ``b = W`` (the car's half width plus half the area's width) -- exact for a car driving along its
strip. Entry and exit times are interpolated linearly between steps (back-extrapolated at constant speed when a car
is first seen inside or past the area). PET = entry time of the second car - exit time of the first, 0 when both
occupied the area at once. A car that turns after ``P`` is frozen is measured against the frozen ``P``: a turning
path is approximated by its tangent where the conflict began.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Final, NamedTuple

LEAD: Final = "lead"
FOLLOW: Final = "follow"
CROSSING: Final = "crossing"
ONCOMING: Final = "oncoming"
#: every encounter kind, in the order of the episode summary
KINDS: tuple[str, ...] = (LEAD, FOLLOW, CROSSING, ONCOMING)

#: largest heading difference of a same-direction (lead/follow) pair [deg] (FHWA SSAM rear-end < 30 deg)
SAME_DIRECTION_MAX_DEG: Final = 30.0
#: smallest heading difference of an oncoming pair [deg] (the mirror of the 30 deg cut)
ONCOMING_MIN_DEG: Final = 150.0
#: how far past a cut the heading difference must go before a tracked car changes kind [deg]
HYSTERESIS_DEG: Final = 5.0
#: default look-ahead of the TTC [s]: contact later than this reads as inf
HORIZON_S: Final = 10.0
#: default time an exit from a conflict area is kept for the PET [s]; longer PETs are not recorded
PET_WINDOW_S: Final = 10.0

_INF = math.inf
_EPS_SPEED = 1e-9  # [m/s] below this a rate reads as zero
_COS_SAME = math.cos(math.radians(SAME_DIRECTION_MAX_DEG))
_COS_SAME_STAY = math.cos(math.radians(SAME_DIRECTION_MAX_DEG + HYSTERESIS_DEG))
_COS_SAME_ENTER = math.cos(math.radians(SAME_DIRECTION_MAX_DEG - HYSTERESIS_DEG))
_COS_ONC = math.cos(math.radians(ONCOMING_MIN_DEG))
_COS_ONC_STAY = math.cos(math.radians(ONCOMING_MIN_DEG - HYSTERESIS_DEG))
_COS_ONC_ENTER = math.cos(math.radians(ONCOMING_MIN_DEG + HYSTERESIS_DEG))


class CarState(NamedTuple):
    """Pose, speed and size of one car.

    :param x_m: body-centre x (east) [m]
    :param y_m: body-centre y (north) [m]
    :param heading_rad: counter-clockwise from east [rad]
    :param speed_m_s: along the heading [m/s]
    :param length_m: footprint length [m]
    :param width_m: footprint width [m]
    """

    x_m: float
    y_m: float
    heading_rad: float
    speed_m_s: float
    length_m: float
    width_m: float


#: a car's state as a plain tuple in :class:`CarState`'s field order (a CarState is one): what the sensor builds for
#: every car at every SUMO step, several times faster than a NamedTuple
CarFields = tuple[float, float, float, float, float, float]


class Encounter(NamedTuple):
    """The ego's encounter with one car at one instant.

    :param kind: ``lead``, ``follow``, ``crossing`` or ``oncoming``
    :param ttc_s: time to collision at constant velocities [s], inf when none within the horizon
    :param gap_m: footprint separation (module docstring) [m], <= 0 when overlapping
    """

    kind: str
    ttc_s: float
    gap_m: float


class KindState(NamedTuple):
    """The worst encounter of one kind at one step (``""`` for no car of that kind).

    :param ttc_s: smallest TTC over the cars of the kind [s]
    :param ttc_vehicle: the car giving it (``""`` when every TTC is inf)
    :param gap_m: smallest footprint gap over the cars of the kind [m]
    :param nearest_vehicle: the car giving it
    """

    ttc_s: float = _INF
    ttc_vehicle: str = ""
    gap_m: float = _INF
    nearest_vehicle: str = ""


NO_KIND = KindState()
#: builds a NamedTuple from the tuple of its fields without the NamedTuple's Python-level ``__new__`` (per car and
#: step in :meth:`ConflictTracker.update`: about half the time)
_new = tuple.__new__


class ConflictSnapshot(NamedTuple):
    """What :meth:`ConflictTracker.update` found at one step (a named tuple: immutable, cheap to build every step).

    :param time_s: simulation time [s]
    :param kinds: the worst encounter per kind (every kind of :data:`KINDS` present)
    :param encounters: every car's encounter, by vehicle id
    :param pets: the post-encroachment times completed at this step [s], by vehicle id
    """

    time_s: float
    kinds: dict[str, KindState]
    encounters: dict[str, Encounter]
    pets: dict[str, float]

    @property
    def min_ttc_s(self) -> float:
        """Smallest TTC over all kinds [s] (inf when none)."""
        return min(k.ttc_s for k in self.kinds.values())

    @property
    def lead(self) -> KindState:
        return self.kinds[LEAD]

    @property
    def follow(self) -> KindState:
        return self.kinds[FOLLOW]

    @property
    def crossing(self) -> KindState:
        return self.kinds[CROSSING]

    @property
    def oncoming(self) -> KindState:
        return self.kinds[ONCOMING]


def _sweep(
    dx: float,
    dy: float,
    vx: float,
    vy: float,
    ca: float,
    sa: float,
    cb: float,
    sb: float,
    al: float,
    aw: float,
    bl: float,
    bw: float,
    horizon_s: float,
) -> tuple[float, float]:
    """(TTC [s], gap [m]) of rectangle B relative to rectangle A (half length/width ``al, aw, bl, bw`` [m]).

    ``dx, dy``: B's centre minus A's [m]; ``vx, vy``: B's velocity minus A's [m/s]; ``(ca, sa)``, ``(cb, sb)``: unit
    length axes. Swept separating-axis test: on each axis ``n`` the projections overlap while
    ``|p + t q| <= r`` (``p = d.n``, ``q = v.n``, ``r`` the sum of the projected half extents), one interval of
    ``t``; the TTC is where the intersection of the four intervals starts. The gap is ``max |p| - r``.
    """
    cos_ab = abs(ca * cb + sa * sb)
    sin_ab = abs(sa * cb - ca * sb)
    p1, r1 = dx * ca + dy * sa, al + bl * cos_ab + bw * sin_ab  # A's length axis
    p2, r2 = dy * ca - dx * sa, aw + bl * sin_ab + bw * cos_ab  # A's width axis
    p3, r3 = dx * cb + dy * sb, bl + al * cos_ab + aw * sin_ab  # B's length axis
    p4, r4 = dy * cb - dx * sb, bw + al * sin_ab + aw * cos_ab  # B's width axis
    gap = abs(p1) - r1
    s = abs(p2) - r2
    if s > gap:
        gap = s
    s = abs(p3) - r3
    if s > gap:
        gap = s
    s = abs(p4) - r4
    if s > gap:
        gap = s
    if gap <= 0.0:
        return 0.0, gap  # touching now
    # quick reject: the circumscribed circles stay apart over the horizon
    vv = vx * vx + vy * vy
    if vv < _EPS_SPEED:
        return _INF, gap
    t = -(dx * vx + dy * vy) / vv
    t = 0.0 if t < 0.0 else horizon_s if t > horizon_s else t
    cx, cy = dx + t * vx, dy + t * vy
    reach = math.sqrt(al * al + aw * aw) + math.sqrt(bl * bl + bw * bw)
    if cx * cx + cy * cy > reach * reach:
        return _INF, gap
    t_in, t_out = 0.0, horizon_s
    for p, q, r in (
        (p1, vx * ca + vy * sa, r1),
        (p2, vy * ca - vx * sa, r2),
        (p3, vx * cb + vy * sb, r3),
        (p4, vy * cb - vx * sb, r4),
    ):
        if -_EPS_SPEED < q < _EPS_SPEED:
            if abs(p) > r:
                return _INF, gap  # apart on this axis for ever
            continue
        if q < 0.0:
            r = -r
        t = (-r - p) / q  # the projections start to overlap
        if t > t_in:
            t_in = t
        t = (r - p) / q  # and stop
        if t < t_out:
            t_out = t
    return (t_in if t_in <= t_out else _INF), gap


#: (cosine of the same-direction cut, cosine of the oncoming cut) by the car's previous kind (None: the plain cuts);
#: a car keeps its kind until the heading difference passes the cut by :data:`HYSTERESIS_DEG`
_CUTS: dict[str | None, tuple[float, float]] = {
    None: (_COS_SAME, _COS_ONC),
    LEAD: (_COS_SAME_STAY, _COS_ONC),
    FOLLOW: (_COS_SAME_STAY, _COS_ONC),
    CROSSING: (_COS_SAME_ENTER, _COS_ONC_ENTER),
    ONCOMING: (_COS_SAME, _COS_ONC_STAY),
}


def _kind(cos_dh: float, ahead: bool, previous: str | None) -> str:
    """Encounter kind from the cosine of the heading difference, with hysteresis around the previous kind."""
    same, onc = _CUTS[previous]
    if cos_dh > same:
        return LEAD if ahead else FOLLOW
    return ONCOMING if cos_dh < onc else CROSSING


def encounter(ego: CarState, other: CarState, horizon_s: float = HORIZON_S, previous_kind: str | None = None) -> Encounter:
    """Kind, TTC and gap of the ego's encounter with one car (module docstring).

    :param horizon_s: look-ahead of the TTC [s]
    :param previous_kind: the kind at the previous step, for the hysteresis (None: the plain cuts)
    """
    ca, sa = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
    cb, sb = math.cos(other.heading_rad), math.sin(other.heading_rad)
    dx, dy = other.x_m - ego.x_m, other.y_m - ego.y_m
    vx = other.speed_m_s * cb - ego.speed_m_s * ca
    vy = other.speed_m_s * sb - ego.speed_m_s * sa
    al, aw, bl, bw = 0.5 * ego.length_m, 0.5 * ego.width_m, 0.5 * other.length_m, 0.5 * other.width_m
    ttc, gap = _sweep(dx, dy, vx, vy, ca, sa, cb, sb, al, aw, bl, bw, horizon_s)
    return Encounter(_kind(ca * cb + sa * sb, dx * ca + dy * sa >= 0.0, previous_kind), ttc, gap)


def encounter_kind(ego: CarState, other: CarState, previous_kind: str | None = None) -> str:
    """``lead``, ``follow``, ``crossing`` or ``oncoming`` from the heading difference (module docstring)."""
    ca, sa = math.cos(ego.heading_rad), math.sin(ego.heading_rad)
    cos_dh = math.cos(other.heading_rad - ego.heading_rad)
    return _kind(cos_dh, (other.x_m - ego.x_m) * ca + (other.y_m - ego.y_m) * sa >= 0.0, previous_kind)


def time_to_collision(ego: CarState, other: CarState, horizon_s: float = HORIZON_S) -> float:
    """First time the two footprints touch at constant velocities [s]; 0 if they touch now, inf if not within the horizon."""
    return encounter(ego, other, horizon_s).ttc_s


class _PetState:
    """One foe's conflict area and both cars' entry/exit times (inf: not yet; -inf entry: before first seen)."""

    __slots__ = ("a_e", "a_f", "b_e", "b_f", "done", "in_e", "in_f", "out_e", "out_f", "px", "py", "t_prev", "u_e", "u_f")

    def __init__(self) -> None:
        self.px: float | None = None  # conflict point [m]; None while not frozen
        self.py = 0.0
        self.t_prev = -_INF
        self.a_e = self.a_f = self.b_e = self.b_f = 0.0
        self.u_e = self.u_f = 0.0
        self.in_e = self.in_f = self.out_e = self.out_f = _INF
        self.done = False  # PET recorded for this conflict area


def _events(
    u0: float, u1: float, w1: float, a: float, b: float, t0: float, t1: float, t_in: float, t_out: float
) -> tuple[float, float]:
    """A car's (entry, exit) times after the step ``t0 -> t1`` [s] past a frozen conflict point.

    ``u0, u1``: the point ahead of the car's centre along its heading at ``t0, t1`` [m]; ``w1``: to its left at
    ``t1`` [m]; the car occupies the area while ``|u| <= a`` and ``|w| <= b``. Crossings of ``u = +-a`` are
    interpolated linearly; a lateral entry or exit is put at ``t1``.
    """
    lateral = -b <= w1 <= b
    inside = lateral and -a <= u1 <= a
    if t_in == _INF:
        if not (inside or (lateral and u0 > a and u1 < -a)):
            return t_in, t_out
        t_in = t0 + (t1 - t0) * (u0 - a) / (u0 - u1) if u0 > a else t1
    if t_out == _INF and not inside:
        t_out = t0 + (t1 - t0) * (u0 + a) / (u0 - u1) if u0 >= -a > u1 else t1
    return t_in, t_out


class ConflictTracker:
    """Per-episode conflicts of the ego: per-step TTC by kind and the PET of crossing paths (module docstring).

    Call :meth:`reset` at every episode start and :meth:`update` at every step.

    :param horizon_s: look-ahead of the TTC [s]
    :param pet_window_s: longest PET recorded [s]; a conflict area is also dropped this long after its first exit
    """

    def __init__(self, horizon_s: float = HORIZON_S, pet_window_s: float = PET_WINDOW_S) -> None:
        if horizon_s <= 0.0 or pet_window_s <= 0.0:
            raise ValueError(f"horizon_s and pet_window_s must be > 0, got {horizon_s}, {pet_window_s}")
        self.horizon_s = horizon_s
        self.pet_window_s = pet_window_s
        self.reset()

    def reset(self) -> None:
        """Forget everything (a new episode)."""
        self._encounters: dict[str, Encounter] = {}  # the previous step's, for the kind hysteresis
        self._pet: dict[str, _PetState] = {}
        self.min_ttc_s: dict[str, float] = dict.fromkeys(KINDS, _INF)
        self.min_gap_m: dict[str, float] = dict.fromkeys(KINDS, _INF)
        self.min_pet_s = _INF

    def update(self, time_s: float, ego: CarFields, others: Mapping[str, CarFields]) -> ConflictSnapshot:
        """Encounters with every car in ``others`` at ``time_s`` [s]; updates the episode minima.

        :param ego: the ego's :class:`CarState` (or its fields as a plain tuple)
        :param others: the cars to check (e.g. those within ~50 m), by vehicle id, as :class:`CarState` or plain tuples
            of its fields; the ego must not be among them
        """
        ex, ey, eh, ev, el, ew = ego
        ca, sa = math.cos(eh), math.sin(eh)
        evx, evy, al, aw = ev * ca, ev * sa, 0.5 * el, 0.5 * ew
        horizon, previous, pet_states = self.horizon_s, self._encounters, self._pet
        encounters: dict[str, Encounter] = {}
        pets: dict[str, float] = {}
        worst: dict[str, list[Any]] = {}  # kind -> running minima [TTC, its car, gap, its car] of this step
        for vid, (ox, oy, oh, ov, ol, ow) in others.items():
            cb, sb = math.cos(oh), math.sin(oh)
            dx, dy = ox - ex, oy - ey
            bl, bw = 0.5 * ol, 0.5 * ow
            ttc, gap = _sweep(dx, dy, ov * cb - evx, ov * sb - evy, ca, sa, cb, sb, al, aw, bl, bw, horizon)
            before = previous.get(vid)
            kind = _kind(ca * cb + sa * sb, dx * ca + dy * sa >= 0.0, None if before is None else before[0])
            encounters[vid] = _new(Encounter, (kind, ttc, gap))
            w = worst.get(kind)
            if w is None:
                w = worst[kind] = [_INF, "", _INF, ""]
            if ttc < w[0]:
                w[0], w[1] = ttc, vid
            if gap < w[2]:
                w[2], w[3] = gap, vid
            st = pet_states.get(vid)
            if st is None and kind == CROSSING:
                st = pet_states[vid] = _PetState()
            if st is not None:
                pet = self._pet_step(st, time_s, ex, ey, ca, sa, ev, al, aw, ox, oy, cb, sb, ov, bl, bw, kind == CROSSING)
                if pet is not None:
                    pets[vid] = pet
        self._encounters = encounters
        if pet_states:  # forget the cars not seen for a PET window (the others were updated just now)
            stale = time_s - self.pet_window_s
            for vid in [v for v, st in pet_states.items() if st.t_prev < stale]:
                del pet_states[vid]
        out: dict[str, KindState] = {}
        for k in KINDS:
            w = worst.get(k)
            if w is None or not w[3]:
                out[k] = NO_KIND
                continue
            out[k] = _new(KindState, w)
            ttc, _, gap, _ = w
            if ttc < self.min_ttc_s[k]:
                self.min_ttc_s[k] = ttc
            if gap < self.min_gap_m[k]:
                self.min_gap_m[k] = gap
        for pet in pets.values():
            self.min_pet_s = min(self.min_pet_s, pet)
        return _new(ConflictSnapshot, (time_s, out, encounters, pets))

    def _pet_step(
        self,
        st: _PetState,
        t: float,
        ex: float,
        ey: float,
        ca: float,
        sa: float,
        ev: float,
        al: float,
        aw: float,
        fx: float,
        fy: float,
        cb: float,
        sb: float,
        fv: float,
        bl: float,
        bw: float,
        crossing: bool,
    ) -> float | None:
        """Advance one foe's conflict area to time ``t``; the PET [s] when it completes now, else None."""
        if st.px is None:
            if not crossing:
                st.t_prev = t
                return None
            # conflict point P = ego centre + u_e * ego heading = foe centre + u_f * foe heading
            cross = ca * sb - sa * cb
            dx, dy = fx - ex, fy - ey
            u_e, u_f = (dx * sb - dy * cb) / cross, (dx * sa - dy * ca) / cross
            abs_cos, abs_sin = abs(ca * cb + sa * sb), abs(cross)
            a_e, a_f = al + (bw + aw * abs_cos) / abs_sin, bl + (aw + bw * abs_cos) / abs_sin
            st.t_prev = t
            reached_e, reached_f = u_e <= a_e, u_f <= a_f
            if not (reached_e or reached_f) or (u_e < -a_e and u_f < -a_f):
                return None  # both still approaching (P may move), or both gone
            in_e, out_e = _extrapolated(u_e, a_e, ev, t)
            in_f, out_f = _extrapolated(u_f, a_f, fv, t)
            if min(out_e, out_f) < t - self.pet_window_s:
                return None  # passed too long ago
            st.px, st.py = ex + u_e * ca, ey + u_e * sa
            st.a_e, st.a_f, st.b_e, st.b_f = a_e, a_f, 2.0 * aw, 2.0 * bw
            st.u_e, st.u_f = u_e, u_f
            st.in_e, st.out_e, st.in_f, st.out_f, st.done = in_e, out_e, in_f, out_f, False
        else:
            rx, ry = st.px - ex, st.py - ey
            u_e, w_e = rx * ca + ry * sa, ry * ca - rx * sa
            rx, ry = st.px - fx, st.py - fy
            u_f, w_f = rx * cb + ry * sb, ry * cb - rx * sb
            t0 = st.t_prev
            st.in_e, st.out_e = _events(st.u_e, u_e, w_e, st.a_e, st.b_e, t0, t, st.in_e, st.out_e)
            st.in_f, st.out_f = _events(st.u_f, u_f, w_f, st.a_f, st.b_f, t0, t, st.in_f, st.out_f)
            st.u_e, st.u_f, st.t_prev = u_e, u_f, t
        pet: float | None = None
        if not st.done and st.in_e <= t and st.in_f <= t:
            st.done = True
            if st.in_e <= st.in_f:
                pet = max(0.0, st.in_f - st.out_e)
            else:
                pet = max(0.0, st.in_e - st.out_f)
            if pet > self.pet_window_s:
                pet = None
        if (st.out_e <= t and st.out_f <= t) or (
            min(st.out_e, st.out_f) < t - self.pet_window_s and not (st.in_e <= t < st.out_e or st.in_f <= t < st.out_f)
        ):
            st.px = None  # conflict over: the next one starts afresh
        return pet

    def episode_summary(self, gaps: bool = False) -> dict[str, float]:
        """Episode minima: ``min_ttc_<kind>_s`` for each kind and ``min_pet_s`` [s], inf when none.

        :param gaps: also ``min_gap_<kind>_m`` [m]
        """
        summary = {f"min_ttc_{k}_s": self.min_ttc_s[k] for k in KINDS}
        summary["min_pet_s"] = self.min_pet_s
        if gaps:
            summary.update({f"min_gap_{k}_m": self.min_gap_m[k] for k in KINDS})
        return summary


def _extrapolated(u: float, a: float, speed_m_s: float, t: float) -> tuple[float, float]:
    """(entry, exit) times of a car first seen with the conflict point ``u`` ahead of its centre, at constant speed."""
    moving = speed_m_s > _EPS_SPEED
    if u > a:
        return _INF, _INF
    if u >= -a:
        return (t - (a - u) / speed_m_s if moving else t), _INF
    return -_INF, (t + (u + a) / speed_m_s if moving else -_INF)
