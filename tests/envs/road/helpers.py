"""Helpers of the road tests: scripted cars, driving loops."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eadrl.envs.road.networks import CAR_VTYPE
from eadrl.envs.road.task import RoadTask


def add_car(task: RoadTask, vid: str, lane_id: str, position_m: float, speed_m_s: float, type_id: str = CAR_VTYPE) -> None:
    """Insert a car driving a constant speed with SUMO's safety checks and lane changes off."""
    api = task.api
    edge = lane_id.rsplit("_", 1)[0]
    edges = list(task.route.edges[task.route.edges.index(edge) :]) if edge in task.route.edges else [edge]
    api.route.add(f"{vid}_route", edges)
    api.vehicle.add(
        vid,
        f"{vid}_route",
        type_id,
        depart="now",
        departLane=lane_id.rsplit("_", 1)[1],
        departPos=f"{position_m:.2f}",
        departSpeed=f"{speed_m_s:.2f}",
    )
    api.vehicle.moveTo(vid, lane_id, position_m)
    api.vehicle.setSpeedMode(vid, 32)
    api.vehicle.setLaneChangeMode(vid, 0)
    api.vehicle.setSpeed(vid, speed_m_s)


def drive(task: RoadTask, action: Callable[[RoadTask], list[float]] | list[float], steps: int = 400) -> str | None:
    """Step ``task`` with a fixed action (or one computed from the task) until its episode ends; return the outcome."""
    for _ in range(steps):
        chosen = action(task) if callable(action) else action
        task.step(np.array([chosen], dtype=np.float64), np.array([True]))
        if task.outcomes()[0] is not None:
            return task.outcomes()[0]
    return None
