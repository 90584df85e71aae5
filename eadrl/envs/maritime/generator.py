"""Seeded generator of training and adverse encounters (:class:`EncounterGenerator`).

:class:`EncounterGenerator` draws training and adverse encounters. The construction follows TUD_RL's random
scenario generation (``MarWaltz/TUD_RL``, facts only, see the project reference §10): the ego (vessel 0)
starts near the origin on a random heading; every target gets an encounter type, a conflict time t_c and an
intersection angle from the range of that type, and its start is traced back from the point it would occupy
at t_c so that, on straight paths at constant speed, the two vessels meet at t_c with a small, drawn miss
distance (DCPA). The intersection-angle ranges lie inside the COLREGs thresholds of Xu et al. (2020, 2022) as
used by TUD_RL (project reference §8.3, "set A"), and every draw is checked against those thresholds from the
ego's point of view at the start (redrawn otherwise), so the kind is what a set-A classifier reports.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.maritime.compiled import require_numba, screen_targets
from eadrl.envs.maritime.geometry import bearing_rad, heading_vector, wrap_angle_rad
from eadrl.envs.maritime.scenario import Manoeuvre, Role, Scenario, VesselSpec

ENCOUNTER_KINDS: tuple[str, ...] = ("head_on", "crossing_starboard", "crossing_port", "overtaking", "multi")
ADVERSE_KINDS: tuple[str, ...] = ("ignores_colregs", "sudden_course_change", "slow_vessel_on_path")
#: Prefix of the scenario name of adverse encounters, e.g. ``"adverse/ignores_colregs"``.
ADVERSE_PREFIX = "adverse/"
_PAIR_KINDS: tuple[str, ...] = ENCOUNTER_KINDS[:4]
#: the kinds a target of a pair can have, in the order of the compiled screen's table (the slow vessel last)
_KERNEL_KINDS: tuple[str, ...] = (*_PAIR_KINDS, "overtaken", "slow_on_path")


def _check_range(name: str, value: tuple[float, float], low: float = -math.inf, high: float = math.inf) -> None:
    if len(value) != 2 or not all(math.isfinite(v) for v in value) or not (low <= value[0] <= value[1] <= high):
        raise ValueError(f"GeneratorConfig {name}: expected (min, max) with {low} <= min <= max <= {high}, got {value}")


@dataclass(frozen=True)
class GeneratorConfig:
    """Ranges of :class:`EncounterGenerator`; every ``(min, max)`` is sampled uniformly.

    Angles are degrees (``_deg``). An intersection angle is C_T = psi_target - psi_ego in [0, 360), except the
    overtaking range, given signed around 0. Speed ratios are target speed / ego speed.
    """

    #: ego cruise speed [m/s] (≈ 10.7–16.5 kn, a 76 m ship's service range)
    own_speed_range_m_s: tuple[float, float] = (5.5, 8.5)
    #: time until the ego reaches the conflict point [s] (6–10 min: time to act, short episodes)
    time_to_conflict_range_s: tuple[float, float] = (360.0, 600.0)
    #: ego start: uniform in a disc of this radius around the origin [m]
    start_jitter_m: float = 500.0
    #: path length beyond the conflict point (every vessel's destination) [m]
    path_beyond_conflict_range_m: tuple[float, float] = (1500.0, 3000.0)
    #: probability that the ego path has a third way-point, a bend after the conflict point
    bend_probability: float = 0.5
    #: magnitude of that bend (random side) [deg]
    bend_range_deg: tuple[float, float] = (15.0, 45.0)
    #: miss distance at the nominal conflict, random side; small so the risk is real [m]
    dcpa_offset_range_m: tuple[float, float] = (0.0, 150.0)
    #: C_T of head-on targets; set A: [175, 185]
    head_on_intersection_deg: tuple[float, float] = (177.0, 183.0)
    #: C_T of targets crossing from starboard (ego gives way); set A: [185, 292.5]
    crossing_starboard_intersection_deg: tuple[float, float] = (210.0, 280.0)
    #: C_T of targets crossing from port (ego stands on); set A: [67.5, 175]
    crossing_port_intersection_deg: tuple[float, float] = (80.0, 150.0)
    #: signed C_T of overtaken / overtaking targets; set A: [-67.5, 67.5]
    overtaking_intersection_deg: tuple[float, float] = (-15.0, 15.0)
    #: head-on target speed ratio (DNV trafficgen ``relativeSpeed`` head-on: 0.5–1.5)
    head_on_speed_ratio_range: tuple[float, float] = (0.5, 1.5)
    #: crossing target speed ratio (taken equal to the head-on range)
    crossing_speed_ratio_range: tuple[float, float] = (0.5, 1.5)
    #: speed ratio of a target the ego overtakes (DNV trafficgen overtaking give-way: 0.25–0.75)
    overtaking_speed_ratio_range: tuple[float, float] = (0.25, 0.75)
    #: speed ratio of a target that overtakes the ego (adverse ``ignores_colregs``)
    overtaken_speed_ratio_range: tuple[float, float] = (1.3, 1.7)
    #: number of vessels in total, ego included, of ``multi`` encounters (inclusive)
    multi_vessel_count_range: tuple[int, int] = (2, 5)
    #: probability that ``sample(kind=None)`` draws an adverse kind
    adverse_probability: float = 0.25
    #: ``ignores_colregs``: probability that the give-way target overtakes the ego (else it crosses from port)
    ignores_colregs_overtaking_probability: float = 0.3
    #: ``sudden_course_change``: miss distance before the turn (the target looks clear) [m]
    sudden_initial_dcpa_range_m: tuple[float, float] = (500.0, 1000.0)
    #: ``sudden_course_change``: how long before the nominal CPA the target turns [s]
    sudden_lead_time_range_s: tuple[float, float] = (60.0, 180.0)
    #: ``sudden_course_change``: accepted magnitude of the turn onto a collision course [deg]
    sudden_turn_limits_deg: tuple[float, float] = (10.0, 90.0)
    #: ``slow_vessel_on_path``: speed of the slow vessel [m/s]
    slow_vessel_speed_range_m_s: tuple[float, float] = (1.5, 2.5)
    #: smallest start distance between any two generated vessels [m]
    min_start_separation_m: float = 500.0
    #: ``multi``: smallest straight-line DCPA between two targets, within 2 x the longest conflict time [m]
    min_target_target_dcpa_m: float = 300.0
    #: duration = margin x the longest path traverse time at cruise speed
    duration_margin: float = 1.25
    #: margin inside the set-A thresholds that a draw must keep at the start [deg]
    classification_margin_deg: float = 2.0
    #: draws per ``sample`` call before giving up
    max_attempts: int = 200

    def __post_init__(self) -> None:
        for name in ("own_speed_range_m_s", "time_to_conflict_range_s", "path_beyond_conflict_range_m"):
            _check_range(name, getattr(self, name), low=1e-9)
        _check_range("bend_range_deg", self.bend_range_deg, 0.0, 90.0)
        _check_range("dcpa_offset_range_m", self.dcpa_offset_range_m, 0.0)
        _check_range("head_on_intersection_deg", self.head_on_intersection_deg, 175.0, 185.0)
        _check_range("crossing_starboard_intersection_deg", self.crossing_starboard_intersection_deg, 185.0, 292.5)
        _check_range("crossing_port_intersection_deg", self.crossing_port_intersection_deg, 67.5, 175.0)
        _check_range("overtaking_intersection_deg", self.overtaking_intersection_deg, -67.5, 67.5)
        for name in ("head_on_speed_ratio_range", "crossing_speed_ratio_range"):
            _check_range(name, getattr(self, name), low=1e-9)
        _check_range("overtaking_speed_ratio_range", self.overtaking_speed_ratio_range, 1e-9, 1.0)
        _check_range("overtaken_speed_ratio_range", self.overtaken_speed_ratio_range, 1.0)
        count = self.multi_vessel_count_range
        if len(count) != 2 or not all(isinstance(c, int) for c in count) or not 2 <= count[0] <= count[1]:
            raise ValueError(f"GeneratorConfig multi_vessel_count_range: expected integers 2 <= min <= max, got {count}")
        for name in ("adverse_probability", "ignores_colregs_overtaking_probability", "bend_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"GeneratorConfig {name}: expected a probability in [0, 1], got {getattr(self, name)}")
        _check_range("sudden_initial_dcpa_range_m", self.sudden_initial_dcpa_range_m, 0.0)
        _check_range("sudden_lead_time_range_s", self.sudden_lead_time_range_s, 1e-9)
        if self.sudden_lead_time_range_s[1] >= self.time_to_conflict_range_s[0]:
            raise ValueError(
                "GeneratorConfig sudden_lead_time_range_s: the turn must come after the start, so its max "
                f"({self.sudden_lead_time_range_s[1]} s) must be below time_to_conflict_range_s min "
                f"({self.time_to_conflict_range_s[0]} s)"
            )
        _check_range("sudden_turn_limits_deg", self.sudden_turn_limits_deg, 0.0, 180.0)
        _check_range("slow_vessel_speed_range_m_s", self.slow_vessel_speed_range_m_s, 1e-9)
        if self.slow_vessel_speed_range_m_s[1] >= self.own_speed_range_m_s[0]:
            raise ValueError("GeneratorConfig slow_vessel_speed_range_m_s: must stay below own_speed_range_m_s")
        for name in ("start_jitter_m", "min_start_separation_m", "min_target_target_dcpa_m", "classification_margin_deg"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"GeneratorConfig {name}: expected a finite value >= 0, got {value}")
        if not (math.isfinite(self.duration_margin) and self.duration_margin >= 1.0):
            raise ValueError(f"GeneratorConfig duration_margin: expected a finite value >= 1, got {self.duration_margin}")
        if not (isinstance(self.max_attempts, int) and self.max_attempts >= 1):
            raise ValueError(f"GeneratorConfig max_attempts: expected an integer >= 1, got {self.max_attempts}")


def _within_deg(angle_deg: float, low_deg: float, high_deg: float, margin_deg: float) -> bool:
    """Whether an angle lies in the (possibly wrapping) interval [low, high] shrunk by ``margin`` on each side."""
    offset = (angle_deg - low_deg) % 360.0
    width = (high_deg - low_deg) % 360.0
    return margin_deg <= offset <= width - margin_deg


def _set_a_matches(
    kind: str,
    own: tuple[NDArray[np.float64], float, float],
    target: tuple[NDArray[np.float64], float, float],
    margin_deg: float,
) -> bool:
    """Whether the set-A situation (project reference §8.3) of ``target`` seen from ``own`` is ``kind``.

    :param kind: ``"head_on"``, ``"crossing_starboard"``, ``"crossing_port"`` or ``"overtaking"`` (own overtakes)
    :param own: (position [m], course [rad], speed [m/s]) of the own ship
    :param target: the same for the target ship
    :param margin_deg: how far inside every threshold the angles must be [deg]
    """
    (own_pos, own_course, own_speed), (tgt_pos, tgt_course, tgt_speed) = own, target
    beta = math.degrees(float(bearing_rad(own_pos, tgt_pos)) - own_course) % 360.0
    alpha = math.degrees(float(bearing_rad(tgt_pos, own_pos)) - tgt_course) % 360.0
    c_t = math.degrees(tgt_course - own_course) % 360.0
    if kind == "head_on":
        return _within_deg(beta, 355.0, 5.0, margin_deg) and _within_deg(c_t, 175.0, 185.0, margin_deg)
    if kind == "crossing_starboard":
        return _within_deg(beta, 5.0, 112.5, margin_deg) and _within_deg(c_t, 185.0, 292.5, margin_deg)
    if kind == "crossing_port":
        return _within_deg(beta, 247.5, 355.0, margin_deg) and _within_deg(c_t, 67.5, 175.0, margin_deg)
    if kind == "overtaking":
        return (
            _within_deg(alpha, 112.5, 247.5, margin_deg)
            and _within_deg(c_t, 292.5, 67.5, margin_deg)
            and own_speed * math.cos(tgt_course - own_course) > tgt_speed
        )
    raise ValueError(f"unknown set-A situation {kind!r}")


def _cpa(rel_position_m: NDArray[np.float64], rel_velocity_m_s: NDArray[np.float64]) -> tuple[float, float]:
    """(TCPA [s], DCPA [m]) of a straight-line relative motion; TCPA = 0 for zero relative velocity."""
    speed_sq = float(rel_velocity_m_s @ rel_velocity_m_s)
    tcpa = 0.0 if speed_sq == 0.0 else -float(rel_position_m @ rel_velocity_m_s) / speed_sq
    return tcpa, float(np.hypot(*(rel_position_m + tcpa * rel_velocity_m_s)))


#: margin [m, s] by which :meth:`EncounterGenerator._surely_incompatible` must clear a threshold
_SCREEN_TOLERANCE = 1e-3


class _Rejected(Exception):
    """A draw that violates a geometric requirement; the generator draws again."""


@dataclass
class _Track:
    """A straight-line motion during generation."""

    name: str
    start_m: NDArray[np.float64]
    course_rad: float
    speed_m_s: float
    #: (K, 2) path [m], set once the path is built
    waypoints_m: NDArray[np.float64] | None = None
    colregs_compliant: bool = True
    manoeuvres: tuple[Manoeuvre, ...] = ()
    label: str = ""

    @functools.cached_property
    def velocity_m_s(self) -> NDArray[np.float64]:
        """North/east velocity [m/s] (course and speed never change once drawn)."""
        return self.speed_m_s * heading_vector(self.course_rad)

    @functools.cached_property
    def kinematics(self) -> tuple[float, float, float, float]:
        """(start north [m], start east [m], velocity north [m/s], velocity east [m/s]) as plain floats."""
        return (*self.start_m.tolist(), *self.velocity_m_s.tolist())

    def position_m(self, time_s: float) -> NDArray[np.float64]:
        return self.start_m + self.velocity_m_s * time_s

    @property
    def path_length_m(self) -> float:
        assert self.waypoints_m is not None
        return float(np.hypot(*np.diff(self.waypoints_m, axis=0).T).sum())

    def spec(self, role: Role) -> VesselSpec:
        assert self.waypoints_m is not None
        return VesselSpec(
            name=self.name,
            waypoints_m=self.waypoints_m,
            speed_m_s=self.speed_m_s,
            role=role,
            colregs_compliant=self.colregs_compliant,
            manoeuvres=self.manoeuvres,
        )


class EncounterGenerator:
    """Seeded generator of training and adverse encounters around an ego ship (vessel 0, controlled).

    Every generated scenario has the ego as vessel 0 (``"ego"``, controlled) and scripted targets
    ``"target_1"``, ``"target_2"``, ...; use :meth:`Scenario.with_roles` for the multi-vessel env. Paths are
    straight (the ego's may bend once after the conflict) and run beyond the conflict point; the scenario
    ``name`` is the kind, prefixed with ``"adverse/"`` for adverse kinds.

    :param config: ranges; None = defaults
    :param compiled: draw and screen the targets' candidates in a compiled kernel (needs numba): the same draws
        and scenarios, faster
    :raises ValueError: a bad config, or ``compiled`` without numba
    """

    def __init__(self, config: GeneratorConfig | None = None, compiled: bool = False) -> None:
        self.config = cfg = GeneratorConfig() if config is None else config
        if not isinstance(cfg, GeneratorConfig):
            raise ValueError(f"config: expected a GeneratorConfig or None, got {type(cfg).__name__}")
        #: (intersection angle range [deg], speed ratio range) of every pair kind but the slow vessel
        self._ranges = {
            "head_on": (cfg.head_on_intersection_deg, cfg.head_on_speed_ratio_range),
            "crossing_starboard": (cfg.crossing_starboard_intersection_deg, cfg.crossing_speed_ratio_range),
            "crossing_port": (cfg.crossing_port_intersection_deg, cfg.crossing_speed_ratio_range),
            "overtaking": (cfg.overtaking_intersection_deg, cfg.overtaking_speed_ratio_range),
            "overtaken": (cfg.overtaking_intersection_deg, cfg.overtaken_speed_ratio_range),
        }
        if compiled:
            require_numba("EncounterGenerator(compiled=True)")
        #: whether the targets' draws and screen run in the compiled kernel (:func:`screen_targets`)
        self.compiled = compiled
        table = np.array([(*self._ranges[kind][0], *self._ranges[kind][1]) for kind in _KERNEL_KINDS[:-1]])
        slow_row = (*cfg.slow_vessel_speed_range_m_s, math.nan, math.nan)
        limits = np.array(
            (*cfg.time_to_conflict_range_s, *cfg.dcpa_offset_range_m, cfg.min_start_separation_m,
             cfg.min_target_target_dcpa_m, _SCREEN_TOLERANCE, 2.0 * cfg.time_to_conflict_range_s[1])
        )  # fmt: skip
        self._screen_operands = (len(_PAIR_KINDS), len(_KERNEL_KINDS) - 1, np.vstack((table, slow_row)), limits)

    @staticmethod
    def valid_kinds() -> tuple[str, ...]:
        """Every accepted ``kind``: the encounter kinds and the adverse kinds (bare or ``"adverse/"``-prefixed)."""
        return ENCOUNTER_KINDS + ADVERSE_KINDS + tuple(ADVERSE_PREFIX + kind for kind in ADVERSE_KINDS)

    def sample(
        self,
        rng: np.random.Generator,
        kind: str | None = None,
        n_vessels: int | None = None,
        kinds: Sequence[str] = ENCOUNTER_KINDS,
    ) -> Scenario:
        """Draw one scenario; the same generator state gives the same scenario.

        :param rng: random generator (the only source of randomness)
        :param kind: one of :data:`ENCOUNTER_KINDS` or :data:`ADVERSE_KINDS` (optionally ``"adverse/"``-prefixed);
            None = adverse with ``adverse_probability`` (uniform over the adverse kinds), else uniform over
            ``kinds``
        :param n_vessels: total number of vessels, ego included (>= 2), or None for the kind's own count (2, or
            ``multi_vessel_count_range`` for ``multi``). For a kind other than ``multi``, ``target_1`` has that
            kind and the other targets are drawn as in ``multi`` (for envs that need a fixed vessel count). With
            the default ranges up to about 10 vessels fit (all meet the ego within 6-10 min and keep 300 m
            from each other); beyond that widen ``time_to_conflict_range_s`` or lower ``min_target_target_dcpa_m``.
        :param kinds: the encounter kinds a ``kind=None`` draw picks from when it is not adverse
        :return: the scenario
        :raises ValueError: for an unknown kind or a bad ``n_vessels``
        :raises RuntimeError: if no valid draw is found in ``max_attempts`` tries (ranges that cannot be met)
        """
        if n_vessels is not None and (
            isinstance(n_vessels, bool) or not isinstance(n_vessels, (int, np.integer)) or n_vessels < 2
        ):
            raise ValueError(f"n_vessels: expected None or an integer >= 2 (ego + targets), got {n_vessels!r}")
        if kind is None:
            if rng.random() < self.config.adverse_probability:
                kind = str(rng.choice(ADVERSE_KINDS))
            else:
                kind = str(rng.choice(kinds))
        elif kind not in self.valid_kinds():
            raise ValueError(f"unknown encounter kind {kind!r}; valid kinds: {', '.join(self.valid_kinds())}")
        kind = kind.removeprefix(ADVERSE_PREFIX)
        for _ in range(self.config.max_attempts):
            try:
                return self._draw(rng, kind, None if n_vessels is None else int(n_vessels))
            except _Rejected:
                continue
        raise RuntimeError(
            f"no valid {kind!r} encounter in {self.config.max_attempts} draws; check the GeneratorConfig ranges"
        )

    def _draw(self, rng: np.random.Generator, kind: str, n_vessels: int | None) -> Scenario:
        cfg = self.config
        radius = cfg.start_jitter_m * math.sqrt(rng.random())
        ego = _Track(
            name="ego",
            start_m=radius * heading_vector(rng.uniform(-math.pi, math.pi)),
            course_rad=float(rng.uniform(-math.pi, math.pi)),
            speed_m_s=_uniform(rng, cfg.own_speed_range_m_s),
        )
        targets: list[_Track] = []
        conflict_times: list[float] = []
        slow: _Track | None = None
        # Kind of target_1, or None where every target draws a pair kind per attempt ('multi' and extra targets).
        first: str | None
        if kind == "multi":
            low, high = cfg.multi_vessel_count_range
            count = int(rng.integers(low, high + 1)) if n_vessels is None else n_vessels
            first = None
        else:
            count = 2 if n_vessels is None else n_vessels
            if kind in _PAIR_KINDS:
                first = kind
            elif kind == "ignores_colregs":
                overtakes = rng.random() < cfg.ignores_colregs_overtaking_probability
                first = "overtaken" if overtakes else "crossing_port"
            elif kind == "sudden_course_change":
                first = str(rng.choice(("head_on", "crossing_starboard", "crossing_port")))
            else:
                first = "slow_on_path"
        for number in range(1, count):
            adverse = number == 1 and kind in ADVERSE_KINDS
            fixed = first if number == 1 else None
            pair_kind, time_s, target = self._next_target(rng, ego, fixed, kind if adverse else None, targets)
            target.name = f"target_{number}"
            targets.append(target)
            conflict_times.append(time_s)
            if pair_kind == "slow_on_path":
                slow = target

        ego.waypoints_m = self._ego_path(rng, ego, max(conflict_times))
        for target, time_s in zip(targets, conflict_times, strict=True):
            beyond = _uniform(rng, cfg.path_beyond_conflict_range_m)
            target.waypoints_m = np.stack((target.start_m, target.position_m(time_s + beyond / target.speed_m_s)))
        # The slow vessel would need far longer than the ego to reach its destination: not timed.
        timed = [track for track in (ego, *targets) if track is not slow]
        duration = cfg.duration_margin * max(t.path_length_m / t.speed_m_s for t in timed)
        name = ADVERSE_PREFIX + kind if kind in ADVERSE_KINDS else kind
        description = "; ".join(f"{target.name}: {target.label}" for target in targets)
        return Scenario(
            name=name,
            vessels=(ego.spec("controlled"), *(target.spec("scripted") for target in targets)),
            duration_s=duration,
            description=description,
        )

    def _next_target(
        self,
        rng: np.random.Generator,
        ego: _Track,
        fixed_kind: str | None,
        adverse_kind: str | None,
        placed: list[_Track],
    ) -> tuple[str, float, _Track]:
        """(pair kind, conflict time [s], target) of the next target, from up to ``max_attempts`` candidates: each of
        kind ``fixed_kind`` (None: drawn from the pair kinds), the first that :meth:`_draw_target` accepts.

        :raises _Rejected: if none is accepted
        """
        attempts = self.config.max_attempts
        if self.compiled and adverse_kind != "sudden_course_change":  # the same candidates, screened in the kernel
            tracks = np.array([track.kinematics for track in (ego, *placed)])
            draws = np.empty(5)
            fixed = -1 if fixed_kind is None else _KERNEL_KINDS.index(fixed_kind)
            while attempts > 0:
                used, index = screen_targets(
                    rng, attempts, fixed, self._screen_operands, (ego.course_rad, ego.speed_m_s), tracks, draws
                )
                attempts -= used
                if index < 0:
                    break
                pair_kind = _KERNEL_KINDS[index]
                time_s, placement = self._placement(ego, pair_kind, False, draws[: _draw_count(pair_kind)].tolist())
                try:
                    return pair_kind, time_s, self._build_target(rng, ego, pair_kind, adverse_kind, placed, time_s, placement)
                except _Rejected:
                    continue
            raise _Rejected
        for _ in range(attempts):
            pair_kind = fixed_kind if fixed_kind is not None else _choice(rng, _PAIR_KINDS)
            try:
                return pair_kind, *self._draw_target(rng, ego, pair_kind, adverse_kind, placed)
            except _Rejected:
                continue
        raise _Rejected

    def _draw_target(
        self, rng: np.random.Generator, ego: _Track, pair_kind: str, adverse_kind: str | None, placed: list[_Track]
    ) -> tuple[float, _Track]:
        """(conflict time [s], target) of one target compatible with the ego and the ``placed`` targets;
        ``adverse_kind`` makes it the adverse vessel.

        Most draws fail the compatibility check, so a screen on plain floats rejects most of them before the target is
        built (:meth:`_surely_incompatible`).
        """
        sudden = adverse_kind == "sudden_course_change"
        draws = rng.random(_draw_count(pair_kind)).tolist()
        time_s, placement = self._placement(ego, pair_kind, sudden, draws)
        if not sudden and self._surely_incompatible(ego, placed, time_s, *placement):
            raise _Rejected
        return time_s, self._build_target(rng, ego, pair_kind, adverse_kind, placed, time_s, placement)

    def _build_target(
        self,
        rng: np.random.Generator,
        ego: _Track,
        pair_kind: str,
        adverse_kind: str | None,
        placed: list[_Track],
        time_s: float,
        placement: tuple[float, float, float],
    ) -> _Track:
        """The target of a candidate that passed the screen, checked exactly; ``adverse_kind`` makes it the adverse
        vessel.

        The compatibility check comes before the set-A classification of a target that is not turning suddenly
        (neither check draws: the draws and the outcome are those of the other order).

        :raises _Rejected: the exact checks fail
        """
        sudden = adverse_kind == "sudden_course_change"
        target = self._place_target(ego, pair_kind, time_s, *placement)
        if not sudden:
            self._check_compatible(target, ego, placed)
            self._check_classified(ego, target, pair_kind)
        if adverse_kind == "ignores_colregs":
            target.colregs_compliant = False
            target.label += ", ignores COLREGs"
        elif sudden:
            turn = self._sudden_turn(rng, ego, target, time_s)
            target.manoeuvres = (turn,)
            target.colregs_compliant = False
            target.label += f", turns {math.degrees(turn.heading_change_rad):+.0f} deg at t={turn.time_s:.0f} s"
            self._check_compatible(target, ego, placed)
        return target

    def _placement(
        self, ego: _Track, pair_kind: str, sudden: bool, draws: list[float]
    ) -> tuple[float, tuple[float, float, float]]:
        """A candidate target from its standard uniform draws (conflict time, intersection angle or the slow vessel's
        speed, speed ratio except for the slow vessel, miss distance, its side): (conflict time [s], (intersection
        angle [deg], speed [m/s], signed nominal miss distance [m]))."""
        cfg = self.config
        time_s = _scaled(cfg.time_to_conflict_range_s, draws[0])
        if pair_kind == "slow_on_path":
            intersection_deg, speed = 0.0, _scaled(cfg.slow_vessel_speed_range_m_s, draws[1])
        else:
            angle_range, ratio_range = self._ranges[pair_kind]
            intersection_deg = _scaled(angle_range, draws[1])
            speed = ego.speed_m_s * _scaled(ratio_range, draws[2])
        miss_range = cfg.sudden_initial_dcpa_range_m if sudden else cfg.dcpa_offset_range_m
        miss_m = _scaled(miss_range, draws[-2]) * (1.0 if draws[-1] < 0.5 else -1.0)
        return time_s, (intersection_deg, speed, miss_m)

    def _surely_incompatible(
        self, ego: _Track, placed: list[_Track], time_s: float, intersection_deg: float, speed: float, miss_m: float
    ) -> bool:
        """Whether :meth:`_check_compatible` surely rejects the target of these draws (:meth:`_place_target`'s
        geometry on plain floats, about ten times cheaper than building it).

        Its rounding differs from the exact one by far less than ``_SCREEN_TOLERANCE``; a target that close to a
        threshold is never screened out, so the exact check decides it and the outcome is the exact one.
        """
        cfg = self.config
        course = ego.course_rad + math.radians(intersection_deg)
        north, east = speed * math.cos(course), speed * math.sin(course)
        start_north, start_east, ego_north, ego_east = ego.kinematics
        rel_north, rel_east = north - ego_north, east - ego_east
        rel_speed = math.hypot(rel_north, rel_east)
        if rel_speed == 0.0:
            return False
        offset = miss_m / rel_speed
        start_north += (ego_north - north) * time_s - offset * rel_east
        start_east += (ego_east - east) * time_s + offset * rel_north
        tolerance, horizon_s = _SCREEN_TOLERANCE, 2.0 * cfg.time_to_conflict_range_s[1]
        for other in (ego, *placed):
            other_north, other_east, other_vn, other_ve = other.kinematics
            gap_north, gap_east = start_north - other_north, start_east - other_east
            if math.hypot(gap_north, gap_east) < cfg.min_start_separation_m - tolerance:
                return True
            if other is not ego:
                closing_north, closing_east = north - other_vn, east - other_ve
                speed_sq = closing_north * closing_north + closing_east * closing_east
                if speed_sq == 0.0:
                    continue
                tcpa = -(gap_north * closing_north + gap_east * closing_east) / speed_sq
                dcpa = math.hypot(gap_north + tcpa * closing_north, gap_east + tcpa * closing_east)
                if tolerance <= tcpa <= horizon_s - tolerance and dcpa < cfg.min_target_target_dcpa_m - tolerance:
                    return True
        return False

    def _place_target(
        self, ego: _Track, pair_kind: str, time_s: float, intersection_deg: float, speed: float, miss_m: float
    ) -> _Track:
        """Trace a target back from where it is at the conflict time ``time_s`` (unchecked; the draws of
        :meth:`_draw_placement`)."""
        course = float(wrap_angle_rad(ego.course_rad + math.radians(intersection_deg)))
        velocity = speed * heading_vector(course)
        relative = velocity - ego.velocity_m_s
        normal = np.array([-relative[1], relative[0]]) / float(np.hypot(*relative))
        at_conflict = ego.position_m(time_s) + miss_m * normal
        start_m = at_conflict - velocity * time_s
        target = _Track(name="", start_m=start_m, course_rad=course, speed_m_s=speed)
        target.velocity_m_s = velocity  # what the property gives (speed times the heading vector)
        target.label = (
            f"{pair_kind}, C_T={intersection_deg % 360.0:.1f} deg, {speed:.2f} m/s, "
            f"nominal CPA {abs(miss_m):.0f} m at t={time_s:.0f} s"
        )
        return target

    def _check_classified(self, ego: _Track, target: _Track, pair_kind: str) -> None:
        """Reject a target whose set-A situation with the ego at the start is not ``pair_kind``."""
        margin_deg = self.config.classification_margin_deg
        own = (ego.start_m, ego.course_rad, ego.speed_m_s)
        other = (target.start_m, target.course_rad, target.speed_m_s)
        if pair_kind == "overtaken":
            matches = _set_a_matches("overtaking", other, own, margin_deg)
        else:
            matches = _set_a_matches("overtaking" if pair_kind == "slow_on_path" else pair_kind, own, other, margin_deg)
        if not matches:
            raise _Rejected

    def _sudden_turn(self, rng: np.random.Generator, ego: _Track, target: _Track, conflict_time_s: float) -> Manoeuvre:
        """A turn, shortly before the nominal CPA, onto a collision course with the ego's straight-line motion."""
        cfg = self.config
        time_s = conflict_time_s - _uniform(rng, cfg.sudden_lead_time_range_s)
        to_ego = ego.position_m(time_s) - target.position_m(time_s)
        bearing = float(np.arctan2(to_ego[1], to_ego[0]))
        # Collision course: the target's velocity minus the ego's points at the ego, so the components of both
        # velocities across the line of sight are equal.
        across = float(ego.velocity_m_s @ np.array([-math.sin(bearing), math.cos(bearing)]))
        if abs(across) >= target.speed_m_s:
            raise _Rejected
        course = bearing + math.asin(across / target.speed_m_s)
        closing = target.speed_m_s * math.cos(course - bearing) - float(ego.velocity_m_s @ heading_vector(bearing))
        change = float(wrap_angle_rad(course - target.course_rad))
        low, high = (math.radians(limit) for limit in cfg.sudden_turn_limits_deg)
        if closing <= 0.0 or not low <= abs(change) <= high:
            raise _Rejected
        return Manoeuvre(time_s=time_s, heading_change_rad=change)

    def _ego_path(self, rng: np.random.Generator, ego: _Track, conflict_time_s: float) -> NDArray[np.float64]:
        cfg = self.config
        to_conflict = ego.speed_m_s * conflict_time_s
        beyond = _uniform(rng, cfg.path_beyond_conflict_range_m)
        if rng.random() >= cfg.bend_probability:
            return np.stack((ego.start_m, ego.start_m + (to_conflict + beyond) * heading_vector(ego.course_rad)))
        bend = math.radians(_uniform(rng, cfg.bend_range_deg)) * (1.0 if rng.random() < 0.5 else -1.0)
        corner = ego.start_m + (to_conflict + 0.5 * beyond) * heading_vector(ego.course_rad)
        return np.stack((ego.start_m, corner, corner + 0.5 * beyond * heading_vector(ego.course_rad + bend)))

    def _check_compatible(self, target: _Track, ego: _Track, targets: list[_Track]) -> None:
        """Reject a target that starts too close to a placed vessel or meets a placed target too closely.

        Target pairs are checked on straight lines within twice the longest conflict time.
        """
        cfg = self.config
        horizon_s = 2.0 * cfg.time_to_conflict_range_s[1]
        for other in (ego, *targets):
            if float(np.hypot(*(target.start_m - other.start_m))) < cfg.min_start_separation_m:
                raise _Rejected
            if other is not ego:
                tcpa, dcpa = _cpa(target.start_m - other.start_m, target.velocity_m_s - other.velocity_m_s)
                if 0.0 <= tcpa <= horizon_s and dcpa < cfg.min_target_target_dcpa_m:
                    raise _Rejected


def _draw_count(pair_kind: str) -> int:
    """Standard uniforms a candidate target of ``pair_kind`` draws (:meth:`EncounterGenerator._placement`)."""
    return 4 if pair_kind == "slow_on_path" else 5


def _scaled(bounds: tuple[float, float], draw: float) -> float:
    """A standard uniform ``draw`` scaled to ``bounds`` as ``rng.uniform`` scales it: low + (high - low) * draw."""
    low = bounds[0]
    return low + (bounds[1] - low) * draw


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    """``rng.uniform(*bounds)`` (the same draw and value) without its argument handling."""
    return _scaled(bounds, rng.random())


def _choice(rng: np.random.Generator, options: tuple[str, ...]) -> str:
    """``str(rng.choice(options))`` (the same draw: a bounded integer) without building an array of the options."""
    return options[int(rng.integers(0, len(options), dtype=np.int64))]
