"""The command line: the demo and the replay write their outputs; bad arguments give clear errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest

from eadrl.cli import main


def test_demo_writes_pictures_and_traces(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--out", str(tmp_path), "--seed", "1", "--vessels", "3"]) == 0
    for name in ("trajectories.png", "closest_approach.png", "steps.csv", "episodes.csv"):
        assert (tmp_path / name).stat().st_size > 0
    episodes = pd.read_csv(tmp_path / "episodes.csv")
    assert sorted(episodes["agent"]) == ["vessel_0", "vessel_1", "vessel_2"]
    assert "closest approach" in capsys.readouterr().out


def test_demo_writes_a_video_of_the_episode(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image, ImageSequence

    from eadrl.video import frame_indices

    video = tmp_path / "videos" / "demo.gif"
    argv = ["demo", "--out", str(tmp_path / "out"), "--seed", "1", "--vessels", "2", "--video", str(video)]
    assert main([*argv, "--video-every", "40"]) == 0
    n_frames = len(frame_indices(int(pd.read_csv(tmp_path / "out" / "steps.csv")["step"].max()) + 1, 40))
    with Image.open(video) as gif:
        assert sum(1 for _ in ImageSequence.Iterator(gif)) == n_frames and gif.size == (640, 640)
    out = capsys.readouterr().out
    assert f"video: {n_frames} frames of 640x640 px, {video}" in out and str(video) in out.splitlines()[-1]


def test_replay_writes_a_video_with_the_replayed_vessels(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image, ImageSequence

    from eadrl.video import frame_indices
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), GOOD)  # alpha controlled, two replayed
    argv = ["replay", "--model", "los", "--scenario", str(scenario), "--out", str(tmp_path / "out")]
    assert main([*argv, "--video", str(tmp_path / "replay.mp4"), "--video-every", "4"]) == 0  # .mp4: the GIF beside it
    n_frames = len(frame_indices(int(pd.read_csv(tmp_path / "out" / "steps.csv")["step"].max()) + 1, 4))
    assert n_frames == 4  # steps 0, 4, 8 and the last, 10
    with Image.open(tmp_path / "replay.gif") as gif:
        assert sum(1 for _ in ImageSequence.Iterator(gif)) == n_frames and gif.size == (640, 640)
    assert f"video: {n_frames} frames of 640x640 px, {tmp_path / 'replay.gif'}" in capsys.readouterr().out


def test_replay_with_los_reports_the_recorded_danger(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import torch

    torch.set_num_threads(2)
    assert main(["replay", "--model", "los", "--suite-episodes", "2", "--quiet", "--out", str(tmp_path)]) == 0
    assert torch.get_num_threads() == 1  # --threads 1 by default: the same result on any machine
    out = capsys.readouterr().out
    # Hull centres (the AIS antennas of IntV1 and IntV3 are 58 m aft of midship): 1.25 L; 237 m = 1.30 L antenna to antenna.
    assert "as recorded: closest approach 230 m = 1.25 L (IntV1-IntV3" in out
    steps = pd.read_csv(tmp_path / "steps.csv")
    assert set(steps["agent"]) == {"IntV1", "IntV2", "IntV3", "IntV4", "IntV5"}
    assert (tmp_path / "timeseries.png").stat().st_size > 0
    # The ebg suite's perturbed starts: closest approach and arrivals per start, their median and range.
    suite = json.loads((tmp_path / "ebg_suite.json").read_text())
    assert suite["suite"] == "ebg" and suite["policy"] == "los" and suite["n_episodes"] == 2 and suite["n_vessels"] == 5
    closest = [start["closest_m"] for start in suite["episodes"]]
    assert suite["closest_approach_m"] == {"median": sum(closest) / 2, "min": min(closest), "max": max(closest)}
    assert [start["seed"] for start in suite["episodes"]] == [1_000_000, 1_000_001]
    assert all(0 <= start["arrived"] <= 5 for start in suite["episodes"])
    assert len(pd.read_csv(tmp_path / "ebg_suite_episodes.csv")) == 10
    c = suite["closest_approach_m"]
    assert f"ebg suite, 2 perturbed starts: closest approach median {c['median']:.0f} m" in out
    assert f"range {c['min']:.0f}-{c['max']:.0f} m" in out and "arrived per start median" in out


def test_replay_refuses_a_model_of_another_observation_size(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from eadrl.ais.envs import AISParallelEnv
    from tests.evaluation.test_runner import save_tiny_model

    layout = AISParallelEnv().task.layout
    model = save_tiny_model(tmp_path / "old_run", len(layout) + 4)
    (model.parent / "command.txt").write_text("eadrl train --env sea-parallel --steps 100 --out old_run\n")
    assert main(["replay", "--model", str(model), "--out", str(tmp_path / "replay")]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"eadrl replay: {model} does not fit this env")  # one line
    assert f"the model reads observations of {len(layout) + 4} entries, the env now gives {len(layout)}" in lines[0]
    assert ", ".join(layout.names) in lines[0]
    assert "Retrain the model on the current task: eadrl train --env sea-parallel --steps 100 --out old_run" in lines[0]
    assert not (tmp_path / "replay").exists()  # refused before anything ran or was written


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["demo", "--vessels", "1"], "argument --vessels: expected a number of vessels in 2..50, got 1"),
        (["demo", "--seed", "-1"], "argument --seed: expected an integer >= 0, got -1"),
        (["train", "--env", "eadrl/SeaEncounter-v0", "--steps", "0", "--out", "x"], "--steps: expected a positive integer"),
        (["replay", "--algorithm", "PPO"], "invalid choice: 'PPO'"),
        (["replay", "--suite-episodes", "-1"], "expected an integer >= 0, got -1"),
        (["replay", "--threads", "0"], "expected a positive integer, got 0"),
        (["evaluate", "--policy", "los", "--suite", "ebg", "--out", "x", "--threads", "0"], "a positive integer, got 0"),
        (["replay", "--seed", "1.5"], "argument --seed: expected an integer >= 0, got '1.5'"),
        (["demo", "--video", "demo.png"], "argument --video: expected a .gif or .mp4 file, got 'demo.png'"),
        (["replay", "--video", "x.gif", "--video-every", "0"], "argument --video-every: expected a positive integer, got 0"),
        *[
            (["train", "--env", "sea-parallel", "--steps", "9", "--out", "x", *option], message)
            for option, message in [
                (["--net-arch", "64", "-3"], "argument --net-arch: expected a positive integer, got -3"),
                (["--threads", "0"], "argument --threads: expected a positive integer, got 0"),
                (["--gradient-steps", "-2"], "argument --gradient-steps: expected a positive integer, got -2"),
                (["--batch-size", "0"], "argument --batch-size: expected a positive integer, got 0"),
                (["--learning-starts", "-1"], "argument --learning-starts: expected an integer >= 0, got -1"),
                (["--vessels", "51"], "argument --vessels: expected a number of vessels in 2..50, got 51"),
                (["--noise-std", "-0.1"], "argument --noise-std: expected a finite std in [0, 1]"),
                (["--noise-std", "nan"], "argument --noise-std: expected a finite std in [0, 1]"),
                (["--noise-std", "inf"], "argument --noise-std: expected a finite std in [0, 1]"),
            ]
        ],
        (["compare", "--algorithms", "TD3", "--env", "x", "--seeds", "0", "--steps", "-5", "--out", "x"],
         "argument --steps: expected a positive integer, got -5"),
        (["compare", "--algorithms", "TD3", "--env", "x", "--seeds", "0", "--steps", "9", "--out", "x", "--vessels", "0"],
         "argument --vessels: expected a number of vessels in 2..50, got 0"),
        (["evaluate", "--policy", "los", "--suite", "imazu", "--seed", "-3", "--out", "x"],
         "argument --seed: expected an integer >= 0, got -3"),
    ],
)  # fmt: skip
def test_bad_arguments_exit_with_a_message(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("command", ["demo", "train", "replay", "evaluate", "compare", "report"])
def test_out_naming_a_file_is_refused(command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    taken = tmp_path / "taken.txt"
    taken.write_text("not a folder\n")
    required = {
        "train": ["--env", "sea-parallel", "--steps", "9"],
        "evaluate": ["--policy", "los", "--suite", "imazu"],
        "compare": ["--algorithms", "TD3", "--env", "Pendulum-v1", "--seeds", "0", "--steps", "9"],
        "report": [str(tmp_path)],
    }
    for out in (taken, taken / "inside"):
        with pytest.raises(SystemExit) as exit_info:
            main([command, *required.get(command, []), "--out", str(out)])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert f"argument --out: expected an output folder, got {out} ({taken} is a file)" in err
    assert taken.read_text() == "not a folder\n"


def test_unknown_training_env_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--env", "eadrl/SeaEncountr-v0", "--steps", "10", "--out", str(tmp_path)]) == 2
    assert "--env: unknown env 'eadrl/SeaEncountr-v0'" in capsys.readouterr().err


def test_missing_model_or_scenario_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["replay", "--model", str(tmp_path / "none.zip"), "--out", str(tmp_path)]) == 2
    assert "no saved model at" in capsys.readouterr().err
    assert main(["replay", "--model", "los", "--scenario", str(tmp_path / "none.yaml"), "--out", str(tmp_path)]) == 2
    assert "expected an existing scenario file" in capsys.readouterr().err


def test_main_job_replays_the_ebg_with_the_bundled_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["replay", "--suite-episodes", "1", "--quiet", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "policy bundled EADRL model" in out and "ebg suite, 1 perturbed start: closest approach median" in out
    episodes = pd.read_csv(tmp_path / "episodes.csv")
    assert len(episodes) == 5 and set(episodes["termination_reason"]) <= {
        "arrived",
        "timeout",
        "collision",
        "off_path",
        "missed_destination",
    }
    assert json.loads((tmp_path / "ebg_suite.json").read_text())["policy"] == "EADRL:models/eadrl_singapore_ebg.zip"


def test_train_writes_a_run_folder_that_replay_loads(tmp_path: Path) -> None:
    run = tmp_path / "run"
    argv = ["train", "--env", "sea-parallel", "--steps", "100", "--learning-starts", "50", "--net-arch", "8", "--quiet"]
    argv += ["--out", str(run)]
    assert main(argv) == 0
    assert (run / "model.zip").is_file() and "sea-parallel" in (run / "command.txt").read_text()
    replay = ["replay", "--model", str(run / "model.zip"), "--suite-episodes", "0", "--out", str(tmp_path / "replay")]
    assert main(replay) == 0
    assert len(pd.read_csv(tmp_path / "replay" / "episodes.csv")) == 5
    assert not (tmp_path / "replay" / "ebg_suite.json").exists()


def test_train_takes_algorithm_settings_by_hyperparams(tmp_path: Path) -> None:
    from eadrl.algorithms.eadrl import EADRL

    run = tmp_path / "run"
    argv = ["train", "--env", "Pendulum-v1", "--steps", "60", "--learning-starts", "50", "--net-arch", "8", "--quiet"]
    argv += [
        "--out",
        str(run),
        "--hyperparams",
        "final_regression_weight=0.25",
        "min_function_learning_steps=0",
        "max_function_learning_steps=40",
    ]
    assert main(argv) == 0
    model = EADRL.load(run / "model.zip")
    assert model.final_regression_weight == 0.25 and model.switch_step == 40
    assert json.loads((run / "args.json").read_text())["hyperparams"] == argv[-3:]


def test_evaluate_writes_rows_aggregates_and_a_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import torch

    torch.set_num_threads(2)
    out = tmp_path / "los"
    assert main(["evaluate", "--policy", "los", "--suite", "imazu", "--episodes", "3", "--out", str(out), "--quiet"]) == 0
    assert torch.get_num_threads() == 1  # --threads 1 by default: a model's rows the same on any machine
    episodes = pd.read_csv(out / "episodes.csv")
    assert list(episodes["kind"]) == ["imazu-01", "imazu-02", "imazu-03"] and set(episodes["policy"]) == {"los"}
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["suite"] == "imazu" and metrics["n_episodes"] == 3 and metrics["seeds"] == [1_000_001, 1_000_002, 1_000_003]
    arrived = metrics["aggregates"]["arrived"]
    assert arrived["mean"] == pytest.approx(episodes["arrived"].mean()) and arrived["low"] <= arrived["high"]
    assert "data:image/png;base64," in (out / "index.html").read_text()
    printed = capsys.readouterr().out
    assert "los on imazu: 3 episodes" in printed and "arrived" in printed


def test_compare_trains_every_job_once_and_report_draws_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cmp"
    argv = ["compare", "--algorithms", "EADRL", "TD3", "--env", "Pendulum-v1", "--seeds", "3", "--steps", "300"]
    argv += ["--out", str(out), "--workers", "2", "--quiet", "--hyperparams", "learning_starts=100", "eval_every=100"]
    argv += ["eval_episodes=1", "min_function_learning_steps=100", "max_function_learning_steps=200"]
    assert main(argv) == 0
    runs = out / "Pendulum-v1"
    evaluations = pd.read_csv(runs / "EADRL" / "seed_3" / "evaluations.csv")
    assert list(evaluations["step"]) == [0, 100, 200, 300] and list(evaluations["seed"].unique()) == [2_000_000]
    assert set(evaluations["stage"]) == {1, 2}
    job = json.loads((runs / "TD3" / "seed_3" / "job.json").read_text())
    assert job["hyperparams"]["learning_starts"] == 100 and "max_function_learning_steps" not in job["hyperparams"]
    stability = json.loads((runs / "stability.json").read_text())
    assert set(stability["algorithms"]) == {"EADRL", "TD3"} and stability["baseline"] is None
    done = (runs / "TD3" / "seed_3" / "done.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(argv) == 0  # nothing left to train: the finished jobs are not rerun
    assert "2 finished before" in capsys.readouterr().out
    assert (runs / "TD3" / "seed_3" / "done.json").stat().st_mtime_ns == done
    assert main(["report", str(out), "--out", str(tmp_path / "report"), "--quiet"]) == 0
    page = (tmp_path / "report" / "index.html").read_text()
    assert "data:image/png;base64," in page
    assert "stability across seeds" in page and (tmp_path / "report" / "reward_bands_Pendulum-v1.png").is_file()


def test_compare_on_a_local_ray(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'eadrl[ray]')")
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    except Exception as error:
        pytest.skip(f"Ray could not start here: {error}")
    try:
        argv = ["compare", "--algorithms", "TD3", "--env", "Pendulum-v1", "--seeds", "0", "--steps", "200"]
        argv += ["--out", str(tmp_path), "--backend", "ray", "--quiet", "--hyperparams", "learning_starts=100"]
        argv += ["eval_every=100", "eval_episodes=1"]
        assert main(argv) == 0
    finally:
        ray.shutdown()
    done = json.loads((tmp_path / "Pendulum-v1" / "TD3" / "seed_0" / "done.json").read_text())
    assert done["steps"] == 200 and done["seed"] == 0
    assert len(pd.read_csv(tmp_path / "Pendulum-v1" / "TD3" / "seed_0" / "evaluations.csv")) == 3  # steps 0, 100, 200


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["evaluate", "--policy", "los", "--suite", "sea", "--out", "x"], "invalid choice: 'sea'"),
        (["evaluate", "--policy", "los", "--suite", "imazu", "--episodes", "0", "--out", "x"], "expected a positive integer"),
        (["compare", "--algorithms", "PPO", "--env", "Pendulum-v1", "--seeds", "0", "--steps", "9", "--out", "x"],
         "invalid choice: 'PPO'"),
        (["train", "--env", "Pendulum-v1", "--steps", "9", "--seed", "1000000", "--out", "x"], "a training seed in 0-999999"),
    ],
)  # fmt: skip
def test_bad_measuring_arguments_exit_with_a_message(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["evaluate", "--policy", "sumo", "--suite", "imazu", "--out", "x"], "that policy drives the road; suite imazu"),
        (["evaluate", "--policy", "lqr", "--suite", "imazu", "--out", "x"], "not a saved model (.zip), a classical policy"),
        (["compare", "--algorithms", "TD3", "--env", "Pendulum-v1", "--seeds", "5-2", "--steps", "9", "--out", "x"],
         "--seeds: range '5-2' runs backwards"),
        (["compare", "--algorithms", "TD3", "--env", "Pendulum-v1", "--seeds", "0-1000000", "--steps", "9", "--out", "x"],
         "training seeds are below 1,000,000"),
        (["compare", "--algorithms", "TD3", "--env", "CartPole-v1", "--seeds", "0", "--steps", "9", "--out", "x"],
         "no settings for env 'CartPole-v1'"),
        (["compare", "--algorithms", "TD3", "--env", "Pendulum-v1", "--seeds", "0", "--steps", "9", "--out", "x",
          "--hyperparams", "learning_rat=1"], "no algorithm of ['TD3'] takes ['learning_rat']"),
        (["train", "--env", "Pendulum-v1", "--steps", "9", "--out", "x", "--hyperparams", "final_regresion_weight=0.2"],
         "--hyperparams: EADRL takes no ['final_regresion_weight']"),
        (["train", "--env", "Pendulum-v1", "--steps", "9", "--out", "x", "--hyperparams", "batch_size=8"],
         "--hyperparams: give ['batch_size'] by their own options"),
        (["train", "--env", "Pendulum-v1", "--steps", "9", "--out", "x", "--hyperparams", "final_regression_weight"],
         "--hyperparams: expected KEY=VALUE"),
        (["report", "nowhere", "--out", "x"], "nowhere"),
    ],
)  # fmt: skip
def test_bad_measuring_inputs_give_one_clear_line(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_replay_of_another_scenario_skips_the_ebg_suite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    text = GOOD.replace("role: replayed", "role: controlled")  # two controlled vessels: a closest approach to report
    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), text)
    assert main(["replay", "--model", "los", "--scenario", str(scenario), "--out", str(tmp_path / "out")]) == 0
    assert "ebg suite: not run (--scenario is not the Singapore EBG file" in capsys.readouterr().out
    assert not (tmp_path / "out" / "ebg_suite.json").exists()


def test_replay_with_one_controlled_vessel_covers_the_replayed_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), GOOD)  # alpha controlled, two replayed
    assert main(["replay", "--model", "los", "--scenario", str(scenario), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "trajectories.png").is_file() and (tmp_path / "out" / "timeseries.png").is_file()
    out = capsys.readouterr().out
    assert "(1 of its 3 vessels controlled)" in out
    assert "every pair of the 3 vessels at the replay's steps, the 2 not controlled on their AIS tracks:" in out
    # The two replayed vessels are closest, as recorded and in the replay alike: the same pairs at the same times.
    recorded = re.search(r"as recorded: closest approach (\d+) m = \S+ L \((\S+), t = (\S+) min\)", out)
    replayed = re.search(r"replayed: {4}closest approach (\d+) m = \S+ L \((\S+), t = (\S+) min\)", out)
    assert recorded and replayed and recorded.groups() == replayed.groups() and recorded[2] == "bravo-charlie"


def test_replay_of_a_lone_vessel_reports_no_pair(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), GOOD.split("  - name: bravo")[0])
    assert main(["replay", "--model", "los", "--scenario", str(scenario), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "(1 of its 1 vessels controlled)" in out and "closest approach" not in out
    assert len(pd.read_csv(tmp_path / "out" / "episodes.csv")) == 1 and (tmp_path / "out" / "timeseries.png").is_file()


def test_replay_warns_of_a_far_off_crs_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from eadrl.ais.projection import crs_misfit
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    text = GOOD.replace("crs: EPSG:32648", "crs: EPSG:32610")  # UTM 10N (the US west coast) for Singapore
    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), text)
    assert main(["replay", "--model", "los", "--scenario", str(scenario), "--out", str(tmp_path / "out")]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and warnings[0].startswith(f"eadrl replay: warning: {scenario}: crs: EPSG:32610 (WGS 84 / UTM")
    assert "lie outside its area of use (lat 0..84, lon -126..-120 deg); its point scale there is 1.47" in warnings[0]
    assert warnings[0].endswith("% longer than on the ground; crs: auto would take EPSG:32648")
    # The zone of the data, Singapore's own TM grid and Web Mercator at the equator suit; a neighbouring zone does not.
    assert [crs_misfit(code, [1.25, 1.27], [103.9, 104.0]) for code in ("EPSG:32648", "EPSG:3414", "EPSG:3857")] == [None] * 3
    assert "area of use" in str(crs_misfit("EPSG:32647", [1.25, 1.27], [103.9, 104.0]))
    assert "is 2.06" in str(crs_misfit("EPSG:3857", [59.0, 61.0], [10.0, 11.0]))  # in its area, but a scale of 2


def test_replay_warns_of_a_vessel_faster_than_its_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.ais.fixtures.generate import write_fixtures
    from tests.ais.test_scenario_file import GOOD, write_scenario

    # alpha (5.5 m/s) made 10 m long: the supply vessel Froude-scaled to 10 m tops out at 9.2 * (10 / 82.45)^0.5 m/s.
    text = GOOD.replace("    role: controlled\n", "    role: controlled\n    length_m: 10\n    beam_m: 3\n")
    scenario = write_scenario(tmp_path, write_fixtures(tmp_path / "fixtures"), text)
    assert main(["replay", "--model", "los", "--scenario", str(scenario), "--out", str(tmp_path / "out")]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert warnings == [
        f"eadrl replay: warning: {scenario}: vessel alpha is recorded at 5.5 m/s (10.8 kn) on average, above the 3.2 m/s "
        "top speed of its model (supply vessel (82.45 m) scaled to 10 m x 3 m): it falls behind its recorded track"
    ]


ROAD_DATA = Path(__file__).parent / "envs" / "road" / "data"


@pytest.mark.parametrize(("world", "present", "absent"), [("road", "begin_s", "n_vessels"), ("sea", "n_vessels", "begin_s")])
def test_config_prints_one_world(world: str, present: str, absent: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "--world", world]) == 0
    out = capsys.readouterr().out
    assert f"| `{present}` |" in out and f"| `{absent}` |" not in out


def test_config_prints_both_worlds_by_default(capsys: pytest.CaptureFixture[str]) -> None:
    from eadrl.envs.maritime.task import MaritimeConfig
    from eadrl.envs.road.config import RoadConfig

    assert main(["config"]) == 0
    assert capsys.readouterr().out == f"{MaritimeConfig.describe()}\n\n{RoadConfig.describe()}\n"


@pytest.mark.parametrize(
    ("env", "text", "message"),
    [
        ("eadrl/RoadHighway-v0", "begin: 100\n", r"unknown RoadConfig key\(s\) 'begin' \(did you mean 'begin_s'\?\)"),
        ("eadrl/RoadHighway-v0", "begin_s: -5\n", r"RoadConfig.begin_s: -5 is outside"),
        ("eadrl/RoadHighway-v0", "sumo_args: --seed 3\n", r"RoadConfig.sumo_args: --seed is an option the task sets itself"),
        ("eadrl/RoadHighway-v0", "net_file: x.net.xml\n", r"a custom net_file needs a route_file"),
        ("eadrl/SeaEncounter-v0", "n_vessels: many\n", r"MaritimeConfig.n_vessels: expected a finite number"),
        ("eadrl/SeaEncounter-v0", "net_file: x.net.xml\n", r"unknown MaritimeConfig key\(s\) 'net_file'"),
        ("eadrl/RoadHighway-v0", "- a\n- b\n", r"must be a mapping of setting: value, got list"),
        ("eadrl/RoadHighway-v0", "a: [b\n", r"is not valid YAML"),
        ("Pendulum-v1", "g: 9.81\n", r"env 'Pendulum-v1' takes no eadrl config"),
    ],
)
def test_bad_training_configs_name_the_file_and_the_key(
    env: str, text: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "my.yaml"
    config.write_text(text)
    argv = ["train", "--env", env, "--steps", "10", "--config", str(config), "--out", str(tmp_path / "run")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert str(config) in err
    assert re.search(message, err), err
    assert not (tmp_path / "run").exists()


def test_a_missing_training_config_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["train", "--env", "eadrl/RoadHighway-v0", "--steps", "10", "--config", str(tmp_path / "none.yaml")]
    assert main([*argv, "--out", str(tmp_path / "run")]) == 2
    assert f"--config: no config file '{tmp_path / 'none.yaml'}'" in capsys.readouterr().err


def test_the_env_refusing_a_config_names_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "my.yaml"
    config.write_text(f"net_file: {ROAD_DATA / 'detour.net.xml'}\nroute_file: {ROAD_DATA / 'detour_routes.rou.xml'}\n")
    argv = ["train", "--env", "eadrl/RoadHighway-v0", "--steps", "10", "--config", str(config), "--out", str(tmp_path / "r")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"eadrl train: {config}: RoadConfig.route:") and "detour" in err


def test_train_on_an_own_road_network_and_evaluate_on_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "my.yaml"
    config.write_text(
        f"net_file: {ROAD_DATA / 'detour.net.xml'}\nroute_file: {ROAD_DATA / 'detour_routes.rou.xml'}\nroute: detour\n"
        f"duration_s: 5\nwarmup_s: 20\nn_warm_states: 1\ncache_dir: {tmp_path / 'cache'}\n"
    )
    run = tmp_path / "run"
    argv = ["train", "--env", "eadrl/RoadHighway-v0", "--steps", "60", "--learning-starts", "30", "--net-arch", "8"]
    assert main([*argv, "--quiet", "--config", str(config), "--out", str(run)]) == 0
    assert (run / "env_config.yaml").read_text() == config.read_text()
    record = json.loads((run / "args.json").read_text())
    assert record["config"] == str(config) and record["env_config"]["route"] == "detour"
    # Without --config the suite's own env runs, and a note says how to use the training env's settings.
    evaluate = ["evaluate", "--policy", str(run / "model.zip"), "--suite", "road-highway", "--episodes", "1", "--quiet"]
    assert main([*evaluate, "--config", str(run / "env_config.yaml"), "--out", str(tmp_path / "eval")]) == 0
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert metrics["env_config"] == str(run / "env_config.yaml") and metrics["n_episodes"] == 1
    steps = pd.read_csv(tmp_path / "eval" / "steps.csv")
    assert steps["time_s"].max() <= 5.0 + 1e-6  # duration_s of the config, not the highway's 100 s
    capsys.readouterr()
    assert main(["evaluate", "--policy", str(run / "model.zip"), "--suite", "imazu", "--out", str(tmp_path / "e2")]) == 2
    assert "--config" in capsys.readouterr().err  # the note, then the refusal of a car model on a sea suite


def test_output_into_a_closed_pipe_is_no_traceback() -> None:
    import os
    import subprocess
    import sys

    read_end, write_end = os.pipe()
    os.close(read_end)  # `eadrl config | head` after head has stopped reading
    done = subprocess.run(
        [sys.executable, "-m", "eadrl.cli", "config"], stdout=write_end, stderr=subprocess.PIPE, text=True, check=False
    )
    os.close(write_end)
    assert done.returncode == 1 and "Traceback" not in done.stderr and done.stderr == ""
