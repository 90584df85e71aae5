"""Settings of the road task (:class:`RoadConfig`): network and routes, traffic, the ego's limits, the reward.

``eadrl config --world road`` prints them with their units and ranges.

Own networks: ``net_file`` (a SUMO ``.net.xml``), ``route_file`` (its traffic: routes, vehicles, trips, flows) and
``route``, the id of the ego's route in it: a ``<route>``, a ``<vehicle>`` or ``<flow>`` with a route, or a
``<trip>`` / ``<flow>`` given by ``from``/``to`` edges (and ``via``) or junctions, which the task routes for a
passenger car (:func:`~eadrl.envs.road.networks.ego_route_edges`). ``begin_s`` is SUMO's begin time, where the
traffic warm-up starts: set it to the first departure of a route file whose traffic starts late in the day (a city's
trips at 25,205 s), or every episode runs with the ego alone. ``sumo_args`` adds SUMO command-line options to the
task's own (``--junction-taz``, ``-a more.add.xml``); the options the task sets itself are refused
(:data:`TASK_SUMO_OPTIONS` says which setting to use instead). The task has SUMO load the files once, in a
subprocess, and reports SUMO's own error (:func:`~eadrl.envs.road.networks.check_sumo_accepts`).

In YAML (``eadrl train --config my.yaml``)::

    net_file: city.net.xml
    route_file: city.rou.xml
    route: "42"              # a trip id
    begin_s: 25205
    sumo_args: [--junction-taz]
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eadrl.envs.common.config import EnvConfig, setting
from eadrl.envs.road.networks import network_spec
from eadrl.envs.road.scenarios import SCENARIO_NAMES
from eadrl.envs.road.simulation import BACKENDS

#: weight per reward term (the terms: :mod:`eadrl.envs.road.task`): the whole route is worth 100 and an arrival 20
#: more; a crash or leaving the road costs 200, more than any episode can earn, so a crash at the route's end still
#: ranks far below a slow arrival; the per-step penalties are small enough that careful driving loses a few points
DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    "progress": 100.0,
    "speed": 0.1,
    "lane_keeping": 0.05,
    "comfort": 0.02,
    "jerk": 0.02,
    "safety_margin": 0.2,
    "arrival": 20.0,
    "crash": 200.0,
}
#: the action interfaces (the task's docstring): steering, meta actions, or acceleration (alone or added to car
#: following) and a lane change
ACTION_MODES: tuple[str, ...] = ("continuous", "meta", "lane", "follow")
#: who drives the ego: the policy through the bicycle model, or SUMO's own driver models
EGO_DRIVERS: tuple[str, ...] = ("bicycle", "sumo")
META_ACTIONS: tuple[str, ...] = ("keep", "left", "right", "faster", "slower")
#: SUMO options the task sets itself, so ``sumo_args`` may not (SUMO refuses an option given twice), with what sets
#: them instead; a name ending in "." stands for every option it starts
TASK_SUMO_OPTIONS: dict[str, str] = {
    "net-file": "set net_file",
    "route-files": "set route_file",
    "configuration-file": "give the options of the .sumocfg one by one (its files as net_file, route_file, -a)",
    "step-length": "set step_length_s",
    "begin": "set begin_s",
    "end": "the task runs SUMO step by step; set duration_s",
    "seed": "the task seeds every episode: env.reset(seed=...)",
    "load-state": "the task loads its own warm states (warmup_s, n_warm_states)",
    "scale": "set traffic_scale",
    "no-warnings": "set sumo_warnings",
    "collision.": "the task needs its contact-only collisions kept in the simulation",
    "time-to-teleport": "the task turns teleporting off",
    "max-depart-delay": "the task's own setting",
    "no-step-log": "the task's own setting",
    "duration-log.disable": "the task's own setting",
    "lanechange.duration": "the task's own setting (3 s lane changes)",
    "precision": "set by ssm_device",
    "device.ssm.": "set ssm_device",
    "remote-port": "the task connects to SUMO itself",
    "num-clients": "the task connects to SUMO itself",
    "save-configuration": "SUMO would only write its configuration and quit",
    "save-template": "SUMO would only write a template and quit",
    "save-schema": "SUMO would only write a schema and quit",
    "help": "SUMO would only print its help",
    "version": "SUMO would only print its version",
}
#: SUMO's other names of those options and of ``--additional-files``
SUMO_OPTION_SYNONYMS: dict[str, str] = {
    "n": "net-file",
    "net": "net-file",
    "r": "route-files",
    "routes": "route-files",
    "a": "additional-files",
    "additional": "additional-files",
    "c": "configuration-file",
    "configuration": "configuration-file",
    "b": "begin",
    "e": "end",
    "srand": "seed",
    "W": "no-warnings",
    "suppress-warnings": "no-warnings",
    "no-duration-log": "duration-log.disable",
    "device.ssm.knownveh": "device.ssm.explicit",
    "C": "save-configuration",
    "save-config": "save-configuration",
    "?": "help",
    "V": "version",
}
_OPTION = re.compile(r"--?([A-Za-z?][\w.\-]*)(=.*)?", re.DOTALL)


def split_sumo_args(args: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``sumo_args`` checked and split into (further options, further additional files).

    :param args: a string (split like a shell command line) or a sequence of strings (numbers are taken as text)
    :raises ValueError: not strings, an option the task sets itself (naming the setting to use instead), or an
        additional-files option without a file
    """
    if isinstance(args, str):
        try:
            tokens = shlex.split(args)
        except ValueError as error:
            raise ValueError(f"RoadConfig.sumo_args: cannot split {args!r} like a command line ({error})") from None
    elif isinstance(args, list | tuple) and all(isinstance(a, str | int | float) and not isinstance(a, bool) for a in args):
        tokens = [str(a) for a in args]
    else:
        raise ValueError(f"RoadConfig.sumo_args: expected SUMO options as a string or a list of strings, got {args!r}")
    options: list[str] = []
    additional: list[str] = []
    k = 0
    while k < len(tokens):
        token = tokens[k]
        match = _OPTION.fullmatch(token)
        if match is None:  # a value
            options.append(token)
            k += 1
            continue
        name = SUMO_OPTION_SYNONYMS.get(match[1], match[1])
        owned = next((key for key in TASK_SUMO_OPTIONS if name == key or (key.endswith(".") and name.startswith(key))), None)
        if owned is not None:
            raise ValueError(
                f"RoadConfig.sumo_args: {token} is an option the task sets itself ({TASK_SUMO_OPTIONS[owned]}); "
                f"options it owns: {', '.join('--' + key + ('*' if key.endswith('.') else '') for key in TASK_SUMO_OPTIONS)}"
            )
        if name == "additional-files":
            value = match[2][1:] if match[2] else (tokens[k + 1] if k + 1 < len(tokens) else "")
            files = [f.strip() for f in value.split(",") if f.strip()]
            if not files or _OPTION.fullmatch(value):
                raise ValueError(f"RoadConfig.sumo_args: {token} needs a file (or a comma-separated list of files)")
            additional += files
            k += 1 if match[2] else 2
            continue
        options.append(token)
        k += 1
    return tuple(options), tuple(additional)


@dataclass(frozen=True)
class RoadConfig(EnvConfig):
    """Settings of the road task."""

    network: str = setting("highway", "bundled network: highway, bends, intersection_tls, intersection_priority, test_road")
    net_file: str = setting("", "a SUMO .net.xml to use instead of the bundled network (then route_file is needed too)")
    route_file: str = setting("", "the traffic: routes, vehicles, trips, flows (default: the bundled network's)")
    route: str = setting(
        "", "the ego's route: a <route>, <vehicle>, <trip> or <flow> id of route_file (default: the bundled network's)"
    )
    scenario: str = setting("none", f"traffic scenario: {', '.join(SCENARIO_NAMES)}")
    action_mode: str = setting(
        "continuous",
        "'continuous' (acceleration, steering), 'meta' (keep/left/right/faster/slower), 'lane' (acceleration, lane "
        "change beyond +-0.5; the lane-centring law steers) or 'follow' (the lane mode with the acceleration added to "
        "IDM car following)",
    )
    ego_driver: str = setting(
        "bicycle", "'bicycle' (the policy drives the bicycle model) or 'sumo' (SUMO's own driver models; actions ignored)"
    )
    step_length_s: float = setting(0.1, "SUMO step, also the bicycle model's integration step", "s", 0.01, 1.0)
    decision_interval_s: float = setting(0.1, "simulated time per action (a multiple of step_length_s)", "s", 0.01, 10.0)
    duration_s: float = setting(120.0, "episode time limit (truncation)", "s", 1.0, 7200.0)
    target_speed_m_s: float = setting(
        30.0, "speed the progress reward asks for (capped by the lane's limit)", "m/s", 1.0, 40.0
    )
    traffic_scale: float = setting(1.0, "multiplier of the route file's traffic demand (SUMO --scale)", "1", 0.0, 5.0)
    warmup_s: float = setting(200.0, "traffic time before the first warm state is saved", "s", 0.0, 7200.0)
    n_warm_states: int = setting(4, "warm traffic states (20 s apart) episodes start from", "1", 1, 32)
    start_jitter_s: float = setting(5.0, "largest seeded extra traffic time after loading a warm state", "s", 0.0, 60.0)
    start_position_m: float = setting(30.0, "earliest ego start along the route's first edge", "m", 0.0, 1e4)
    start_range_m: float = setting(150.0, "length of the stretch the ego start is drawn from", "m", 0.0, 1e4)
    observation_range_m: float = setting(100.0, "neighbour look-ahead/behind; the gap of an empty slot", "m", 10.0, 500.0)
    ttc_cap_s: float = setting(10.0, "time to collision reported when there is none or it is larger", "s", 1.0, 100.0)
    junction_range_m: float = setting(200.0, "junction distance cap; signals farther away read as none", "m", 10.0, 2000.0)
    curvature_preview_m: float = setting(50.0, "look-ahead of the 'curvature ahead' feature", "m", 0.0, 500.0)
    arrival_margin_m: float = setting(10.0, "distance before the route's end that counts as arrival", "m", 0.0, 100.0)
    safe_ttc_s: float = setting(3.0, "TTC under which the safety-margin penalty starts (SUMO SSM default)", "s", 0.1, 20.0)
    safe_headway_s: float = setting(1.0, "time headway under which the safety-margin penalty starts", "s", 0.1, 10.0)
    comfort_accel_m_s2: float = setting(2.0, "acceleration scale of the comfort penalty", "m/s^2", 0.1, 10.0)
    comfort_jerk_m_s3: float = setting(5.0, "jerk scale of the jerk penalty", "m/s^3", 0.1, 100.0)
    max_accel_m_s2: float = setting(3.0, "full-throttle acceleration", "m/s^2", 0.1, 10.0)
    max_decel_m_s2: float = setting(8.0, "full-braking deceleration", "m/s^2", 0.1, 12.0)
    max_steer_rad: float = setting(0.5, "mechanical steering limit (road wheels)", "rad", 0.01, 1.0)
    max_steer_rate_rad_s: float = setting(0.8, "steering rate limit (road wheels)", "rad/s", 0.01, 10.0)
    max_lateral_accel_m_s2: float = setting(7.85, "tyre limit of the lateral acceleration (0.8 g)", "m/s^2", 0.5, 15.0)
    meta_speed_step_m_s: float = setting(5.0, "target-speed change of 'faster' / 'slower'", "m/s", 0.5, 20.0)
    ssm_device: bool = setting(False, "equip the ego with SUMO's SSM device (live device.ssm.minTTC; slower)")
    backend: str = setting("libsumo", f"SUMO interface: {', '.join(BACKENDS)} (traci is needed for sumo-gui)")
    gui: bool = setting(False, "open sumo-gui (TraCI backend and a display needed; render_mode='human' sets it)")
    sumo_warnings: bool = setting(False, "let SUMO print its warnings")
    cache_dir: str = setting("", "where warm states are cached (default: $EADRL_CACHE_DIR or ~/.cache/eadrl/road)")
    begin_s: float = setting(
        0.0, "SUMO begin time: the traffic warm-up, and so every episode, starts there (set it to the route file's "
        "first departure when its traffic starts late)", "s", 0.0, 1e7,
    )  # fmt: skip
    sumo_args: tuple[str, ...] = setting(
        (), "further SUMO options (a list, or one string split like a command line), e.g. --junction-taz; "
        "-a FILE adds additional files to the task's; the options the task sets itself are refused",
    )  # fmt: skip
    reward_weights: dict[str, float] = setting(DEFAULT_REWARD_WEIGHTS, "weight per named reward term")

    def __post_init__(self) -> None:
        super().__post_init__()
        split_sumo_args(self.sumo_args)  # validates
        if not isinstance(self.sumo_args, tuple) or isinstance(self.sumo_args, str):
            tokens = shlex.split(self.sumo_args) if isinstance(self.sumo_args, str) else [str(a) for a in self.sumo_args]
            object.__setattr__(self, "sumo_args", tuple(tokens))  # one form: a tuple of strings
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"RoadConfig.action_mode: expected one of {ACTION_MODES}, got {self.action_mode!r}")
        if self.ego_driver not in EGO_DRIVERS:
            raise ValueError(f"RoadConfig.ego_driver: expected one of {EGO_DRIVERS}, got {self.ego_driver!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"RoadConfig.backend: expected one of {BACKENDS}, got {self.backend!r}")
        if self.scenario not in SCENARIO_NAMES:
            raise ValueError(
                f"RoadConfig.scenario: unknown scenario {self.scenario!r}; scenarios: {', '.join(SCENARIO_NAMES)}"
            )
        substeps = self.decision_interval_s / self.step_length_s
        if abs(substeps - round(substeps)) > 1e-9:
            raise ValueError(
                f"RoadConfig: decision_interval_s ({self.decision_interval_s}) must be a multiple of step_length_s "
                f"({self.step_length_s})"
            )
        if self.net_file and not self.route_file:
            raise ValueError("RoadConfig: a custom net_file needs a route_file (with the ego route and the traffic)")
        if not self.net_file:
            network_spec(self.network)  # validates the name

    def extra_sumo_args(self) -> tuple[str, ...]:
        """``sumo_args`` without its additional files: the options to append to the task's own."""
        return split_sumo_args(self.sumo_args)[0]

    def additional_files(self) -> tuple[str, ...]:
        """The additional files ``sumo_args`` names (``-a a.add.xml,b.add.xml``), to load after the bundled vehicle
        types."""
        return split_sumo_args(self.sumo_args)[1]

    def files(self) -> tuple[Path, Path, str]:
        """The net file, route file and ego route id this config names (not yet checked)."""
        if self.net_file:
            return Path(self.net_file), Path(self.route_file), self.route
        spec = network_spec(self.network)
        route_file = Path(self.route_file) if self.route_file else spec.net_file.with_name(spec.route_file)
        return spec.net_file, route_file, self.route or spec.default_route
