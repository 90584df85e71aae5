"""Car following on the road: the Intelligent Driver Model, and the leader in the ego's straight path at junctions.

The ``follow`` action mode of the road task (its zero action follows the leader by IDM, as LOS path following is
the sea task's zero action) and the :class:`~eadrl.baselines.road.IdmMobil` baseline share these; both read the
leader, the obstacles and the path leader from the task's perception.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import traci.constants as tc

from eadrl.envs.road.crash import centre_from_front
from eadrl.envs.road.sensing import EGO_ID, NO_NEIGHBOUR, SIGNAL_RED, SIGNAL_YELLOW, Neighbour

if TYPE_CHECKING:
    from eadrl.envs.road.task import RoadTask

#: within this distance of a junction's stop line and inside it, car following also minds the nearest car in the
#: ego's path that is not its lane leader (a left turner waiting inside the junction: SUMO's leader search follows
#: the ego's own lanes only) [m] (our choice)
JUNCTION_GUARD_M = 20.0
#: the path checked there: this long ahead of the ego's front, as wide as both cars plus this margin each side [m]
PATH_LENGTH_M, PATH_MARGIN_M = 25.0, 0.3


def check_fields(owner: object, zero_allowed: tuple[str, ...] = ()) -> None:
    """Every field of a parameter dataclass must be a finite number, positive (or zero where allowed).

    :raises ValueError: naming the class, the field, what was expected and the value
    """
    for f in fields(owner):  # type: ignore[arg-type]
        value = getattr(owner, f.name)
        zero = f.name in zero_allowed
        if not (isinstance(value, int | float) and math.isfinite(value) and (value >= 0.0 if zero else value > 0.0)):
            expected = "a finite number >= 0" if zero else "a positive finite number"
            raise ValueError(f"{type(owner).__name__}.{f.name}: expected {expected}, got {value!r}")


@dataclass(frozen=True)
class IdmParams:
    """Parameters of the Intelligent Driver Model (the desired speed comes from the road).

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
        check_fields(self)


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


def follow_acceleration(
    speed_m_s: float, desired_speed_m_s: float, leader: Neighbour, stop_m: float, params: IdmParams
) -> float:
    """IDM acceleration behind ``leader`` and behind a standing obstacle ``stop_m`` ahead (``inf``: none) [m/s^2]."""
    accel = idm_acceleration(speed_m_s, desired_speed_m_s, leader.gap_m, -leader.relative_speed_m_s, params)
    if stop_m < math.inf:
        accel = min(accel, idm_acceleration(speed_m_s, desired_speed_m_s, stop_m, speed_m_s, params))
    return accel


def signal_stop_m(distance_m: float, signal: float, speed_m_s: float, params: IdmParams) -> float:
    """The standing obstacle of a signal ``distance_m`` ahead [m]: its stop line when it is red, or yellow and the
    car can still stop before it at IDM's comfortable deceleration; ``inf`` otherwise (and at or past the line)."""
    can_stop = speed_m_s * speed_m_s / (2.0 * params.comfort_decel_m_s2) < distance_m
    if distance_m > 0.0 and (signal == SIGNAL_RED or (signal == SIGNAL_YELLOW and can_stop)):
        return distance_m
    return math.inf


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
        heading = math.radians(90.0 - values[tc.VAR_ANGLE])
        length, width = task.sensor.car_size(task.api.vehicle, vid)
        front_x, front_y = values[tc.VAR_POSITION]
        x, y = centre_from_front(front_x, front_y, heading, length)
        along, across = c * (x - b.x_m) + s * (y - b.y_m), c * (y - b.y_m) - s * (x - b.x_m)
        gap = along - 0.5 * (p.length_m + length)
        if along > 0.0 and gap < min(best.gap_m, PATH_LENGTH_M) and abs(across) < 0.5 * (p.width_m + width) + PATH_MARGIN_M:
            speed = task.api.vehicle.getSpeed(vid) * math.cos(heading - b.heading_rad)
            best = Neighbour(vid, gap, speed - b.speed_m_s, math.inf)
    return best
