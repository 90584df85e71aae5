"""Kinematic bicycle model of the ego car.

Reference point at the centre of gravity, distances ``l_f`` / ``l_r`` to the front / rear axle, steering angle
``delta`` and acceleration ``a`` (Rajamani 2012, *Vehicle Dynamics and Control*, sec. 2.2; Kong et al. 2015,
"Kinematic and dynamic vehicle models for autonomous driving control design", IEEE IV)::

    beta = atan(l_r / (l_f + l_r) * tan(delta))      slip angle at the centre of gravity
    x' = v cos(psi + beta),  y' = v sin(psi + beta),  psi' = v / l_r * sin(beta),  v' = a

Frame: x east, y north [m] (SUMO's x/y), heading ``psi`` counter-clockwise from east [rad]. SUMO wants the front
bumper centre and its angle clockwise from north in degrees (:meth:`KinematicBicycle.sumo_pose`).

Physical limits: acceleration in [-max_decel, max_accel], speed in [0, max_speed] (no reversing), steering angle
and steering rate bounded, and the steering angle further bounded so that the lateral acceleration of the steady
turn, v^2 tan(delta) / L, stays under the tyres' limit ``max_lateral_accel`` (the kinematic model has no tyre
slip, so without it the car would turn at 30 m/s as sharply as when parking).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from eadrl.envs.common.scalars import clamp


@dataclass(frozen=True)
class BicycleParams:
    """Geometry and limits of a car (defaults: a compact passenger car).

    :param length_m: body length, also SUMO's vType length [m]
    :param width_m: body width [m]
    :param wheelbase_m: l_f + l_r (2.7 m: VW Golf VIII 2.62-2.64 m, Toyota Corolla 2.64-2.70 m) [m]
    :param rear_axle_to_cg_m: l_r (centre of gravity at mid-wheelbase) [m]
    :param max_steer_rad: largest road-wheel angle (about 0.6 rad for passenger cars; we use 0.5) [rad]
    :param max_steer_rate_rad_s: largest steering rate at the road wheels (a 360 deg/s hand-wheel rate over a
        16:1 steering ratio is 0.39 rad/s; we allow 0.8 rad/s for evasive manoeuvres) [rad/s]
    :param max_accel_m_s2: largest acceleration (highway-env / Dense-Learning-for-AV-Training use 2-5) [m/s^2]
    :param max_decel_m_s2: largest braking deceleration (emergency braking on dry asphalt reaches 8-9) [m/s^2]
    :param max_speed_m_s: top speed [m/s]
    :param max_lateral_accel_m_s2: tyre limit of the lateral acceleration (friction 0.8 g) [m/s^2]
    """

    length_m: float = 4.5
    width_m: float = 1.8
    wheelbase_m: float = 2.7
    rear_axle_to_cg_m: float = 1.35
    max_steer_rad: float = 0.5
    max_steer_rate_rad_s: float = 0.8
    max_accel_m_s2: float = 3.0
    max_decel_m_s2: float = 8.0
    max_speed_m_s: float = 40.0
    max_lateral_accel_m_s2: float = 7.85

    def __post_init__(self) -> None:
        if not 0.0 < self.rear_axle_to_cg_m < self.wheelbase_m < self.length_m:
            raise ValueError(
                f"BicycleParams: need 0 < rear_axle_to_cg_m < wheelbase_m < length_m, got "
                f"{self.rear_axle_to_cg_m}, {self.wheelbase_m}, {self.length_m}"
            )


class KinematicBicycle:
    """State of one car (centre position, heading, speed, steering, acceleration) and its integration.

    Scalar on purpose: the road has one ego, and on one car Python floats are several times faster than numpy
    arrays (the whole env step has a budget of about 100 us next to SUMO's own step).

    :param params: car geometry and limits
    """

    def __init__(self, params: BicycleParams) -> None:
        self.params = params
        self.x_m = self.y_m = self.heading_rad = self.speed_m_s = 0.0
        self.steer_rad = self.accel_m_s2 = self.yaw_rate_rad_s = 0.0
        self._update_front()

    def reset_from_sumo(self, front_x_m: float, front_y_m: float, angle_deg: float, speed_m_s: float) -> None:
        """Start from SUMO's pose (front bumper, angle clockwise from north [deg]) with straight wheels."""
        heading = math.remainder(math.radians(90.0 - angle_deg), math.tau)
        half = 0.5 * self.params.length_m
        self.heading_rad = heading
        self.x_m = front_x_m - half * math.cos(heading)
        self.y_m = front_y_m - half * math.sin(heading)
        self.speed_m_s = clamp(speed_m_s, 0.0, self.params.max_speed_m_s)
        self.steer_rad = self.accel_m_s2 = self.yaw_rate_rad_s = 0.0
        self._update_front()

    def steer_limit_rad(self, speed_m_s: float) -> float:
        """Largest steering angle at ``speed_m_s``: mechanical stop or tyre limit, whichever is smaller [rad]."""
        p = self.params
        friction = math.atan(p.wheelbase_m * p.max_lateral_accel_m_s2 / max(speed_m_s, 1e-3) ** 2)
        return min(friction, p.max_steer_rad)

    def step(self, accel_m_s2: float, steer_rad: float, dt_s: float) -> None:
        """Advance ``dt_s`` with commanded acceleration and steering angle (both clipped to the limits).

        The steering angle moves towards its command at most at the steering rate; position and heading use the
        mid-step speed, slip angle and heading (second order in ``dt_s``).
        """
        p = self.params
        accel = clamp(accel_m_s2, -p.max_decel_m_s2, p.max_accel_m_s2)
        speed = clamp(self.speed_m_s + accel * dt_s, 0.0, p.max_speed_m_s)
        self.accel_m_s2 = (speed - self.speed_m_s) / dt_s  # what the car achieved (no braking below standstill)
        limit = self.steer_limit_rad(speed)
        max_change = p.max_steer_rate_rad_s * dt_s
        change = clamp(clamp(steer_rad, -limit, limit) - self.steer_rad, -max_change, max_change)
        steer = clamp(self.steer_rad + change, -limit, limit)
        mean_speed = 0.5 * (self.speed_m_s + speed)
        beta = math.atan(p.rear_axle_to_cg_m / p.wheelbase_m * math.tan(0.5 * (self.steer_rad + steer)))
        yaw_rate = mean_speed / p.rear_axle_to_cg_m * math.sin(beta)
        mid_heading = self.heading_rad + 0.5 * yaw_rate * dt_s + beta
        self.x_m += mean_speed * math.cos(mid_heading) * dt_s
        self.y_m += mean_speed * math.sin(mid_heading) * dt_s
        self.heading_rad = math.remainder(self.heading_rad + yaw_rate * dt_s, math.tau)
        self.speed_m_s, self.steer_rad, self.yaw_rate_rad_s = speed, steer, yaw_rate
        self._update_front()

    def slip_angle_rad(self) -> float:
        """Slip angle at the centre of gravity, ``beta``, of the current steering angle [rad]."""
        p = self.params
        return math.atan(p.rear_axle_to_cg_m / p.wheelbase_m * math.tan(self.steer_rad))

    def front_velocity(self) -> tuple[float, float]:
        """Speed [m/s] and direction [rad] of the front-bumper centre (body centre velocity plus yaw rate times arm)."""
        beta = self.slip_angle_rad()
        along = self.speed_m_s * math.cos(beta)
        across = self.speed_m_s * math.sin(beta) + 0.5 * self.params.length_m * self.yaw_rate_rad_s
        return math.hypot(along, across), self.heading_rad + math.atan2(across, along)

    def _update_front(self) -> None:
        half = 0.5 * self.params.length_m
        #: front-bumper centre, SUMO's vehicle position [m]
        self.front_x_m = self.x_m + half * math.cos(self.heading_rad)
        self.front_y_m = self.y_m + half * math.sin(self.heading_rad)

    @property
    def sumo_angle_deg(self) -> float:
        """Heading as SUMO's angle: clockwise from north, in [0, 360) [deg]."""
        return (90.0 - math.degrees(self.heading_rad)) % 360.0
