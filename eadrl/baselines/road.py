"""Classical road baselines: SUMO's own driver, and IDM + MOBIL driving the bicycle ego.

* :class:`SumoDriver`: SUMO's driver models drive the ego (``ego_driver="sumo"``); the actions are ignored.
* :class:`KeepLane`: keeps its lane and speed (``action_mode="lane"`` with zero commands), the naive reference.
* :class:`IdmMobil`: the Intelligent Driver Model (Treiber, Hennecke & Helbing 2000) for the acceleration and MOBIL
  (Kesting, Treiber & Helbing 2007) for lane changes, steering the bicycle with the task's lane-centring law
  (:meth:`~eadrl.envs.road.task.RoadTask.lane_centring_steer_rad`), through the same continuous action as a policy.

IdmMobil reads the task's public state (``neighbours``, ``signal_state``, ``junction_distance_m``, ``route``,
``bicycle``; near junctions also the SUMO sensing subscription of the ego, :func:`path_leader`), not the
observations. :func:`idm_acceleration` and :func:`mobil_incentive` are pure functions.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
import traci.constants as tc
from numpy.typing import NDArray

from eadrl.envs.common.task import NavigationTask
from eadrl.envs.road.crash import centre_from_front
from eadrl.envs.road.route import load_net
from eadrl.envs.road.sensing import EGO_ID, NEIGHBOUR_SLOTS, NO_NEIGHBOUR, SIGNAL_RED, SIGNAL_YELLOW, Neighbour
from eadrl.envs.road.task import RoadTask
from eadrl.evaluation.policy import Policy

#: index of each neighbour slot in ``RoadTask.neighbours``
_SLOT = {name: k for k, (name, _, _) in enumerate(NEIGHBOUR_SLOTS)}
#: the ego counts as settled in its target lane (ready for the next lane change) within this offset of its centre
#: [m] (our choice: a sixth of a 3.5 m lane; the lane-centring law reaches it about 3 s into a change)
SETTLED_OFFSET_M = 0.6
#: slowest speed at which MOBIL starts a discretionary lane change [m/s] (our choice: a change by the lane-centring
#: law takes about 4 s; in a slower queue a leader stopping in the target lane can leave the ego straddling both
#: lanes, and SUMO's drivers, which see a car in one lane only, then pass it and sideswipe it)
MIN_CHANGE_SPEED_M_S = 10.0
#: lateral acceleration IdmMobil allows itself in bends and turns [m/s^2] (our choice: the cap of the task's
#: lane-centring law, well under the 7.85 m/s^2 tyre limit; netconvert's turn speeds assume 5.5 m/s^2)
CURVE_LATERAL_ACCEL_M_S2 = 3.0
#: within this distance of a junction's stop line and inside it, IdmMobil also follows the nearest car in its path
#: that is not its lane leader (a left turner waiting inside the junction: SUMO's leader search follows the ego's
#: own lanes only) [m] (our choice)
JUNCTION_GUARD_M = 20.0
#: the path checked there: this long ahead of the ego's front, as wide as both cars plus this margin each side [m]
PATH_LENGTH_M, PATH_MARGIN_M = 25.0, 0.3


def _check_fields(owner: object, zero_allowed: tuple[str, ...] = ()) -> None:
    """Every field of a parameter dataclass must be a finite number, positive (or zero where allowed)."""
    for f in fields(owner):  # type: ignore[arg-type]
        value = getattr(owner, f.name)
        zero = f.name in zero_allowed
        if not (isinstance(value, int | float) and math.isfinite(value) and (value >= 0.0 if zero else value > 0.0)):
            expected = "a finite number >= 0" if zero else "a positive finite number"
            raise ValueError(f"{type(owner).__name__}.{f.name}: expected {expected}, got {value!r}")


class ControllerSettingsError(ValueError):
    """A classical controller cannot drive an env with these settings (e.g. IDM + MOBIL in a lane action mode)."""


@dataclass(frozen=True)
class IdmParams:
    """Parameters of the Intelligent Driver Model (the desired speed comes from the road, see :class:`IdmMobil`).

    Defaults: the car of Treiber, Hennecke & Helbing (2000, "Congested traffic states in empirical observations and
    microscopic simulations", Phys. Rev. E 62, 1805: T = 1.6 s, s0 = 2 m, b = 1.67 m/s^2, delta = 4), except the
    acceleration, raised from their 0.73 m/s^2 to 1.5 m/s^2, half the bicycle's full throttle (our choice: MOBIL's
    incentives are bounded by a, and with 0.73 m/s^2 they rarely clear the 0.2 m/s^2 threshold, so the ego stays
    behind trucks and regains speed slowly).

    :param time_headway_s: desired time gap T to the leader [s]
    :param min_gap_m: bumper-to-bumper gap s0 kept at standstill [m]
    :param accel_m_s2: maximum acceleration a [m/s^2]
    :param comfort_decel_m_s2: comfortable deceleration b [m/s^2]
    :param exponent: acceleration exponent delta [1]
    """

    time_headway_s: float = 1.6
    min_gap_m: float = 2.0
    accel_m_s2: float = 1.5
    comfort_decel_m_s2: float = 1.67
    exponent: float = 4.0

    def __post_init__(self) -> None:
        _check_fields(self)


@dataclass(frozen=True)
class MobilParams:
    """Parameters of MOBIL with symmetric passing rules (no keep-right bias).

    Defaults from Kesting, Treiber & Helbing (2007, "General lane-changing model MOBIL for car-following models",
    Transp. Res. Rec. 1999, 86-94) as listed on Treiber's MOBIL page: politeness 0-0.5 (we take 0.5, the polite end
    of the realistic range), threshold 0.2 m/s^2, safe deceleration 4 m/s^2.

    :param politeness: weight p of the followers' acceleration changes [1]
    :param threshold_m_s2: acceleration advantage Delta a_th a change must bring [m/s^2]
    :param safe_decel_m_s2: largest deceleration b_safe a change may impose on the new follower (or the ego) [m/s^2]
    """

    politeness: float = 0.5
    threshold_m_s2: float = 0.2
    safe_decel_m_s2: float = 4.0

    def __post_init__(self) -> None:
        _check_fields(self, zero_allowed=("politeness", "threshold_m_s2"))


def idm_acceleration(
    speed_m_s: float, desired_speed_m_s: float, gap_m: float, approach_rate_m_s: float, params: IdmParams
) -> float:
    """IDM acceleration ``a [1 - (v / v0)^delta - (s* / s)^2]`` with ``s* = s0 + max(0, v T + v dv / (2 sqrt(a b)))``.

    :param speed_m_s: own speed v [m/s]
    :param desired_speed_m_s: desired speed v0 (> 0) [m/s]
    :param gap_m: bumper-to-bumper gap s to the leader (``inf``: free road; <= 0: the gap is closed, ``-inf``) [m]
    :param approach_rate_m_s: own speed minus the leader's, dv (positive when closing in) [m/s]
    :param params: the model's parameters
    :return: acceleration [m/s^2] (unbounded below)
    :raises ValueError: desired speed not positive
    """
    if not desired_speed_m_s > 0.0:
        raise ValueError(f"desired_speed_m_s: expected a positive speed, got {desired_speed_m_s}")
    free = 1.0 - (speed_m_s / desired_speed_m_s) ** params.exponent
    if gap_m == math.inf:
        return params.accel_m_s2 * free
    if gap_m <= 0.0:
        return -math.inf
    dynamic = speed_m_s * params.time_headway_s + speed_m_s * approach_rate_m_s / (
        2.0 * math.sqrt(params.accel_m_s2 * params.comfort_decel_m_s2)
    )
    desired_gap = params.min_gap_m + max(0.0, dynamic)
    return params.accel_m_s2 * (free - (desired_gap / gap_m) ** 2)


def mobil_incentive(
    ego_now_m_s2: float,
    ego_after_m_s2: float,
    new_follower_now_m_s2: float,
    new_follower_after_m_s2: float,
    old_follower_now_m_s2: float,
    old_follower_after_m_s2: float,
    params: MobilParams,
) -> float:
    """MOBIL's incentive of a lane change, or ``-inf`` where the change is unsafe.

    Incentive ``(a~_c - a_c) + p (a~_n - a_n + a~_o - a_o)`` (symmetric rules): ``c`` the ego, ``n`` the follower
    in the target lane, ``o`` the follower in the current lane, ``~`` after the change; the change is made when it
    exceeds ``threshold_m_s2``. Safety: ``a~_n >= -b_safe``; we ask the same of the ego's own ``a~_c`` (a change
    into a lane where the ego would have to brake hard is never an improvement worth the risk).

    :return: incentive [m/s^2], ``-inf`` if unsafe
    """
    if min(new_follower_after_m_s2, ego_after_m_s2) < -params.safe_decel_m_s2:
        return -math.inf
    others = new_follower_after_m_s2 - new_follower_now_m_s2 + old_follower_after_m_s2 - old_follower_now_m_s2
    return ego_after_m_s2 - ego_now_m_s2 + params.politeness * others


def route_lanes(task: RoadTask) -> dict[str, frozenset[int]]:
    """Lanes of each route edge the route goes on from: those connected to the next route edge (all on the last)."""
    net = load_net(task.net_file)
    edges = task.route.edges
    lanes = {
        edge: frozenset(c.getFromLane().getIndex() for c in net.getEdge(edge).getOutgoing()[net.getEdge(following)])
        for edge, following in itertools.pairwise(edges)
    }
    lanes[edges[-1]] = frozenset(range(task.route.n_lanes[edges[-1]]))
    return lanes


def path_leader(task: RoadTask) -> Neighbour:
    """The nearest car ahead in the ego's straight path (:data:`PATH_LENGTH_M`, both half widths plus
    :data:`PATH_MARGIN_M` either side of its heading line), from the task's sensing subscription (within 50 m).

    The gap is centre distance along the ego's heading minus both half lengths; the relative speed is the car's
    speed along the ego's heading minus the ego's; no TTC (``inf``).
    """
    b, p = task.bicycle, task.params
    c, s = math.cos(b.heading_rad), math.sin(b.heading_rad)
    best = NO_NEIGHBOUR
    for vid, values in (task.api.vehicle.getContextSubscriptionResults(EGO_ID) or {}).items():
        if vid == EGO_ID:
            continue
        heading, length = math.radians(90.0 - values[tc.VAR_ANGLE]), values[tc.VAR_LENGTH]
        front_x, front_y = values[tc.VAR_POSITION]
        x, y = centre_from_front(front_x, front_y, heading, length)
        along, across = c * (x - b.x_m) + s * (y - b.y_m), c * (y - b.y_m) - s * (x - b.x_m)
        gap = along - 0.5 * (p.length_m + length)
        if (
            along > 0.0
            and gap < min(best.gap_m, PATH_LENGTH_M)
            and abs(across) < 0.5 * (p.width_m + values[tc.VAR_WIDTH]) + PATH_MARGIN_M
        ):
            speed = task.api.vehicle.getSpeed(vid) * math.cos(heading - b.heading_rad)
            best = Neighbour(vid, gap, speed - b.speed_m_s, math.inf)
    return best


def _road_task(task: NavigationTask) -> RoadTask:
    if not isinstance(task, RoadTask):
        raise ValueError(f"task: expected a RoadTask (a road env's .task), got {type(task).__name__}")
    return task


class _ZeroAction(Policy):
    """A policy of zero actions, which mean what its name says only with its :attr:`env_overrides` set."""

    def reset(self, task: NavigationTask) -> None:
        config = _road_task(task).config
        for key, wanted in self.env_overrides.items():
            if getattr(config, key) != wanted:
                raise ValueError(
                    f"{type(self).__name__} needs a road env with {key}={wanted!r}, got {key}={getattr(config, key)!r}"
                )

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        return np.zeros((np.shape(observations)[0], len(task.action_features)))


class SumoDriver(_ZeroAction):
    """SUMO's own driver on the ego: Krauss car following and LC2013 lane changing, on the same traffic and route.

    Measures what SUMO's default driver models (Krauss 1998, SUMO's default car-following model; Erdmann 2015,
    "SUMO's lane-changing model", LC2013) achieve with SUMO's default speed and lane-change modes (its safe speed,
    right of way, signals, strategic and speed-gain lane changes), with the ego vehicle type's acceleration limits:
    the reference of a collision-free human-like driver in the same scenes. The env reads the ego's motion back
    from SUMO (``ego_driver="sumo"``, which :attr:`env_overrides` sets), so :meth:`predict`'s zero actions are
    ignored.
    """

    name = "sumo"
    env_overrides: ClassVar[Mapping[str, Any]] = {"ego_driver": "sumo"}


class KeepLane(_ZeroAction):
    """Keeps its lane and its speed: the naive reference a learned driver must beat.

    Drives the task's ``lane`` action mode with zero commands: no acceleration (the speed it was inserted with) and
    no lateral offset (the lane-centring law holds the lane, changing only where the route needs it); it neither
    follows the car ahead nor stops at signals.
    """

    name = "keep-lane"
    env_overrides: ClassVar[Mapping[str, Any]] = {"action_mode": "lane"}


class IdmMobil(Policy):
    """IDM car following and MOBIL lane changing on the bicycle ego, along its route and stopping at red signals.

    Longitudinal: :func:`idm_acceleration` with the desired speed ``min(target_speed_m_s, lane speed limit)``, lowered
    ahead of bends and turns to the route's :meth:`~eadrl.envs.road.route.CurveSpeeds.speed_m_s`
    (:data:`CURVE_LATERAL_ACCEL_M_S2`, braking at IDM's ``b``),
    behind the ``lead`` neighbour; also behind the target lane's leader while a lane change is under way (as
    highway-env's ``IDMVehicle`` does), behind :func:`path_leader` near and inside junctions
    (:data:`JUNCTION_GUARD_M`), and behind a standing virtual obstacle at the stop line of a red signal (or of a
    yellow one the ego can still stop for at ``b``) and at the end of a lane the route does not go on from. No
    right of way is given at priority junctions or to oncoming traffic when turning.

    Lateral: MOBIL (:func:`mobil_incentive`, the followers modelled as IDM drivers at the lane's speed limit) picks
    among the lanes from which the route goes on (:func:`route_lanes`); on any other lane the ego changes towards
    one of them as soon as that is safe. Decisions are taken once the ego is settled in its target lane
    (:data:`SETTLED_OFFSET_M`), discretionary changes only from :data:`MIN_CHANGE_SPEED_M_S` on. Steering: the
    task's lane-centring law towards the target lane.

    Accelerations become the normalised action as ``a / max_accel`` (``a >= 0``) or ``a / max_decel``, steering as
    ``delta / steer_limit(v)``, both clipped to [-1, 1]. Needs ``action_mode="continuous"`` and
    ``ego_driver="bicycle"``; acts once per decision interval (one SUMO step by default).

    :param idm: IDM parameters
    :param mobil: MOBIL parameters
    """

    name = "idm-mobil"

    def __init__(self, idm: IdmParams | None = None, mobil: MobilParams | None = None) -> None:
        self.idm = idm or IdmParams()
        self.mobil = mobil or MobilParams()
        self._lanes: dict[str, frozenset[int]] = {}
        self._edge = ""
        #: lane index (from the right) on the current route edge the ego keeps or changes to
        self.target_lane = 0

    def reset(self, task: NavigationTask) -> None:
        road = _road_task(task)
        cfg = road.config
        if cfg.action_mode != "continuous" or cfg.ego_driver != "bicycle":
            raise ControllerSettingsError(
                "IdmMobil drives the bicycle with continuous actions: needs action_mode='continuous' and "
                f"ego_driver='bicycle', got {cfg.action_mode!r} and {cfg.ego_driver!r}"
            )
        self._lanes = route_lanes(road)
        self._edge = ""

    def predict(self, observations: NDArray[np.float32], task: NavigationTask) -> NDArray[np.float64]:
        road = _road_task(task)
        if not self._lanes:
            raise RuntimeError("IdmMobil.predict before reset(task): call reset after every env reset")
        cfg, route, bicycle = road.config, road.route, road.bicycle
        k = route.locate(road.s_m)[0]
        edge = route.edges[k]
        if edge != self._edge:  # on a new route edge (or in the junction before it): the lane the ego is nearest to
            self._edge = edge
            nearest = round(route.reference_lane[edge] + road.route_lateral_m / road.lane_width_m)
            self.target_lane = min(max(nearest, 0), route.n_lanes[edge] - 1)
        desired = max(min(cfg.target_speed_m_s, road.speed_limit_m_s), 0.1)
        reach = desired * desired / (2.0 * self.idm.comfort_decel_m_s2)
        curve_speed = route.curve_speeds.speed_m_s(road.s_m, CURVE_LATERAL_ACCEL_M_S2, self.idm.comfort_decel_m_s2, reach)
        desired = min(desired, curve_speed)
        speed = road.speed_m_s
        # Standing obstacles: the stop line of a red signal (every lane), the end of a lane the route does not go
        # on from (this lane).
        signal_stop_m = stop_m = math.inf
        distance, signal = road.junction_distance_m, road.signal_state
        can_stop = speed * speed / (2.0 * self.idm.comfort_decel_m_s2) < distance
        if distance > 0.0 and (signal == SIGNAL_RED or (signal == SIGNAL_YELLOW and can_stop)):
            signal_stop_m = stop_m = distance
        on_edge = road.lane_id.rsplit("_", 1)[0] == edge
        if on_edge and road.lane_index not in self._lanes[edge]:
            stop_m = min(stop_m, float(route.edge_end_s_m[k]) - road.s_m)
        neighbours = road.neighbours
        if road.lane_id == f"{edge}_{self.target_lane}" and abs(road.lateral_offset_m) < SETTLED_OFFSET_M:
            self.target_lane += self._lane_change(road, desired, stop_m, signal_stop_m)
        accel = self._ego_accel(speed, desired, neighbours[_SLOT["lead"]], stop_m)
        if distance < JUNCTION_GUARD_M or road.lane_id.startswith(":"):
            accel = min(accel, self._ego_accel(speed, desired, path_leader(road), stop_m))
        if on_edge and road.lane_index != self.target_lane:  # changing lanes: mind the target lane's leader too
            side = neighbours[_SLOT["left_lead" if self.target_lane > road.lane_index else "right_lead"]]
            accel = min(accel, self._ego_accel(speed, desired, side, stop_m))
        throttle = accel / (cfg.max_accel_m_s2 if accel >= 0.0 else cfg.max_decel_m_s2)
        steer = road.lane_centring_steer_rad(edge, self.target_lane) / bicycle.steer_limit_rad(speed)
        return np.clip(np.array([[throttle, steer]]), -1.0, 1.0)

    def _ego_accel(self, speed: float, desired: float, leader: Neighbour, stop_m: float) -> float:
        """IDM acceleration of the ego behind ``leader`` and a standing obstacle ``stop_m`` ahead [m/s^2]."""
        accel = idm_acceleration(speed, desired, leader.gap_m, -leader.relative_speed_m_s, self.idm)
        if stop_m < math.inf:
            accel = min(accel, idm_acceleration(speed, desired, stop_m, speed, self.idm))
        return accel

    def _lane_change(self, road: RoadTask, desired: float, stop_m: float, stop_after_m: float) -> int:
        """-1 (right), 0 or +1 (left): MOBIL's choice among the lanes continuing the route, or the way to them.

        :param stop_m: distance to a standing obstacle in the ego's lane (``inf``: none) [m]
        :param stop_after_m: the same in the other lanes [m]
        """
        lane, lanes = self.target_lane, self._lanes[self._edge]
        if lane not in lanes:  # mandatory: towards the nearest lane the route goes on from, when safe
            direction = 1 if min(lanes, key=lambda other: abs(other - lane)) > lane else -1
            return direction if self._incentive(road, direction, desired, stop_m, stop_after_m) > -math.inf else 0
        if road.speed_m_s < MIN_CHANGE_SPEED_M_S:
            return 0
        best, choice = self.mobil.threshold_m_s2, 0
        for direction in (1, -1):
            if lane + direction in lanes:
                incentive = self._incentive(road, direction, desired, stop_m, stop_after_m)
                if incentive > best:
                    best, choice = incentive, direction
        return choice

    def _incentive(self, road: RoadTask, direction: int, desired: float, stop_m: float, stop_after_m: float) -> float:
        """MOBIL incentive of a change to the left (+1) or right (-1) lane [m/s^2] (``-inf``: unsafe)."""
        n = road.neighbours
        lead, follow = n[_SLOT["lead"]], n[_SLOT["follow"]]
        side = "left" if direction > 0 else "right"
        new_lead, new_follow = n[_SLOT[f"{side}_lead"]], n[_SLOT[f"{side}_follow"]]
        floor = -road.config.max_decel_m_s2  # nobody brakes harder than full braking
        speed, length = road.speed_m_s, road.params.length_m
        others = max(road.speed_limit_m_s, 0.1)

        def follower(own: Neighbour, gap: float, leader_speed: float) -> float:
            own_speed = speed + own.relative_speed_m_s
            return max(idm_acceleration(own_speed, others, gap, own_speed - leader_speed, self.idm), floor)

        ego_now = max(self._ego_accel(speed, desired, lead, stop_m), floor)
        ego_after = max(self._ego_accel(speed, desired, new_lead, stop_after_m), floor)
        new_now = new_after = old_now = old_after = 0.0
        if new_follow.vehicle:
            new_after = follower(new_follow, new_follow.gap_m, speed)
            new_now = follower(new_follow, new_follow.gap_m + length + new_lead.gap_m, speed + new_lead.relative_speed_m_s)
        if follow.vehicle:
            old_now = follower(follow, follow.gap_m, speed)
            old_after = follower(follow, follow.gap_m + length + lead.gap_m, speed + lead.relative_speed_m_s)
        return mobil_incentive(ego_now, ego_after, new_now, new_after, old_now, old_after, self.mobil)
