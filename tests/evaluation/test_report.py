"""``eadrl report``: figures and one self-contained page from synthetic training and evaluation folders."""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from eadrl.evaluation.report import (
    across_seeds,
    build_report,
    closest_approach_episode,
    find_inputs,
    loss_samples,
    step_bins,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
ENV = "eadrl/SeaEncounter-v0"
FIGURES = {
    "reward_bands_eadrl_SeaEncounter-v0.png",
    "losses_by_stage_eadrl_SeaEncounter-v0.png",
    "sea_speeds_los_sea-encounters.png",
    "sea_headings_los_sea-encounters.png",
    "sea_distances_los_sea-encounters.png",
    "sea_trajectory_errors_sea-encounters.png",
    "road_metrics_road-highway.png",
    "road_metrics_road-adverse.png",
    "road_crash_rates_road-adverse.png",
}


def _write_json(path: Path, data: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))


def eval_return(algorithm: str, seed: int, step: int, episode: int) -> float:
    """Evaluation return of the fixtures: rises 5 per 100 steps; DRL 50 lower; seed 1 10 lower; episode 1 20 higher."""
    return -(200.0 - step / 20.0) - (50.0 if algorithm == "DRL" else 0.0) - 10.0 * seed + 20.0 * episode


def write_training_run(
    root: Path, algorithm: str, seed: int, *, progress: bool = True, done: bool = True, episodes: bool = True
) -> Path:
    """A run folder ``root/<env>/<algorithm>/seed_<seed>`` as ``eadrl compare`` writes it: evaluations at steps 1000
    and 2000 (2 episodes each), training episodes every 200 steps, SB3 progress rows at 500..2000 (EADRL: stage 1
    up to 1000, switch at 1200)."""
    run = root / ENV / algorithm / f"seed_{seed}"
    _write_json(
        run / "job.json",
        {
            "algorithm": algorithm,
            "env": ENV,
            "seed": seed,
            "steps": 2000,
            "hyperparams": {},
            "eval_every": 1000,
            "eval_seeds": [2_000_000, 2_000_001],
        },
    )
    stage = 2 if algorithm == "EADRL" else None
    rows = [
        {
            "step": step,
            "episode": e,
            "seed": 2_000_000 + e,
            "return": eval_return(algorithm, seed, step, e),
            "length_steps": 300,
            "success": float(e),
            "collision": 0.0,
            "stage": stage,
        }
        for step in (1000, 2000)
        for e in (0, 1)
    ]
    pd.DataFrame(rows).to_csv(run / "evaluations.csv", index=False)
    if episodes:
        steps = np.arange(200, 2001, 200)
        pd.DataFrame(
            {"step": steps, "return": -300.0 + steps / 10.0, "length_steps": 200, "success": 0.0, "collision": 0.0}
        ).to_csv(run / "training_episodes.csv", index=False)
    if progress:
        table: dict[str, list[float]] = {
            "time/total_timesteps": [500, 1000, 1500, 2000],
            "train/critic_loss": [4.0, 2.0, 1.5, 1.0],
            "train/actor_loss": [-1.0, -2.0, -3.0, -4.0],
        }
        if algorithm == "EADRL":
            nan = math.nan
            table |= {
                "function_learning/critic_loss": [4.0, 2.0, nan, nan],
                "optimisation_learning/critic_loss": [nan, nan, 1.5, 1.0],
                "function_learning/actor_loss": [-1.0, -2.0, nan, nan],
                "optimisation_learning/actor_loss": [nan, nan, -3.0, -4.0],
                "eadrl/stage": [1, 1, 2, 2],
                "eadrl/switch_step": [nan, nan, 1200, 1200],
            }
        pd.DataFrame(table).to_csv(run / "progress.csv", index=False)
    if done:
        _write_json(run / "done.json", {"steps": 2000, "wall_s": 12.5})
    return run


def write_sea_evaluation(root: Path, policy: str, *, steps: bool = True) -> Path:
    """A sea evaluation folder: 2 episodes of 2 vessels sailing north side by side, 100 m per 10 s; the east gap
    is 80, 50, 60 m in episode 0 and 90, 30, 40 m in episode 1 (closest approach 30 m in episode 1)."""
    folder = root / f"sea_{policy}"
    _write_json(
        folder / "metrics.json",
        {
            "suite": "sea-encounters",
            "world": "sea",
            "policy": policy,
            "n_episodes": 2,
            "aggregates": {
                "arrived": {"mean": 0.75, "low": 0.5, "high": 1.0},
                "trajectory_length_error_m": {"mean": 123.456, "low": 100.0, "high": 150.0},
            },
            "by_kind": {},
        },
    )
    pd.DataFrame(
        [
            {
                "suite": "sea-encounters",
                "policy": policy,
                "episode": e,
                "kind": kind,
                "seed": e,
                "agent": f"vessel_{a}",
                "return": -10.0,
                "length_steps": 3,
                "termination_reason": "arrived",
                "arrived": True,
                "collision": False,
                "grounding": False,
                "domain_violation": False,
                "min_distance_lengths": 0.5,
                "colregs_violations": 0,
                "trajectory_length_error_m": 10.0 * (e + 1) + a,
                "cross_track_rms_m": 1.0,
                "heading_rate_rms_deg_s": 0.1,
                "time_to_arrive_s": 20.0,
            }
            for e, kind in ((0, "head-on"), (1, "crossing"))
            for a in (0, 1)
        ]
    ).to_csv(folder / "episodes.csv", index=False)
    if steps:
        gaps = {0: [80.0, 50.0, 60.0], 1: [90.0, 30.0, 40.0]}
        rows = [
            {
                "episode": e,
                "step": k,
                "time_s": 10.0 * k,
                "agent": f"vessel_{a}",
                "x_m": 100.0 * k,
                "y_m": a * gaps[e][k],
                "heading_rad": [6.2, 0.1, 0.2][k],
                "speed_m_s": 10.0,
                "reward": -1.0,
                "cross_track_m": 0.0,
                "min_distance_m": 30.0,
                "along_track_angle_error_rad": 0.0,
                "yaw_rate_rad_s": 0.0,
            }
            for e in (0, 1)
            for a in (0, 1)
            for k in range(3)
        ]
        pd.DataFrame(rows).to_csv(folder / "steps.csv", index=False)
    return folder


def write_road_evaluation(root: Path, suite: str, policy: str, crash_types: list[str]) -> Path:
    """A road evaluation folder, one car per episode, an episode per entry of ``crash_types`` ('' = no crash)."""
    folder = root / f"{suite}_{policy}"
    n = len(crash_types)
    by_kind = {
        "cut-in": {"crash": {"mean": 0.5, "low": 0.25, "high": 0.75}},
        "hard-brake": {"crash": {"mean": 0.25, "low": 0.0, "high": 0.5}},
    }
    _write_json(
        folder / "metrics.json",
        {
            "suite": suite,
            "world": "road",
            "policy": policy,
            "n_episodes": n,
            "aggregates": {
                "crash": {"mean": crash_types.count("rear-end") / n, "low": 0.0, "high": 0.9},
                "mean_speed_m_s": {"mean": 27.5, "low": 26.0, "high": 29.0},
            },
            "by_kind": by_kind if suite == "road-adverse" else {},
        },
    )
    pd.DataFrame(
        [
            {
                "suite": suite,
                "policy": policy,
                "episode": e,
                "kind": ["cut-in", "hard-brake"][e % 2],
                "seed": e,
                "agent": "ego",
                "return": 1.0,
                "length_steps": 100,
                "termination_reason": "crash" if kind else "arrived",
                "arrived": not kind,
                "crash": bool(kind),
                "crash_type": kind,
                "off_road": False,
                "ttc_exposure_s": 0.5 * e,
                "min_gap_m": 5.0 + e if e else math.inf,
                "lateral_error_rms_m": 0.1 * e,
                "mean_speed_m_s": 25.0 + e,
                "yaw_rate_rms_rad_s": 0.01 * e,
                "jerk_rms_m_s3": 0.2 * e,
            }
            for e, kind in enumerate(crash_types)
        ]
    ).to_csv(folder / "episodes.csv", index=False)
    return folder


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """The report of 2 algorithms x 2 seeds, two sea policies (one without traces) and three road evaluations."""
    root = tmp_path_factory.mktemp("inputs")
    compare = root / "compare"
    for algorithm in ("EADRL", "DRL"):
        for seed in (0, 1):
            write_training_run(compare, algorithm, seed, done=(algorithm, seed) != ("DRL", 1))
    _write_json(
        compare / ENV / "stability.json",
        {
            "env": "eadrl/SeaEncounter-v0",
            "baseline": {"policy": "los", "mean_return": 78.25},
            "algorithms": {
                "EADRL": {
                    "n_runs": 2,
                    "per_run": {"final": {"mean": 2.132, "low": 1.5, "high": 2.9}},
                    "paper_training_return_std": -90.0,
                    "collapses": {"total": 1, "runs_with_collapse": 1},
                },
                "DRL": {
                    "n_runs": 2,
                    "per_run": {"final": {"mean": 10.94, "low": 8.0, "high": 14.0}},
                    "paper_training_return_std": -145.0,
                    "collapses": {"total": 3, "runs_with_collapse": 2},
                },
            },
        },
    )
    evaluations = root / "evaluations"
    sea = write_sea_evaluation(evaluations, "los")
    write_sea_evaluation(evaluations, "apf", steps=False)
    write_road_evaluation(evaluations, "road-highway", "idm<&>", ["", "", ""])
    write_road_evaluation(evaluations, "road-adverse", "idm", ["rear-end", "", "sideswipe", ""])
    write_road_evaluation(evaluations, "road-adverse", "EADRL", ["", "", "", "rear-end"])
    out = root / "report"
    page = build_report([compare, sea, evaluations], out, progress=False)
    assert page == out / "index.html"
    return out, page.read_text(encoding="utf-8")


def test_every_figure_is_a_png_embedded_in_the_page(report: tuple[Path, str]) -> None:
    out, page = report
    assert {p.name for p in out.glob("*.png")} == FIGURES
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE)
        assert f'src="data:image/png;base64,{base64.b64encode(data).decode("ascii")}"' in page
    assert page.count("data:image/png;base64,") == len(FIGURES)


def test_the_page_is_self_contained_and_escaped(report: tuple[Path, str]) -> None:
    _, page = report
    for forbidden in ("http://", "https://", "<script", "<link", 'src="/', 'src="file'):
        assert forbidden not in page
    assert "idm&lt;&amp;&gt;" in page
    assert "idm<&>" not in page


def test_the_tables_show_the_metrics_and_runs(report: tuple[Path, str]) -> None:
    _, page = report
    # aggregates of metrics.json as mean [low, high], 4 significant digits
    assert "<td>0.75 [0.5, 1]</td>" in page
    assert "<td>123.5 [100, 150]</td>" in page
    assert "<td>27.5 [26, 29]</td>" in page
    # stability.json: metric dicts and plain numbers
    assert "<td>2.132 [1.5, 2.9]</td>" in page
    assert "<td>10.94 [8, 14]</td>" in page
    assert "<td>-145</td>" in page
    assert "<td>collapses (total / runs with one)</td><td>3 / 2</td><td>1 / 1</td>" in page
    assert "best classical baseline los: 78.25" in page
    tables = (report[0] / "tables.md").read_text()
    assert "| `idm` | 4 |" in tables and "| collapses (total / runs with one) | 3 / 2 | 1 / 1 |" in tables
    # training runs: EADRL seed 0's last evaluation (step 2000) returned -100 and -80; DRL seed 1 -160 and -140
    assert (
        "<tr><td>EADRL</td><td>0</td><td>2000</td><td>yes (2000 steps, 12.5 s)</td><td>2000</td><td>-90</td><td>1200</td></tr>"
        in page
    )
    assert "<tr><td>DRL</td><td>1</td><td>2000</td><td>no</td><td>2000</td><td>-150</td><td>n/a</td></tr>" in page


def test_sea_traces_show_the_closest_approach_episode(tmp_path: Path) -> None:
    steps = pd.read_csv(write_sea_evaluation(tmp_path, "los") / "steps.csv")
    assert closest_approach_episode(steps) == (1, 30.0)
    one_vessel = steps[steps["agent"] == "vessel_0"]
    assert closest_approach_episode(one_vessel) == (0, None)


def test_across_seeds_averages_episodes_then_seeds() -> None:
    samples = pd.DataFrame({"seed": [0, 0, 1, 0], "x": [1000, 1000, 1000, 2000], "value": [-100.0, -80.0, -70.0, -50.0]})
    stats = across_seeds(samples)
    # step 1000: seed means -90 and -70 -> mean -80, std sqrt(((-10)^2 + 10^2) / 1); step 2000: one seed, no spread
    assert stats.loc[1000, "mean"] == pytest.approx(-80.0)
    assert stats.loc[1000, "std"] == pytest.approx(math.sqrt(200.0))
    assert stats.loc[2000, ["mean", "std", "n_seeds"]].to_numpy().tolist() == [-50.0, 0.0, 1]


def test_step_bins_are_equal_and_close_the_last_bin() -> None:
    assert step_bins(np.array([0, 499, 500, 1000]), 1000, n_bins=2).tolist() == [250.0, 250.0, 750.0, 750.0]


def test_losses_follow_eadrl_stages_and_the_plain_column_otherwise(tmp_path: Path) -> None:
    runs, _ = find_inputs([write_training_run(tmp_path, "EADRL", 0), write_training_run(tmp_path, "DRL", 0)])
    critic = loss_samples(runs, "critic")
    bins = step_bins(np.array([500, 1000, 1500, 2000]), 2000)
    eadrl = critic[critic["algorithm"] == "EADRL"]
    assert eadrl.groupby("stage")["x"].apply(list).to_dict() == {1: list(bins[:2]), 2: list(bins[2:])}
    drl = critic[critic["algorithm"] == "DRL"]
    assert set(drl["stage"]) == {0}
    assert drl["value"].tolist() == [4.0, 2.0, 1.5, 1.0]


def test_missing_optional_data_is_skipped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = write_training_run(tmp_path / "in", "EADRL", 0, progress=False, done=False, episodes=False)
    sea = write_sea_evaluation(tmp_path / "in", "apf", steps=False)
    (sea / "episodes.csv").unlink()
    page = build_report([run, sea], tmp_path / "out", progress=True).read_text(encoding="utf-8")
    assert [p.name for p in (tmp_path / "out").glob("*.png")] == ["reward_bands_eadrl_SeaEncounter-v0.png"]
    assert "1/1" in capsys.readouterr().err
    assert "<td>no</td>" in page
    assert "<td>0.75 [0.5, 1]</td>" in page


def test_bad_folders_raise_naming_the_folder(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match=f"{empty}.*job.json.*metrics.json"):
        build_report([empty], tmp_path / "out")
    missing = tmp_path / "missing"
    with pytest.raises(ValueError, match=f"{missing} is not a folder"):
        build_report([missing], tmp_path / "out")
    with pytest.raises(ValueError, match="at least one folder"):
        build_report([], tmp_path / "out")


def test_bad_metadata_raises(tmp_path: Path) -> None:
    air = write_sea_evaluation(tmp_path / "air", "los", steps=False)
    _write_json(air / "metrics.json", {"suite": "s", "world": "air", "policy": "los", "n_episodes": 2, "aggregates": {}})
    with pytest.raises(ValueError, match=r"metrics.json: world must be one of \('sea', 'road'\), got 'air'"):
        find_inputs([air])
    twice = tmp_path / "twice"
    write_sea_evaluation(twice / "a", "los", steps=False)
    write_sea_evaluation(twice / "b", "los", steps=False)
    with pytest.raises(ValueError, match=r"two evaluations of \(suite, policy\) \('sea-encounters', 'los'\)"):
        find_inputs([twice])
    run = write_training_run(tmp_path / "runs", "DRL", 0)
    _write_json(run / "job.json", {"algorithm": "DRL"})
    with pytest.raises(ValueError, match=r"job\.json: missing env, seed, steps"):
        find_inputs([run])
    run = write_training_run(tmp_path / "columns", "DRL", 0)
    pd.read_csv(run / "evaluations.csv").drop(columns="return").to_csv(run / "evaluations.csv", index=False)
    with pytest.raises(ValueError, match=r"evaluations\.csv: missing columns return"):
        find_inputs([run])


def test_a_labelled_variant_is_its_own_algorithm(tmp_path: Path) -> None:
    plain = write_training_run(tmp_path, "EADRL", 0)
    variant = write_training_run(tmp_path, "EADRL-no-classic-share", 0)
    job = json.loads((variant / "job.json").read_text())
    _write_json(variant / "job.json", {**job, "algorithm": "EADRL", "label": "EADRL-no-classic-share"})
    runs, _ = find_inputs([plain, variant])
    assert sorted(r.algorithm for r in runs) == ["EADRL", "EADRL-no-classic-share"]


def test_up_to_twenty_algorithms_get_distinct_colours() -> None:
    from eadrl.evaluation.report import _colours

    assert _colours(["TD3", "EADRL"]) == {"EADRL": "C0", "TD3": "C1"}  # the default cycle, as before
    names = [f"algorithm-{k:02d}" for k in range(20)]
    assert len(set(_colours(names).values())) == 20
