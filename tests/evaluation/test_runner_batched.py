"""The sea suites run through the batched sea env give exactly the results of one env, episode by episode."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import pandas as pd
import pytest
from stable_baselines3 import TD3

import eadrl  # noqa: F401  (registers the ids)
from eadrl.evaluation.policy import ConstantPolicy, ModelPolicy, Policy, make_policy
from eadrl.evaluation.runner import evaluate_policy, runs_batched
from eadrl.evaluation.suites import get_suite


def _untrained_model() -> ModelPolicy:
    """An untrained TD3 actor on the encounter env: arbitrary but deterministic actions from the observations."""
    model = TD3("MlpPolicy", gym.make("eadrl/SeaEncounter-v0"), policy_kwargs={"net_arch": [32]}, seed=3, device="cpu")
    return ModelPolicy(model, "td3-untrained")


@pytest.mark.parametrize(
    "make", [lambda: make_policy("los"), lambda: ConstantPolicy([0.4, -0.3]), _untrained_model], ids=["los", "const", "model"]
)
def test_batched_suite_results_equal_the_one_env_results(make: Callable[[], Policy]) -> None:
    policy: Policy = make()
    suite = get_suite("sea-encounters")
    assert runs_batched("eadrl/SeaEncounter-v0", {}, policy)
    # 12 episodes in 4 scenes: scenes start new episodes as others end; every family of the suite is in
    one_by_one, steps = evaluate_policy(policy, suite, n_episodes=12, batch_size=1)
    batched, batched_steps = evaluate_policy(policy, suite, n_episodes=12, batch_size=4)
    pd.testing.assert_frame_equal(one_by_one, batched, check_exact=True)
    assert batched_steps == steps


def test_batched_imazu_cases_equal_the_one_env_results() -> None:
    policy, suite = make_policy("los"), get_suite("imazu")
    one_by_one, steps = evaluate_policy(policy, suite, n_episodes=4, batch_size=1)
    batched, batched_steps = evaluate_policy(policy, suite, n_episodes=4, batch_size=3)
    pd.testing.assert_frame_equal(one_by_one, batched, check_exact=True)
    assert batched_steps == steps


def test_policies_that_read_the_simulator_run_one_env_at_a_time() -> None:
    assert not runs_batched("eadrl/SeaEncounter-v0", {}, make_policy("apf"))
    assert not runs_batched("eadrl/SeaMultiVessel-v0", {}, make_policy("los"))  # a joint env: not run_episode's path
    assert not runs_batched("eadrl/SeaAISReplay-v0", {}, make_policy("los"))
