"""Classical road baselines: SUMO's own driver, and IDM + MOBIL driving the bicycle ego.

* :class:`SumoDriver`: SUMO's driver models drive the ego (``ego_driver="sumo"``); the actions are ignored.
* :class:`KeepLane`: keeps its lane and speed (``action_mode="lane"`` with zero commands), the naive reference.
* :class:`FollowLane`: keeps its lane and follows the traffic in it by IDM (``action_mode="follow"`` with zero
  commands), the reference of the follow mode (as LOS is the sea's).
* :class:`IdmMobil`: the Intelligent Driver Model (Treiber, Hennecke & Helbing 2000) for the acceleration and MOBIL
  (Kesting, Treiber & Helbing 2007) for lane changes, steering the bicycle with the task's lane-centring law
  (:meth:`~eadrl.envs.road.task.RoadTask.lane_centring_steer_rad`), through the same continuous action as a policy.

IdmMobil reads the task's public state (``neighbours``, ``signal_state``, ``junction_distance_m``, ``route``,
``bicycle``; near junctions also the SUMO sensing subscription of the ego, :func:`path_leader`), not the
observations. :func:`mobil_incentive` is a pure function; IDM itself
(:func:`~eadrl.envs.road.car_following.idm_acceleration`) lives with the road task, whose ``follow`` action mode
follows the leader by it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from eadrl.envs.common.scalars import clamp
from eadrl.envs.common.task import NavigationTask
from eadrl.envs.road.car_following import (
    JUNCTION_GUARD_M,
    IdmParams,
    check_fields,
    follow_acceleration,
    idm_acceleration,
    path_leader,
    signal_stop_m,
)
from eadrl.envs.road.route import load_net
from eadrl.envs.road.sensing import NEIGHBOUR_SLOTS, Neighbour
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


class ControllerSettingsError(ValueError):
    """A classical controller cannot drive an env with these settings (e.g. IDM + MOBIL in a lane action mode)."""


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
        check_fields(self, zero_allowed=("politeness", "threshold_m_s2"))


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


class FollowLane(_ZeroAction):
    """Keeps its lane and follows the traffic in it: the zero action of the ``follow`` mode.

    IDM car following (:meth:`~eadrl.envs.road.task.RoadTask.follow_accel_m_s2`: the lane leader, the car in its path
    near junctions, red signals, the end of a lane the route leaves) and the lane-centring law, changing lanes only
    where the route needs it; no overtaking, no right of way given at crossings. What a learned driver in the follow
    mode starts from, as a sea policy starts from LOS.
    """

    name = "follow-lane"
    env_overrides: ClassVar[Mapping[str, Any]] = {"action_mode": "follow"}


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
            self.target_lane = clamp(nearest, 0, route.n_lanes[edge] - 1)
        desired = max(min(cfg.target_speed_m_s, road.speed_limit_m_s), 0.1)
        reach = desired * desired / (2.0 * self.idm.comfort_decel_m_s2)
        curve_speed = route.curve_speeds.speed_m_s(road.s_m, CURVE_LATERAL_ACCEL_M_S2, self.idm.comfort_decel_m_s2, reach)
        desired = min(desired, curve_speed)
        speed = road.speed_m_s
        # Standing obstacles: the stop line of a red signal (every lane), the end of a lane the route does not go
        # on from (this lane).
        distance = road.junction_distance_m
        signal_stop = stop_m = signal_stop_m(distance, road.signal_state, speed, self.idm)
        on_edge = road.lane_id.rsplit("_", 1)[0] == edge
        if on_edge and road.lane_index not in self._lanes[edge]:
            stop_m = min(stop_m, float(route.edge_end_s_m[k]) - road.s_m)
        neighbours = road.neighbours
        if road.lane_id == f"{edge}_{self.target_lane}" and abs(road.lateral_offset_m) < SETTLED_OFFSET_M:
            self.target_lane += self._lane_change(road, desired, stop_m, signal_stop)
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
        return follow_acceleration(speed, desired, leader, stop_m, self.idm)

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
