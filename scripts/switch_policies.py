"""What EADRL's switch changes in the deployed policy: a model saved at its switch, evaluated three ways.

* ``stage 1``: the policy stage 1 acts with and is evaluated with (the classic action nearest to the actor's action
  on the stage-1 input: the observation's classic state, or the observation with
  ``function_learning_acts_on="observation"``);
* ``actor``: the actor on the observation, which stage 2 acts with from the switch on;
* ``actor, snapped``: the same actor with its action snapped to the nearest classic action (the switch's change of
  input alone).

Each runs the same validation episodes (seeds from :data:`~eadrl.evaluation.suites.VALIDATION_SEED_BASE`, never a
suite's), deterministic. The model is one saved at the switch, e.g. a run of the study's settings stopped there:

    eadrl compare --algorithms EADRL --env eadrl/RoadAdverse-v0 --config hyperparams/env_configs/road_follow.yaml \\
        --seeds 1 --steps 15000 --hyperparams max_function_learning_steps=15000 --out runs/switch
    python scripts/switch_policies.py runs/switch/eadrl-RoadAdverse-v0/EADRL/seed_1/model.zip \\
        --env eadrl/RoadAdverse-v0 --config hyperparams/env_configs/road_follow.yaml --episodes 20
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from eadrl.algorithms import EADRL
from eadrl.evaluation.callback import evaluate_episodes
from eadrl.evaluation.compare import load_env_config, make_evaluation_env
from eadrl.evaluation.stability import bootstrap_interval
from eadrl.evaluation.suites import VALIDATION_SEED_BASE


class _SnappedActor:
    """The actor on the observation, its action snapped to the nearest classic action (SB3's ``predict``)."""

    def __init__(self, model: EADRL) -> None:
        self.model = model
        self.observation_space, self.action_space = model.observation_space, model.action_space

    def predict(self, observation: np.ndarray, *args: Any, **kwargs: Any) -> tuple[np.ndarray, None]:
        model, classifier = self.model, self.model.classifier
        assert classifier is not None
        actions, _ = model.policy.predict(observation, deterministic=True)
        snapped = classifier.classic_actions(classifier.classify_actions(model.policy.scale_action(actions)))
        return model.policy.unscale_action(snapped), None


def evaluate_at_switch(model: EADRL, env: Any, seeds: list[int]) -> dict[str, list[dict[str, Any]]]:
    """Episode rows of the three policies (see the module docstring) on ``seeds``."""
    if model.switch_step is None or model.classifier is None:
        raise ValueError("the model has not switched: save it at (or after) its switch, see the module docstring")
    switch_step = model.switch_step
    try:
        model.switch_step = None  # stage 1's predict
        stage_one = evaluate_episodes(model, env, seeds)
    finally:
        model.switch_step = switch_step
    return {
        "stage 1": stage_one,
        "actor": evaluate_episodes(model, env, seeds),
        "actor, snapped": evaluate_episodes(_SnappedActor(model), env, seeds),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path, help="an EADRL model zip saved at or after its switch")
    parser.add_argument("--env", required=True, help="env id, e.g. eadrl/RoadAdverse-v0")
    parser.add_argument("--config", help="env config YAML (as for eadrl compare)")
    parser.add_argument("--episodes", type=int, default=20, help="validation episodes")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    model = EADRL.load(args.model, device="cpu")
    config = load_env_config(args.config, args.env) if args.config else None
    env = make_evaluation_env(args.env, config=config)
    seeds = [VALIDATION_SEED_BASE + k for k in range(args.episodes)]
    try:
        results = evaluate_at_switch(model, env, seeds)
    finally:
        env.close()
    print(f"{args.model} (switch at step {model.switch_step}), {len(seeds)} episodes from seed {seeds[0]}:")
    print("| policy | mean return [95 % bootstrap over episodes] | share with a crash | returns |")
    print("|---|---|---|---|")
    for name, rows in results.items():
        returns = np.array([row["return"] for row in rows])
        crashes = np.mean([row["collision"] for row in rows])
        _, low, high = bootstrap_interval(returns, np.mean)
        listed = " ".join(f"{r:.0f}" for r in returns)
        print(f"| {name} | {returns.mean():.1f} [{low:.1f}, {high:.1f}] | {crashes:.2f} | {listed} |")


if __name__ == "__main__":
    main()
