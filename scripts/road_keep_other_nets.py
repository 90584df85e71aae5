"""Does the meta controller's route-aware ``keep`` drive a route through networks the project does not ship?

Builds two networks with SUMO's ``netgenerate`` (three lanes everywhere, no U-turns): a random one (``--rand``) and
a spider web (``--spider``), and for each a route file with only ``<trip>``s (``randomTrips.py``, at least
``--min-distance`` apart). Every trip is the ego's route in turn (the task routes it for a passenger car); the meta
action ``keep`` is held with no other traffic (``traffic_scale`` 0) until the episode ends. Prints the termination
reasons per network and writes them to ``OUT/keep_other_nets.json``.

Usage::

    python scripts/road_keep_other_nets.py --out runs/keep_other_nets --trips 20 --seed 1
"""

from __future__ import annotations

import argparse
import collections
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

#: netgenerate arguments of the two networks (three lanes, no U-turn connections)
NETWORKS: dict[str, list[str]] = {
    "rand": ["--rand", "--rand.iterations", "40"],
    "spider": ["--spider", "--spider.arm-number", "5", "--spider.circle-number", "3"],
}


def build(name: str, out: Path, seed: int, min_distance_m: float) -> tuple[Path, Path]:
    """The net and trips-only route file of network ``name`` (built with SUMO's tools into ``out``)."""
    from eadrl.envs.road.networks import sumo_binary, sumo_home

    net, trips = out / f"{name}.net.xml", out / f"{name}.trips.xml"
    command = [sumo_binary("netgenerate"), *NETWORKS[name], "-L", "3", "--no-turnarounds", "true", "--seed", str(seed)]
    subprocess.run([*command, "-o", str(net)], check=True, capture_output=True)
    random_trips = Path(sumo_home()) / "tools" / "randomTrips.py"
    trip_options = ["-e", "400", "-p", "10", "--min-distance", f"{min_distance_m:g}", "--seed", str(seed), "--validate"]
    subprocess.run(
        [sys.executable, str(random_trips), "-n", str(net), "-o", str(trips), *trip_options], check=True, capture_output=True
    )
    return net, trips


def drive_keep(net: Path, trips: Path, trip_id: str) -> dict[str, object]:
    """One episode of ``keep`` on trip ``trip_id``: its termination reason and how far it got."""
    from eadrl.envs.road.envs import RoadEnv

    config = {
        "net_file": str(net),
        "route_file": str(trips),
        "route": trip_id,
        "action_mode": "meta",
        "traffic_scale": 0.0,
        "duration_s": 600.0,
        "warmup_s": 0.0,
        "n_warm_states": 1,
    }
    env = RoadEnv(config)
    try:
        env.reset(seed=0)
        while True:
            _, _, terminated, truncated, info = env.step(0)
            if terminated or truncated:
                break
        task = env.task
        return {
            "trip": trip_id,
            "reason": info["termination_reason"],
            "route_m": round(task.route.length_m, 1),
            "reached_m": round(task.s_m, 1),
        }
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="output folder (networks, trips and the JSON report)")
    parser.add_argument("--trips", type=int, default=20, help="trips driven per network (default: 20)")
    parser.add_argument("--seed", type=int, default=1, help="seed of netgenerate and randomTrips (default: 1)")
    parser.add_argument("--min-distance", type=float, default=300.0, help="least trip length [m] (default: 300)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report: dict[str, object] = {"seed": args.seed, "trips_per_network": args.trips, "networks": {}}
    for name in NETWORKS:
        net, trips = build(name, out, args.seed, args.min_distance)
        ids = [t.get("id", "") for t in ET.parse(trips).getroot().iter("trip")][: args.trips]
        episodes = [drive_keep(net, trips, trip_id) for trip_id in ids]
        reasons = collections.Counter(str(e["reason"]) for e in episodes)
        arrived = reasons["arrived"] / max(len(episodes), 1)
        report["networks"][name] = {"arrived": arrived, "reasons": dict(reasons), "episodes": episodes}  # type: ignore[index]
        print(f"{name}: {len(episodes)} trips, arrived {arrived:.2f}, {dict(reasons)}", flush=True)
    (out / "keep_other_nets.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
