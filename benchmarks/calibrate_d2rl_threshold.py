"""The calibration behind D2RL-style's criticality thresholds (:class:`eadrl.algorithms.d2rl.D2RLStyle`).

Runs the default controller of D2RL-style (the centre of the action box: LOS path following on the sea, keep-lane
on the road in ``action_mode="lane"``) and, as a reference, other baselines on the **training** seeds 0 .. N - 1 of
the training envs, records the criticality D2RL-style reads at every observation a policy acts on (its
``criticality_features`` and ``critical_when`` from ``hyperparams/d2rl-style.yml``, else the class defaults), and
prints the share of critical steps for a range of thresholds and the threshold at which ``--target-share`` of the
steps are critical. The first policy of a world (the default controller) sets the threshold; seeds from
:data:`~eadrl.evaluation.suites.SUITE_SEED_BASE` on belong to the evaluation suites and are refused.

* sea: ``eadrl/SeaEncounter-v0`` (default config), LOS;
* road: ``eadrl/RoadAdverse-v0`` with ``action_mode="lane"``, ``decision_interval_s=0.2``, keep-lane, SUMO's own
  driver (``ego_driver="sumo"``) and follow-lane (``action_mode="follow"``, the follow mode's default controller).

Usage (about 70 s with the defaults, one core)::

    python benchmarks/calibrate_d2rl_threshold.py --sea-seeds 50 --road-seeds 20 --target-share 0.10
"""

from __future__ import annotations

import argparse
import inspect
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from numpy.typing import NDArray

import eadrl  # noqa: F401  (registers the env ids)
from eadrl.algorithms.d2rl import D2RLStyle, ObservedCriticality
from eadrl.evaluation.compare import hyperparams_file
from eadrl.evaluation.policy import make_policy
from eadrl.evaluation.suites import SUITE_SEED_BASE


@dataclass(frozen=True)
class World:
    """A training env to calibrate on: its id and config, the policies to run (default controller first), the
    thresholds to tabulate [criticality unit]."""

    env_id: str
    config: Mapping[str, Any]
    policies: tuple[str, ...]
    thresholds: tuple[float, ...]


WORLDS: dict[str, World] = {
    "sea": World("eadrl/SeaEncounter-v0", {}, ("los",), (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.92, 0.95, 0.99)),
    "road": World(
        "eadrl/RoadAdverse-v0",
        {"action_mode": "lane", "decision_interval_s": 0.2},
        ("keep-lane", "sumo", "follow-lane"),
        (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 6.5, 7.0, 8.0, 9.0, 9.99),
    ),
}


def criticality_settings(env_id: str) -> dict[str, Any]:
    """``criticality_features`` and ``critical_when`` D2RL-style uses on ``env_id``: its hyperparams entry over the
    class defaults."""
    defaults = inspect.signature(D2RLStyle).parameters
    own = (yaml.safe_load(hyperparams_file("D2RL-style").read_text()) or {}).get(env_id) or {}
    return {key: own.get(key, defaults[key].default) for key in ("criticality_features", "critical_when")}


def record(world: World, policy_name: str, seeds: Sequence[int]) -> tuple[NDArray[np.float64], ObservedCriticality]:
    """Criticality at every observation ``policy_name`` acts on, over ``seeds``, and the criticality read."""
    policy = make_policy(policy_name)
    env = gym.make(world.env_id, config={**world.config, **policy.env_overrides})
    settings = criticality_settings(world.env_id)
    features = settings["criticality_features"]
    observed = ObservedCriticality.of(
        env.unwrapped.observation_layout,  # type: ignore[attr-defined]
        (features,) if isinstance(features, str) else tuple(features),
        settings["critical_when"],
    )
    values = []
    try:
        for seed in seeds:
            obs, _ = env.reset(seed=seed)
            task = env.unwrapped.task  # type: ignore[attr-defined]
            policy.reset(task)
            done = False
            while not done:
                values.append(observed.values(np.asarray(obs)[None])[0])
                obs, _, terminated, truncated, _ = env.step(policy.predict(np.asarray(obs)[None], task)[0])
                done = terminated or truncated
    finally:
        env.close()
    return np.array(values), observed


def critical_share(values: NDArray[np.float64], threshold: float, below: bool) -> float:
    """Share of ``values`` that are critical at ``threshold``."""
    return float(np.mean(values <= threshold if below else values >= threshold))


def threshold_for(values: NDArray[np.float64], share: float, below: bool) -> float:
    """The threshold at which ``share`` of ``values`` are critical (a quantile)."""
    return float(np.quantile(values, share if below else 1.0 - share))


def _share(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and 0.0 < value < 1.0):
        raise argparse.ArgumentTypeError(f"expected a share in (0, 1), got {text}")
    return value


def main(argv: list[str] | None = None) -> dict[str, dict[str, Any]]:
    """Run the calibration; return per world and policy the steps, the share per threshold and the threshold at the
    target share."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sea-seeds", type=int, default=50, help="sea: training seeds 0..N-1 (default 50)")
    parser.add_argument("--road-seeds", type=int, default=20, help="road: training seeds 0..N-1 (default 20)")
    parser.add_argument("--target-share", type=_share, default=0.10, help="share of critical steps (default 0.10)")
    parser.add_argument("--worlds", nargs="+", choices=tuple(WORLDS), default=tuple(WORLDS), help="worlds to run")
    args = parser.parse_args(argv)
    n_seeds = {"sea": args.sea_seeds, "road": args.road_seeds}
    for name in args.worlds:
        if not 1 <= n_seeds[name] <= SUITE_SEED_BASE:
            parser.error(
                f"--{name}-seeds: expected 1..{SUITE_SEED_BASE} (seeds from {SUITE_SEED_BASE} on are evaluation seeds)"
            )
    results: dict[str, dict[str, Any]] = {}
    for name in args.worlds:
        world = WORLDS[name]
        settings = criticality_settings(world.env_id)
        print(f"\n{name}: {world.env_id} {dict(world.config)}, training seeds 0..{n_seeds[name] - 1}, {settings}")
        for policy_name in world.policies:
            start = time.perf_counter()
            values, observed = record(world, policy_name, range(n_seeds[name]))
            shares = {t: critical_share(values, t, observed.below) for t in world.thresholds}
            chosen = threshold_for(values, args.target_share, observed.below)
            results[f"{name}/{policy_name}"] = {"steps": len(values), "shares": shares, "threshold": chosen}
            table = "  ".join(f"{t:g}: {100 * s:.1f} %" for t, s in shares.items())
            print(f"  {policy_name:<10} {len(values)} steps, {time.perf_counter() - start:.0f} s")
            print(f"    share of critical steps by threshold: {table}")
            print(
                f"    threshold at {100 * args.target_share:g} % critical: {chosen:.4g} "
                f"(marks {100 * critical_share(values, chosen, observed.below):.1f} %)",
                flush=True,
            )
    return results


if __name__ == "__main__":
    main()
