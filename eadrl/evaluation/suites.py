"""Named, fixed-seed evaluation suites of both worlds.

A suite is a fixed list of episodes: which env (a gymnasium id, or :data:`AIS_PARALLEL` for the EBG encounter
with every vessel controlled), its config, the reset seed and reset options. Every policy of a comparison runs
the same episodes.

Seeds: **training uses seeds 0-999,999** (``eadrl train`` and ``eadrl compare`` refuse others); the suites use
``1,000,000 + k`` (:data:`SUITE_SEED_BASE`) and the evaluation callback of the training-stability protocol uses
``2,000,000 + k`` (:data:`VALIDATION_SEED_BASE`), so no suite episode is ever seen in training or used to pick a
model; EADRL's deployment gate judged on validation episodes uses ``3,000,000 + k`` (:data:`GATE_SEED_BASE`), apart
from both. Where a suite draws its scenario (generated encounters, EBG start perturbations) it draws it from
``numpy.random.default_rng(seed)`` of the episode's own seed.

=======================  ==========================================================================================
suite                    episodes
=======================  ==========================================================================================
``sea-encounters``       100 generated encounters of ``eadrl/SeaEncounter-v0``, round-robin over the generator's
                         families (head-on, crossings from starboard and port, overtaking, multi) and the adverse
                         kinds (a target ignoring COLREGs, a sudden course change, a slow vessel on the path)
``imazu``                the 22 Imazu cases, own ship controlled, targets scripted
``ebg``                  the Singapore EBG encounter with all five vessels controlled, K = 10 starts perturbed by
                         up to ±1 m in north and east and ±0.5° in heading per vessel
``road-highway``         20 episodes of ``eadrl/RoadHighway-v0``
``road-bends``           20 episodes of ``eadrl/RoadBends-v0``
``road-intersections``   20 episodes each: signalised crossing straight, left, right; priority crossing straight
``road-adverse``         20 episodes each of the test road's adverse scenarios (cut-in, hard braking, red-light
                         runner, slow truck on a bend, dense traffic)
=======================  ==========================================================================================
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

#: env name of a suite episode that is not a gymnasium id: the AIS scenario with every vessel controlled
AIS_PARALLEL = "ais-parallel"
#: training seeds are below this; suite seeds start here
SUITE_SEED_BASE = 1_000_000
#: seeds of the evaluation episodes the training-stability protocol runs during training
VALIDATION_SEED_BASE = 2_000_000
#: first seed of the validation episodes on which EADRL's deployment gate is judged (``deployment_gate_validation``)
GATE_SEED_BASE = 3_000_000
#: EBG start perturbation: largest position offset per axis [m] and heading offset [deg]
EBG_POSITION_PERTURBATION_M, EBG_HEADING_PERTURBATION_DEG = 1.0, 0.5
#: episodes per scenario kind of the road suites
ROAD_EPISODES_PER_KIND = 20


@dataclass(frozen=True)
class SuiteEpisode:
    """One episode of a suite.

    :param kind: the stratum it belongs to (encounter family, Imazu case, road scenario), used for stratified
        intervals and per-kind tables
    :param env_id: a gymnasium id or :data:`AIS_PARALLEL`
    :param seed: reset seed
    :param config: config settings of the env
    :param options: reset options
    """

    kind: str
    env_id: str
    seed: int
    config: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Suite:
    """A named list of evaluation episodes of one world (``"sea"`` or ``"road"``)."""

    name: str
    world: str
    description: str
    build: Callable[[int | None], list[SuiteEpisode]]

    def episodes(self, n_episodes: int | None = None) -> list[SuiteEpisode]:
        """The suite's episodes, or its first ``n_episodes`` (the suites are round-robin over their kinds, so a
        short run still covers every kind; ``ebg`` draws ``n_episodes`` perturbed starts)."""
        if n_episodes is not None and n_episodes < 1:
            raise ValueError(f"--episodes must be positive, got {n_episodes}")
        episodes = self.build(n_episodes)
        return episodes if n_episodes is None else episodes[:n_episodes]

    def with_config(self, path: Path) -> Suite:
        """This suite with the settings of the YAML file ``path`` over every episode's env config (checked now,
        per env: ``ValueError`` naming the file and the key)."""
        from eadrl.evaluation.compare import load_env_config

        def build(n_episodes: int | None) -> list[SuiteEpisode]:
            episodes = self.build(n_episodes)
            settings = {env_id: load_env_config(path, env_id) for env_id in {e.env_id for e in episodes}}
            return [replace(e, config={**e.config, **settings[e.env_id]}) for e in episodes]

        build(1)
        return replace(self, description=f"{self.description}, with the settings of {path}", build=build)


def _sea_encounters(n_episodes: int | None) -> list[SuiteEpisode]:
    from eadrl.envs.maritime.generator import ADVERSE_KINDS, ENCOUNTER_KINDS, EncounterGenerator

    families = (*ENCOUNTER_KINDS, *ADVERSE_KINDS)
    generator = EncounterGenerator()
    episodes = []
    for k in range(100):
        kind, seed = families[k % len(families)], SUITE_SEED_BASE + k
        scenario = generator.sample(np.random.default_rng(seed), kind).with_roles("first")
        episodes.append(SuiteEpisode(kind, "eadrl/SeaEncounter-v0", seed, options={"scenario": scenario}))
    return episodes


def _imazu(n_episodes: int | None) -> list[SuiteEpisode]:
    from eadrl.envs.maritime.imazu import IMAZU_CASE_IDS, imazu_scenario

    return [
        SuiteEpisode(
            f"imazu-{case:02d}", "eadrl/SeaImazu-v0", SUITE_SEED_BASE + case, options={"scenario": imazu_scenario(case)}
        )
        for case in IMAZU_CASE_IDS
    ]


def _ebg(n_episodes: int | None) -> list[SuiteEpisode]:
    from eadrl.ais.envs import SINGAPORE_EBG_FILE, replay_of

    n_vessels = len(replay_of(SINGAPORE_EBG_FILE).scenario().controlled_indices)
    episodes = []
    for k in range(10 if n_episodes is None else n_episodes):
        rng = np.random.default_rng(SUITE_SEED_BASE + k)
        position = rng.uniform(-EBG_POSITION_PERTURBATION_M, EBG_POSITION_PERTURBATION_M, (n_vessels, 2))
        heading = np.deg2rad(rng.uniform(-EBG_HEADING_PERTURBATION_DEG, EBG_HEADING_PERTURBATION_DEG, n_vessels))
        perturbation = {"position_m": position, "heading_rad": heading}
        episodes.append(
            SuiteEpisode("ebg", AIS_PARALLEL, SUITE_SEED_BASE + k, {"scenario_file": str(SINGAPORE_EBG_FILE)},
                         {"start_perturbation": perturbation})
        )  # fmt: skip
    return episodes


def _road(
    kinds: tuple[tuple[str, str, Mapping[str, Any], Mapping[str, Any]], ...],
) -> Callable[[int | None], list[SuiteEpisode]]:
    """A road suite: :data:`ROAD_EPISODES_PER_KIND` episodes of every (kind, env id, config, options), round-robin."""

    def build(n_episodes: int | None) -> list[SuiteEpisode]:
        return [
            SuiteEpisode(kind, env_id, SUITE_SEED_BASE + k * len(kinds) + j, config, options)
            for k in range(ROAD_EPISODES_PER_KIND)
            for j, (kind, env_id, config, options) in enumerate(kinds)
        ]

    return build


_ADVERSE = ("cut_in", "hard_braking", "red_light_runner", "slow_truck_bend", "dense")

SUITES: dict[str, Suite] = {
    suite.name: suite
    for suite in (
        Suite("sea-encounters", "sea", "100 generated encounters, 8 families incl. the adverse kinds", _sea_encounters),
        Suite("imazu", "sea", "the 22 Imazu cases, own ship controlled", _imazu),
        Suite("ebg", "sea", "Singapore EBG, all five vessels controlled, 10 perturbed starts", _ebg),
        Suite("road-highway", "road", "20 episodes on the straight three-lane highway",
              _road((("highway", "eadrl/RoadHighway-v0", {}, {}),))),
        Suite("road-bends", "road", "20 episodes on the highway with an S-bend and a curve",
              _road((("bends", "eadrl/RoadBends-v0", {}, {}),))),
        Suite("road-intersections", "road", "20 episodes each: signalised straight, left, right; priority straight",
              _road((("tls-straight", "eadrl/RoadIntersection-v0", {"route": "straight"}, {}),
                     ("tls-left", "eadrl/RoadIntersection-v0", {"route": "left"}, {}),
                     ("tls-right", "eadrl/RoadIntersection-v0", {"route": "right"}, {}),
                     ("priority-straight", "eadrl/RoadPriorityIntersection-v0", {}, {})))),
        Suite("road-adverse", "road", "20 episodes each of the test road's five adverse scenarios",
              _road(tuple((name, "eadrl/RoadAdverse-v0", {}, {"scenario": name}) for name in _ADVERSE))),
    )
}  # fmt: skip


def get_suite(name: str) -> Suite:
    """The suite called ``name``.

    :raises ValueError: unknown name (the message lists the suites)
    """
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; suites: {', '.join(SUITES)}")
    return SUITES[name]
