"""What an EADRL option of stage 2 changes in a trained model: the same weights evaluated two ways.

``--compare pick`` (``critic_arbitration``):

* ``critics' pick``: the policy the model acts with when ``critic_arbitration`` is on (the one of the actor's action
  and the classic actions with the highest twin-critic minimum Q), with the share of the steps at which the pick is
  a classic action and not the actor's;
* ``actor``: the actor's (or the deployed actor's) action alone, as without the option.

``--compare gate`` (``deployment_gate_episodes``):

* ``stage 1's policy``: what ``predict`` deploys while the gate is closed (the frozen copy of stage 1's network on
  the classic states, snapped);
* ``stage 2's policy``: what it deploys while the gate is open.

Both run the same validation episodes (seeds from :data:`~eadrl.evaluation.suites.VALIDATION_SEED_BASE`, never a
suite's), deterministic:

    python scripts/stage_two_policies.py runs/study/eadrl-RoadAdverse-v0/EADRL-arbitrated/seed_{0,1,2,3,4}/model.zip \\
        --env eadrl/RoadAdverse-v0 --config hyperparams/env_configs/road_follow.yaml --episodes 20 --compare pick
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from eadrl.algorithms import EADRL
from eadrl.evaluation.callback import evaluate_episodes
from eadrl.evaluation.compare import load_env_config, make_evaluation_env
from eadrl.evaluation.stability import bootstrap_interval
from eadrl.evaluation.suites import VALIDATION_SEED_BASE


class _CountedPick:
    """The model's ``predict`` with the critics' pick, counting the steps at which it differs from the actor's."""

    def __init__(self, model: EADRL) -> None:
        self.model = model
        self.observation_space, self.action_space = model.observation_space, model.action_space
        self.steps = self.classic_picks = 0

    def predict(self, observation: np.ndarray, *args: Any, **kwargs: Any) -> tuple[np.ndarray, None]:
        model, n = self.model, 1 if np.ndim(observation) == 1 else len(observation)
        actor, _ = model.policy.predict(observation, deterministic=True)
        picked, _ = model.predict(observation, deterministic=True)
        differs = ~np.isclose(np.reshape(picked, (n, -1)), np.reshape(actor, (n, -1))).all(axis=1)
        self.steps += n
        self.classic_picks += int(differs.sum())
        return picked, None


def evaluate_arbitration(model: EADRL, env: Any, seeds: list[int]) -> dict[str, tuple[list[dict[str, Any]], float]]:
    """Episode rows of the two policies (module docstring) on ``seeds``, each with its share of classic picks."""
    if model.stage != 2 or model.classifier is None:
        raise ValueError("the model is in stage 1: the critics' pick acts in stage 2 only")
    arbitration = model.critic_arbitration
    try:
        model.critic_arbitration = True
        counted = _CountedPick(model)
        picks = evaluate_episodes(counted, env, seeds)
        model.critic_arbitration = False
        actor = evaluate_episodes(model, env, seeds)
    finally:
        model.critic_arbitration = arbitration
    return {"critics' pick": (picks, counted.classic_picks / max(counted.steps, 1)), "actor": (actor, 0.0)}


def evaluate_gate(model: EADRL, env: Any, seeds: list[int]) -> dict[str, tuple[list[dict[str, Any]], float]]:
    """Episode rows of stage 1's and stage 2's policies (module docstring) on ``seeds`` (no share: NaN)."""
    if model.stage != 2 or model.deployment_gate_episodes == 0:
        raise ValueError("the model has no deployment gate in stage 2 (deployment_gate_episodes=0, or stage 1)")
    gate_open = model.gate_open
    try:
        model.gate_open = False
        stage_one = evaluate_episodes(model, env, seeds)
        model.gate_open = True
        stage_two = evaluate_episodes(model, env, seeds)
    finally:
        model.gate_open = gate_open
    return {"stage 1's policy": (stage_one, math.nan), "stage 2's policy": (stage_two, math.nan)}


#: ``--compare`` -> the evaluation
COMPARISONS = {"pick": evaluate_arbitration, "gate": evaluate_gate}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", type=Path, nargs="+", help="EADRL model zips in stage 2")
    parser.add_argument("--env", required=True, help="env id, e.g. eadrl/RoadAdverse-v0")
    parser.add_argument("--config", help="env config YAML (as for eadrl compare)")
    parser.add_argument("--episodes", type=int, default=20, help="validation episodes")
    parser.add_argument("--compare", choices=sorted(COMPARISONS), required=True, help="the option whose policies to compare")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    config = load_env_config(args.config, args.env) if args.config else None
    env = make_evaluation_env(args.env, config=config)
    seeds = [VALIDATION_SEED_BASE + k for k in range(args.episodes)]
    print(f"{len(seeds)} episodes from seed {seeds[0]}, deterministic")
    last = "classic picks" if args.compare == "pick" else "deployed at the end"
    print(f"| model | policy | mean return [95 % bootstrap over episodes] | share with a collision | {last} |")
    print("|---|---|---|---|---|")
    try:
        for path in args.models:
            model = EADRL.load(path, device="cpu")
            deployed = "stage 2's policy" if model.gate_open else "stage 1's policy"
            for name, (rows, share) in COMPARISONS[args.compare](model, env, seeds).items():
                returns = np.array([row["return"] for row in rows])
                collisions = np.mean([row["collision"] for row in rows])
                _, low, high = bootstrap_interval(returns, np.mean)
                note = f"{share:.3f}" if args.compare == "pick" else ("yes" if name == deployed else "no")
                print(f"| {path} | {name} | {returns.mean():.1f} [{low:.1f}, {high:.1f}] | {collisions:.2f} | {note} |")
    finally:
        env.close()


if __name__ == "__main__":
    main()
