"""Classical sea baselines: LOS path following, pure pursuit, an artificial potential field and COLREGs rules.

Every controller acts at the guidance level of :class:`~eadrl.envs.maritime.task.MaritimeTask`, like the learned
policies: ``a[0]`` offsets the LOS course through the task's action map (:meth:`MaritimeTask.heading_offset_rad`,
positive = to starboard) and ``a[1]`` changes the cruise speed by ``a[1] * max_speed_change_m_s``. A controller that
wants a course chi_d sends the inverse map of ``wrap(chi_d - chi_LOS)`` (:meth:`MaritimeTask.heading_action`,
clipped), so it can steer at most
``max_heading_offset_deg`` away from the LOS course (the action range every policy has); the heading autopilot
takes chi_d as its heading reference (the drift angle of the 3-DOF model in calm water, a few degrees in turns, is
not compensated).

All controllers read the task's public state (``dynamics.state``, ``errors``, ``risk``, ``colregs.latched``,
``paths``, ``alive``), are vectorised over the controlled vessels and deterministic; rows of vessels that have
left the scene get a zero action. Land is not taken into account by any of them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.common.task import NavigationTask
from eadrl.envs.maritime.colregs import ROLE_TABLE, Encounter, Role
from eadrl.envs.maritime.geometry import bearing_rad, wrap_angle_rad
from eadrl.envs.maritime.task import MaritimeTask
from eadrl.evaluation.policy import Policy

# Floor of a distance or speed before dividing by it (only reached for coincident vessels or no relative motion).
_TINY = 1e-9


def _maritime_task(observations: NDArray[np.float32], task: NavigationTask) -> MaritimeTask:
    """``task`` as a :class:`MaritimeTask`, with ``observations`` checked to hold one row per controlled vessel."""
    if not isinstance(task, MaritimeTask):
        raise ValueError(f"task: expected a MaritimeTask (a sea env's .task), got {type(task).__name__}")
    shape = np.shape(observations)
    if len(shape) != 2 or shape[0] != len(task.controlled):
        raise ValueError(
            f"observations: expected shape (n_agents={len(task.controlled)}, obs_dim), one row per controlled vessel, "
            f"got {shape}"
        )
    return task


def _course_action(task: MaritimeTask, course_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a[0]`` that steers the controlled vessels on ``course_rad`` (n,): offset from the LOS course, clipped."""
    return task.heading_action(wrap_angle_rad(course_rad - task.errors.los_heading_rad[task.controlled]))


def _target_waypoints_m(task: MaritimeTask) -> NDArray[np.float64]:
    """(n, 2) way-point each controlled vessel is heading for: the end of its active segment [m]."""
    paths, segment = task.paths.paths, task.errors.segment_index
    return np.array([paths[v][segment[v] + 1] for v in task.controlled])


def _complex(vectors_m: NDArray[np.float64]) -> NDArray[np.complex128]:
    """(N,) north + i east of (N, 2) north/east vectors."""
    return vectors_m[:, 0] + 1j * vectors_m[:, 1]


def _others(task: MaritimeTask) -> NDArray[np.bool_]:
    """(n, N) mask of the vessels in the scene other than each controlled vessel."""
    return task.alive[None, :] & (np.arange(task.n_vessels)[None, :] != task.controlled[:, None])


def _check_finite(name: str, value: float, low: float, high: float = math.inf, *, closed_low: bool = False) -> float:
    """``value`` as a float if it is finite and in (low, high) ([low, high) with ``closed_low``), else a ValueError."""
    value = float(value)
    above = value >= low if closed_low else value > low
    if not (math.isfinite(value) and above and value < high):
        bracket = "[" if closed_low else "("
        raise ValueError(f"{name}: expected a finite value in {bracket}{low}, {high}), got {value}")
    return value


class LineOfSight(Policy):
    """LOS path following without collision avoidance: the zero action (Fossen 2021, p. 350; the env's LOS).

    The lower bound every avoidance method is compared with.
    """

    name = "los"
    reads_simulator = False  # the zero action, whatever the state

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        sea = _maritime_task(observations, task)
        return np.zeros((len(sea.controlled), 2))


class PurePursuit(Policy):
    """Pure-pursuit guidance to the current way-point, at cruise speed, without collision avoidance.

    Desired course chi_d = atan2(y_t - y, x_t - x), the bearing from the vessel to the way-point it is heading for
    (the end of its active LOS segment; after the last switch the final way-point), with no cross-track term
    (Breivik & Fossen 2008, "Guidance laws for planar motion control", IEEE CDC: v_d = -kappa p~ / |p~|). Unlike LOS
    it does not steer back onto the path: a displaced vessel heads straight for the way-point.
    """

    name = "pp"

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        sea = _maritime_task(observations, task)
        ctrl = sea.controlled
        course = bearing_rad(sea.dynamics.state[ctrl, 0:2], _target_waypoints_m(sea))
        actions = np.zeros((len(ctrl), 2))
        actions[:, 0] = np.where(sea.alive[ctrl], _course_action(sea, course), 0.0)
        return actions


class ArtificialPotentialField(Policy):
    """A modified artificial potential field for moving targets with a starboard (COLREGs) term, after Lyu & Yin (2019).

    Lyu & Yin (2019, "COLREGS-constrained real-time path planning for autonomous ships using modified artificial
    potential fields", J. Navigation 72(3), doi 10.1017/S0373463318000796), as restated in the project reference
    (``maritime-2.md`` §6.1, ``maritime.md`` §9.2). For own ship i and every other vessel j in the scene, with
    d = range, n_ot = unit vector from i to j, n_perp = n_ot turned 90° clockwise, v_r = v_i - v_j, theta = angle
    between n_ot and v_r, d_m = ``safety_distance_lengths`` L_i, rho_o = ``influence_range_lengths`` L_i and the
    collision-cone half-angle theta_m = asin(d_m / d):

    * normal region, d_m < d <= d_m + rho_o and theta < theta_m (on course to pass within d_m): repulsion of size
      m = eta A (E - 1), capped at ``max_repulsion``, with eta = ``gain_lengths`` L_i and the factors
      A = 1/(d - d_m) - 1/rho_o and E = exp(theta_m - theta) of Lyu & Yin's normal-region forces: zero at the edge of
      the influence range and of the collision cone, growing towards d_m and a dead-on course; targets that will
      pass clear exert no force;
    * emergency region, d <= d_m while the range closes: repulsion ``max_repulsion``;
    * direction of each repulsion: -n_ot + ``starboard_weight`` n_perp, i.e. away from the target and to the side that
      makes the target pass down the own ship's port side (Lyu & Yin's always-starboard component; it breaks the
      head-on symmetry in which plain repulsion cancels the attraction, the APF local minimum);
    * attraction: the unit vector to the current way-point (the one :class:`PurePursuit` steers for), gain 1.

    Desired course = direction of the total force (no obstacle: pure pursuit). Speed: the reference is reduced by
    ``min(1, max(0, |F_rep| - 1)) * max_speed_change_m_s``, i.e. once the repulsion outweighs the attraction, fully
    at twice.

    Simplifications of Lyu & Yin (whose force expressions the reference restates from ``MarWaltz/TUD_RL``'s ``apf``,
    unchecked against the paper), exactly: the size m above along one fixed direction replaces their three force
    components per region (away from the target, along n_perp and towards the goal, each with its own mix of A, E,
    theta and |v_r| terms): the component towards the goal is dropped and the other two keep a fixed ratio; no
    factors of the goal distance d_g (the attraction is a unit vector: the goals of the sea envs lie well past the
    conflicts, so the goal-non-reachable problem those factors address does not arise); no inner limit tau and a
    capped size instead of the emergency forces; no per-step limit on the course change (the env's autopilot and
    action range limit it); one distance d_m scaled by the own ship's length instead of R_OS + d_safe + R_TS in
    nautical miles; no static obstacles.

    Defaults (project choice, SUPPLY_VESSEL L = 82.45 m): d_m = 5 L ≈ 410 m (outside the Chun et al. 2021 domain,
    bow semi-axis 3.5 L); rho_o = 30 L ≈ 2.5 km (Lyu & Yin: 5 NM against d_m = 1.3 NM), so a head-on target closing
    at 14 m/s is felt about 200 s before the collision; eta = 20 L, which makes the repulsion of a dead-on target
    equal the attraction at d ≈ 12.6 L ≈ 1 km; starboard weight 1 (45° to starboard of straight away); cap 10.
    Not swept; on training seeds 0-39 of ``eadrl/SeaEncounter-v0`` they give success rate 1.0, collision rate 0 and
    mean return 73.8 (LOS: 0.875, 0.125, 82.1).

    :param safety_distance_lengths: d_m, distance the field keeps targets at, in own ship lengths, > 0
    :param influence_range_lengths: rho_o, reach of the field beyond d_m, in own ship lengths, > 0
    :param gain_lengths: eta, repulsion gain, in own ship lengths, > 0
    :param starboard_weight: weight of the starboard component n_perp relative to the component away, >= 0
    :param max_repulsion: size of the repulsion in the emergency region and cap elsewhere (attraction = 1), > 0
    """

    name = "apf"

    def __init__(
        self,
        safety_distance_lengths: float = 5.0,
        influence_range_lengths: float = 30.0,
        gain_lengths: float = 20.0,
        starboard_weight: float = 1.0,
        max_repulsion: float = 10.0,
    ) -> None:
        self.safety_distance_lengths = _check_finite("safety_distance_lengths", safety_distance_lengths, 0.0)
        self.influence_range_lengths = _check_finite("influence_range_lengths", influence_range_lengths, 0.0)
        self.gain_lengths = _check_finite("gain_lengths", gain_lengths, 0.0)
        self.starboard_weight = _check_finite("starboard_weight", starboard_weight, 0.0, closed_low=True)
        self.max_repulsion = _check_finite("max_repulsion", max_repulsion, 0.0)

    def _repulsion(self, task: MaritimeTask) -> NDArray[np.complex128]:
        """(n,) total repulsive force on each controlled vessel as north + i east (the attraction has size 1)."""
        ctrl = task.controlled
        position, velocity = _complex(task.dynamics.state[:, 0:2]), _complex(task.dynamics.velocity_ned_m_s)
        length = task.length_m[ctrl, None]
        d_m = self.safety_distance_lengths * length
        rho_o = self.influence_range_lengths * length
        rel = position[None, :] - position[ctrl, None]  # (n, N): target minus own
        distance = np.maximum(np.abs(rel), _TINY)
        n_ot = rel / distance
        v_r = velocity[ctrl, None] - velocity[None, :]
        closing_speed = (v_r * n_ot.conj()).real  # > 0: range decreasing
        theta = np.arccos(np.minimum(np.maximum(closing_speed / np.maximum(np.abs(v_r), _TINY), -1.0), 1.0))
        theta_m = np.arcsin(np.minimum(d_m / distance, 1.0))
        normal = (distance > d_m) & (distance <= d_m + rho_o) & (theta < theta_m)
        gap = np.where(normal, distance - d_m, 1.0)  # > 0 where used
        size = np.where(normal, self.gain_lengths * length * (1.0 / gap - 1.0 / rho_o) * np.expm1(theta_m - theta), 0.0)
        emergency = (distance <= d_m) & (closing_speed > 0.0)
        size = np.where(emergency, self.max_repulsion, np.minimum(size, self.max_repulsion)) * _others(task)
        # Away from the target plus the starboard weight times n_ot turned 90 degrees clockwise (times i).
        return (size * n_ot).sum(axis=1) * (self.starboard_weight * 1j - 1.0)

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        sea = _maritime_task(observations, task)
        ctrl = sea.controlled
        to_waypoint = _complex(_target_waypoints_m(sea) - sea.dynamics.state[ctrl, 0:2])
        repulsion = self._repulsion(sea)
        force = to_waypoint / np.maximum(np.abs(to_waypoint), _TINY) + repulsion
        actions = np.zeros((len(ctrl), 2))
        actions[:, 0] = _course_action(sea, np.angle(force))
        actions[:, 1] = -np.minimum(np.maximum(np.abs(repulsion) - 1.0, 0.0), 1.0)
        actions[~sea.alive[ctrl]] = 0.0
        return actions


class ColregsRules(Policy):
    """A rule-based COLREGs controller (Rules 13-17) on the env's latched encounters and collision-risk index.

    Per controlled vessel, every step:

    * give-way (latched role GIVE_WAY: head-on, crossing from starboard, overtaking): once the collision risk
      (Chun et al. 2021 index, ``task.risk``) of that target exceeds ``risk_threshold``, steer the path course plus
      ``give_way_turn_deg`` to starboard at cruise speed, and keep doing so until the env's COLREGs monitor releases
      that encounter (CPA passed, range opening); then the zero action (LOS) takes the vessel back to its path.
      Head-on (Rule 14): the turn passes port to port. Crossing (Rule 15): the turn heads for the target's stern;
      while the action range caps the turn (see below) and the risk persists, the vessel also slows down
      (``a[1] = -1``; Rule 8(e)) to let the target cross ahead. Overtaking (Rule 13 leaves the side free): the same
      starboard offset at cruise speed (slowing down would leave the overtaker behind the target for good);
    * stand-on (crossing from port, being overtaken; Rule 17(a)(i)) and no encounter: keep course and speed, the
      zero action;
    * emergency (Rule 17(b), whatever the role, e.g. a give-way vessel that does not act): while another vessel is
      closer than ``emergency_distance_lengths`` own ship lengths, at a collision risk above ``risk_threshold`` and
      on collision course (TCPA > 0 and DCPA below the radius of the own ship domain towards it, ``task.risk``),
      turn hard to starboard (``a[0] = 1``, the largest offset from the LOS course) and slow down (``a[1] = -1``).
      A starboard turn is also what Rule 17(c) allows for a vessel on the own port side. (The DCPA test keeps a
      vessel overtaken at a safe lateral offset, whose index stays high from range alone, from triggering it.)

    With give-way duties towards several vessels the turn is taken once any of them is at risk; a give-way duty
    overrides a stand-on one. The turn is capped by the env's action range: the commanded course is path course +
    turn only while that lies within ``max_heading_offset_deg`` of the LOS course, which swings back towards the path
    as the cross-track error grows; with the default config the course is back parallel to the path at about 360 m
    to starboard (``lookahead * tan(max offset)``).

    Defaults chosen by ``benchmarks/sweep_colregs_rules.py`` on training seeds 0-39 of ``eadrl/SeaEncounter-v0``
    (default config), grid risk_threshold {0.3, 0.5, 0.7} x give_way_turn_deg {20, 40} x emergency_distance_lengths
    {6, 12, 18}; best = highest success rate, then lowest collision rate, then highest mean return (18 L ≈ 1.5 km,
    about 100 s before the CPA at the 14 m/s closing speed of two ships at 7 m/s), about 5 CPU-minutes::

        python benchmarks/sweep_colregs_rules.py --seeds 40 --out runs/sweep_colregs_rules.csv

    Result on the sea task of issue 9 (sector COLREGs roles, arrival gate, the term-by-term reward, cubic action
    map, speed-dependent rudder), 2026-12-17 (success rate, collision rate, mean return, mean give-way compliance
    rate of the env monitor); the best setting is the one the earlier task's sweep chose too::

        policy           risk   turn  emerg  success collision   return compliance
        los                                    0.900     0.100     87.1      0.000
        colregs-rules     0.3   20.0    6.0    0.950     0.050     73.2      0.102
        colregs-rules     0.3   20.0   12.0    0.950     0.050     74.2      0.117
        colregs-rules     0.3   20.0   18.0    0.975     0.025     76.7      0.117
        colregs-rules     0.3   40.0    6.0    0.925     0.050    100.8      0.841
        colregs-rules     0.3   40.0   12.0    0.925     0.050    100.9      0.826
        colregs-rules     0.3   40.0   18.0    0.950     0.025    104.2      0.811
        colregs-rules     0.5   20.0    6.0    0.925     0.075     80.5      0.101
        colregs-rules     0.5   20.0   12.0    0.950     0.050     84.6      0.116
        colregs-rules     0.5   20.0   18.0    0.975     0.025     87.0      0.116
        colregs-rules     0.5   40.0    6.0    0.950     0.050    112.6      0.800
        colregs-rules     0.5   40.0   12.0    0.950     0.050    112.7      0.785
        colregs-rules     0.5   40.0   18.0    0.975     0.025    115.9      0.770
        colregs-rules     0.7   20.0    6.0    0.950     0.050     97.9      0.076
        colregs-rules     0.7   20.0   12.0    0.925     0.050     96.3      0.076
        colregs-rules     0.7   20.0   18.0    0.950     0.025     99.5      0.076
        colregs-rules     0.7   40.0    6.0    0.925     0.050    116.8      0.218
        colregs-rules     0.7   40.0   12.0    0.925     0.075    113.7      0.222
        colregs-rules     0.7   40.0   18.0    0.925     0.050    113.2      0.215

    A 20° turn is below the 30° the env's monitor counts as readily apparent (give-way compliance 0.10-0.12 against
    0.77-0.84 at 40° with risk 0.3-0.5); risk 0.7 acts late (compliance 0.22). One episode is 0.025 of a rate: the
    ranking among the top settings is within the noise of 40 seeds, and 18 lengths is the grid's upper edge.

    :param risk_threshold: collision-risk index above which a give-way vessel acts and an emergency counts, in [0, 1)
    :param give_way_turn_deg: starboard course change from the path course while giving way [deg], in (0, 90)
    :param emergency_distance_lengths: range below which a closing vessel at risk triggers the emergency manoeuvre,
        in own ship lengths, >= 0 (0 disables it)
    """

    name = "colregs-rules"

    def __init__(
        self, risk_threshold: float = 0.5, give_way_turn_deg: float = 40.0, emergency_distance_lengths: float = 18.0
    ) -> None:
        self.risk_threshold = _check_finite("risk_threshold", risk_threshold, 0.0, 1.0, closed_low=True)
        self.give_way_turn_deg = _check_finite("give_way_turn_deg", give_way_turn_deg, 0.0, 90.0)
        self.emergency_distance_lengths = _check_finite(
            "emergency_distance_lengths", emergency_distance_lengths, 0.0, closed_low=True
        )
        self._giving_way: NDArray[np.bool_] | None = None

    def reset(self, task: NavigationTask) -> None:
        """Forget the give-way manoeuvres of the previous episode."""
        if not isinstance(task, MaritimeTask):
            raise ValueError(f"task: expected a MaritimeTask (a sea env's .task), got {type(task).__name__}")
        self._giving_way = np.zeros((len(task.controlled), task.n_vessels), dtype=bool)

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        sea = _maritime_task(observations, task)
        ctrl = sea.controlled
        if self._giving_way is None or self._giving_way.shape != (len(ctrl), sea.n_vessels):
            raise ValueError("ColregsRules.predict: call reset(task) after every env reset, before the first predict")
        others = _others(sea)
        risk = sea.risk
        at_risk = others & (risk.collision_risk[ctrl] > self.risk_threshold)
        give_way = others & (ROLE_TABLE[sea.colregs.latched[ctrl]] == int(Role.GIVE_WAY))
        # A give-way manoeuvre starts on a risky give-way encounter and lasts until the monitor releases it.
        self._giving_way = give_way & (self._giving_way | at_risk)
        emergency_m = self.emergency_distance_lengths * sea.length_m[ctrl, None]
        on_collision_course = (risk.tcpa_s[ctrl] > 0.0) & (risk.dcpa_m[ctrl] < risk.domain_radius_m[ctrl])
        emergency = (at_risk & on_collision_course & (risk.distance_m[ctrl] < emergency_m)).any(axis=1)
        evasion_course = sea.errors.path_angle_rad[ctrl] + math.radians(self.give_way_turn_deg)
        actions = np.zeros((len(ctrl), 2))
        actions[:, 0] = np.where(self._giving_way.any(axis=1), _course_action(sea, evasion_course), 0.0)
        # Crossing: where the action range caps the turn (the course falls back towards the path) and the risk
        # persists, also slacken speed to pass astern (Rules 8(e), 15).
        crossing = self._giving_way & at_risk & (sea.colregs.latched[ctrl] == int(Encounter.CROSSING_GIVE_WAY))
        actions[(actions[:, 0] >= 1.0) & crossing.any(axis=1), 1] = -1.0
        actions[emergency] = (1.0, -1.0)
        actions[~sea.alive[ctrl]] = 0.0
        return actions
