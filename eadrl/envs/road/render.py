"""Top-view rendering of the road scene with matplotlib (headless Agg canvas, no display needed).

A window centred on the ego: lanes as grey polygons (from the net's lane shapes and widths), every car as its
rectangle (the ego red, a scenario's adversary orange, trucks blue), the ego's reference route dashed.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Protocol

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from numpy.typing import NDArray
from shapely.geometry import LineString

from eadrl.envs.road.bicycle import KinematicBicycle
from eadrl.envs.road.route import load_net
from eadrl.envs.road.scenarios import ADVERSARY, Scenario, SimulationView

_SIGNAL_NAMES = ("none", "green", "yellow", "red")


class RenderSource(SimulationView, Protocol):
    """What the top view reads of the task it draws (:class:`~eadrl.envs.road.task.RoadTask` is one).

    A ``signal_state`` attribute (0 none, 1 green, 2 yellow, 3 red), if the task has one, goes into the title.
    """

    @property
    def bicycle(self) -> KinematicBicycle:
        """The ego's motion model (pose and speed)."""

    @property
    def scenario(self) -> Scenario:
        """The episode's scenario (its name goes into the title)."""


@functools.lru_cache(maxsize=8)
def lane_polygons(net_file: str) -> tuple[NDArray[np.float64], ...]:
    """Outline (k, 2) of every lane of a network, internal lanes included [m]."""
    net = load_net(Path(net_file))
    polygons = []
    for edge in net.getEdges(withInternal=True):
        for lane in edge.getLanes():
            shape = lane.getShape()
            if len(shape) < 2:
                continue
            outline = LineString(shape).buffer(0.5 * lane.getWidth(), cap_style="flat")
            if not outline.is_empty and outline.geom_type == "Polygon":
                polygons.append(np.asarray(outline.exterior.coords))
    return tuple(polygons)


def car_outline(
    front_x_m: float, front_y_m: float, heading_rad: float, length_m: float, width_m: float
) -> NDArray[np.float64]:
    """Corners (4, 2) of a car given by its front-bumper centre and heading (counter-clockwise from east) [m]."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    forward = np.array([0.0, 0.0, -length_m, -length_m])
    left = np.array([0.5, -0.5, -0.5, 0.5]) * width_m
    return np.column_stack((front_x_m + forward * c - left * s, front_y_m + forward * s + left * c))


def render_top_view(task: RenderSource, size_px: int = 640, window_m: float = 160.0) -> NDArray[np.uint8]:
    """Draw the current scene of ``task`` around the ego as an (H, W, 3) uint8 image."""
    figure = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    axes.set_facecolor("#d9e8c8")
    b = task.bicycle
    cx, cy = b.front_x_m, b.front_y_m
    half = 0.5 * window_m
    axes.add_collection(
        PolyCollection(lane_polygons(str(task.net_file)), facecolors="#8c8c8c", edgecolors="#f5f5f5", linewidths=0.4)
    )
    axes.plot(task.route.x_m, task.route.y_m, "--", color="white", linewidth=0.6, alpha=0.7)
    api = task.api
    outlines, colours = [], []
    if api is not None:
        vehicle = api.vehicle
        for vid in vehicle.getIDList():
            x, y = vehicle.getPosition(vid)
            if abs(x - cx) > half + 20.0 or abs(y - cy) > half + 20.0:
                continue
            heading = math.radians(90.0 - vehicle.getAngle(vid))
            if vid == task.ego_id:
                heading = b.heading_rad
            outlines.append(car_outline(x, y, heading, vehicle.getLength(vid), vehicle.getWidth(vid)))
            colour = "tab:red" if vid == task.ego_id else "tab:orange" if vid == ADVERSARY else None
            colours.append(colour or ("#3d5a99" if vehicle.getVehicleClass(vid) == "truck" else "#f0f0f0"))
    if outlines:
        axes.add_collection(PolyCollection(outlines, facecolors=colours, edgecolors="black", linewidths=0.5))
    axes.set_xlim(cx - half, cx + half)
    axes.set_ylim(cy - half, cy + half)
    axes.set_aspect("equal")
    axes.set_xlabel("x (east) [m]")
    axes.set_ylabel("y (north) [m]")
    code = getattr(task, "signal_state", None)
    signal = _SIGNAL_NAMES[int(code)] if code is not None else "none"
    axes.set_title(f"{task.scenario.name}  t = {task.time_s:.1f} s  v = {b.speed_m_s:.1f} m/s  signal {signal}", fontsize=9)
    figure.tight_layout()
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
