"""Command-line interface: ``eadrl <command> ...``.

Commands:

* ``demo``: run one seeded five-vessel encounter with LOS path following (zero policy action, no avoidance by
  the controlled vessels), write the tracks, a top view at the closest approach and the trace tables
  (``--video PATH``: also the top view over the episode as an animated GIF, and an MP4 where ffmpeg is present).
* ``train``: train EADRL or a baseline algorithm and save the model in a run folder, with checkpoints there
  (:mod:`eadrl.training`); ``train --resume RUN_DIR`` continues an interrupted run from its checkpoint.
* ``replay``: replay an AIS scenario with every controlled vessel driven by a saved policy or a classical one, and
  (for the Singapore EBG) the closest approach and arrivals over the ``ebg`` suite's perturbed starts
  (``--video PATH`` as for the demo).
* ``evaluate``: run a policy on a named evaluation suite; per-episode rows, aggregates with intervals, figures.
* ``compare``: train every (algorithm, seed) job under one protocol, locally or on Ray, and summarise stability.
* ``report``: draw the paper's figures and one self-contained HTML page from run and evaluation folders.
* ``config``: print the documented settings of the maritime and road tasks (``--world sea|road|all``).

``train --config FILE.yaml`` and ``evaluate --config FILE.yaml`` take the env's settings from a YAML mapping (the
fields ``eadrl config`` prints); ``train`` keeps a copy in the run folder (``env_config.yaml``).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from eadrl.data_paths import MODELS_DIR
from eadrl.envs.maritime.envs import SeaParallelEnv
from eadrl.io import atomic_write, save_figure_atomic, write_text_atomic

#: the eadrl package: warnings raised from its files are shown in one line
_PACKAGE_DIR = Path(__file__).resolve().parent
#: the EADRL model trained for the Singapore EBG encounter, shipped with the project (``models/README.md``)
BUNDLED_EBG_MODEL = MODELS_DIR / "eadrl_singapore_ebg.zip"
#: the copy of ``eadrl train --config``'s file in the run folder
ENV_CONFIG_FILE = "env_config.yaml"
#: how the bundled model was trained (``models/README.md``), for the message when it no longer fits the env
BUNDLED_EBG_RETRAIN = (
    "eadrl train --env sea-parallel --vessels 5 --steps 300000 --gradient-steps 5 --seed 0 --hyperparams "
    "temporal_smoothness=0.1 spatial_smoothness=0.1 deployed_actor_tau=0.0001 --out runs/ebg_model, "
    "then pass --model runs/ebg_model/model.zip (or copy it to models/eadrl_singapore_ebg.zip and update its digest in "
    "models/SHA256SUMS, models/README.md)"
)
#: ``--trust-model`` of the commands that load a saved model (:func:`eadrl.algorithms.common.model_files.load_model`)
#: the range of ``--vessels`` (sea-parallel, the demo)
MIN_VESSELS, MAX_VESSELS = 2, 50
TRUST_MODEL_HELP = (
    "unpickle the model file's Python objects as stable-baselines3 does: this runs code the file names, so only for a "
    "file you trust (default: rebuild them safely and refuse what cannot be)"
)


def _write_table_atomic(rows: list[dict], path: Path, columns: Sequence[str]) -> None:
    """``write_table`` through :func:`~eadrl.io.atomic_write` (an interrupted run leaves the old table whole)."""
    from eadrl.envs.common.trace import write_table

    with atomic_write(path) as temporary:
        write_table(rows, temporary, columns)


def _run_los_episode(
    env: SeaParallelEnv, seed: int, render_step: int | None = None, on_step: Callable[[Any], None] | None = None
) -> tuple[list[dict], list[dict], Any]:
    """One LOS episode (zero action) of ``env``: trace rows, episode rows and the frame after ``render_step``;
    ``on_step`` is called with the task after the reset and after every step."""
    env.reset(seed=seed)
    if on_step is not None:
        on_step(env.task)
    steps: list[dict] = []
    episodes: list[dict] = []
    frame = None
    while env.agents:
        _, _, _, _, infos = env.step({agent: np.zeros(2, dtype=np.float32) for agent in env.agents})
        for info in infos.values():
            steps.append(info["trace"])
            if "episode_metrics" in info:
                episodes.append(info["episode_metrics"])
        if render_step is not None and env.task.step_index == render_step:
            frame = env.task.render_rgb()
        if on_step is not None:
            on_step(env.task)
    return steps, episodes, frame


def _write_video(film: Any, args: argparse.Namespace) -> list[str]:
    """Write ``--video`` from a recorded film; print what was written; return the files."""
    from eadrl.video import write_sea_video

    video = write_sea_video(film, args.video, every=args.video_every)
    files = [str(video.gif)] + ([str(video.mp4)] if video.mp4 else [])
    import shutil

    without = "" if video.mp4 else " (no MP4: " + ("ffmpeg failed)" if shutil.which("ffmpeg") else "no ffmpeg on PATH)")
    print(f"video: {video.n_frames} frames of {video.width}x{video.height} px, {' and '.join(files)}{without}")
    return files


def _demo(args: argparse.Namespace) -> int:
    import matplotlib.image
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from eadrl.envs.common.trace import EPISODE_COLUMNS, STEP_COLUMNS

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = SeaParallelEnv(config={"n_vessels": args.vessels})
    film = None
    if args.video:
        from eadrl.video import SeaFilm

        film = SeaFilm()
    steps, episodes, _ = _run_los_episode(env, args.seed, on_step=film)
    closest = min(steps, key=lambda row: row["min_distance_m"])
    # The episode is deterministic under its seed: replay it to draw the scene at the closest approach.
    _, _, frame = _run_los_episode(env, args.seed, render_step=int(closest["step"]))
    _write_table_atomic(steps, out / "steps.csv", STEP_COLUMNS)
    _write_table_atomic(episodes, out / "episodes.csv", EPISODE_COLUMNS)
    matplotlib.image.imsave(out / "closest_approach.png", frame)
    figure = Figure(figsize=(6.4, 6.4), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for agent in sorted({row["agent"] for row in steps}):
        rows = [r for r in steps if r["agent"] == agent]
        axes.plot([r["y_m"] for r in rows], [r["x_m"] for r in rows], label=str(agent))
    axes.plot(closest["y_m"], closest["x_m"], "ko", fillstyle="none", markersize=12, label="closest approach")
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("east [m]")
    axes.set_ylabel("north [m]")
    axes.set_title(f"{env.task.scenario.name if env.task.scenario else ''}: LOS tracks, seed {args.seed}")
    axes.legend(fontsize=7)
    save_figure_atomic(figure, out / "trajectories.png")
    for row in sorted(episodes, key=lambda r: str(r["agent"])):
        print(
            f"{row['agent']}: {row['termination_reason']:<9} return {row['return']:8.2f}  "
            f"min distance {row['min_distance_m']:7.1f} m  steps {row['length_steps']}"
        )
    print(f"closest approach {closest['min_distance_m']:.1f} m at t = {closest['time_s']:.0f} s ({closest['agent']})")
    files = [str(out / name) for name in ("trajectories.png", "closest_approach.png", "steps.csv", "episodes.csv")]
    if film is not None:
        files += _write_video(film, args)
    print(f"wrote {', '.join(files)}")
    return 0


def _replay(args: argparse.Namespace) -> int:
    import torch

    from eadrl.ais.envs import SINGAPORE_EBG_FILE, AISParallelEnv, replay_of
    from eadrl.envs.common.trace import EPISODE_COLUMNS, STEP_COLUMNS
    from eadrl.evaluation.policy import make_policy, policy_world
    from eadrl.evaluation.runner import run_episode
    from eadrl.figures import plot_replay

    torch.set_num_threads(args.threads)  # results must not depend on the machine's core count
    scenario_file = Path(args.scenario) if args.scenario else SINGAPORE_EBG_FILE
    bundled = Path(args.model) == BUNDLED_EBG_MODEL
    if policy_world(args.model) == "road":
        raise ValueError(f"--model {args.model!r} drives a car; replay drives vessels")
    algorithm = "EADRL" if bundled and args.algorithm is None else args.algorithm
    policy = make_policy(args.model, algorithm, retrain=BUNDLED_EBG_RETRAIN if bundled else None, trust_model=args.trust_model)
    label = "bundled EADRL model" if bundled else args.model
    env = AISParallelEnv(scenario_file=scenario_file)
    film = None
    if args.video:
        from eadrl.video import SeaFilm

        film = SeaFilm()
    result = run_episode(env, policy, args.seed, on_step=film)
    out = Path(args.out)
    _write_table_atomic(result.steps, out / "steps.csv", STEP_COLUMNS)
    _write_table_atomic(result.rows, out / "episodes.csv", EPISODE_COLUMNS)
    replay = replay_of(scenario_file)
    summary = plot_replay(result.steps, replay, out, title=f"{scenario_file.stem}: {label}")
    length = float(replay.scenario().vessels[0].length_m or env.task.model.length_m)
    n_vessels, n_controlled = len(replay.tracks), len(env.possible_agents)
    print(f"scenario {scenario_file} ({n_controlled} of its {n_vessels} vessels controlled), policy {label}")
    if summary["closest_pair"]:
        replayed = f", the {n_vessels - n_controlled} not controlled on their AIS tracks" if n_vessels > n_controlled else ""
        print(f"closest approach of hull centres, every pair of the {n_vessels} vessels at the replay's steps{replayed}:")
        for name, key in (("as recorded", "recorded_closest"), ("replayed", "closest")):
            distance_m = summary[f"{key}_m"]
            print(
                f"{name + ':':<12} closest approach {distance_m:.0f} m = {distance_m / length:.2f} L "
                f"({summary[f'{key}_pair']}, t = {summary[f'{key}_time_s'] / 60:.1f} min)"
            )
    for row in sorted(result.rows, key=lambda r: str(r["agent"])):
        error_m = row["trajectory_length_error_m"]
        print(
            f"  {row['agent']}: {row['termination_reason']:<9} min distance {row['min_distance_m']:6.0f} m  "
            + (f"trajectory length error {error_m:7.0f} m" if math.isfinite(error_m) else "trajectory length error -")
        )
    files = [str(out / name) for name in summary["files"]]
    if film is not None:
        files += _write_video(film, args)
    if args.suite_episodes and scenario_file.resolve() != SINGAPORE_EBG_FILE.resolve():
        print("ebg suite: not run (--scenario is not the Singapore EBG file the suite perturbs)")
    elif args.suite_episodes:
        suite = _replay_ebg_suite(policy, args.suite_episodes, length, out, progress=not args.quiet)
        closest, arrived = suite["closest_approach_m"], suite["arrived"]
        print(
            f"ebg suite, {suite['n_episodes']} perturbed start{'s' if suite['n_episodes'] != 1 else ''}: closest approach "
            f"median {closest['median']:.0f} m = "
            f"{closest['median'] / length:.2f} L, range {closest['min']:.0f}-{closest['max']:.0f} m "
            f"({closest['min'] / length:.2f}-{closest['max'] / length:.2f} L); arrived per start median "
            f"{arrived['median']:g} / {suite['n_vessels']}, range {arrived['min']:g}-{arrived['max']:g}"
        )
        files += [str(out / "ebg_suite.json"), str(out / "ebg_suite_episodes.csv")]
    print(f"wrote {', '.join(files)}")
    return 0


def _replay_ebg_suite(policy: Any, n_episodes: int, length_m: float, out: Path, progress: bool) -> dict[str, Any]:
    """Run ``policy`` on the ``ebg`` suite's perturbed starts; write ``ebg_suite.json`` (closest approach and arrivals
    per start, their median and range) and ``ebg_suite_episodes.csv`` (the suite's per-vessel rows) into ``out``."""
    import json

    from eadrl.evaluation.runner import evaluate_policy
    from eadrl.evaluation.suites import EBG_HEADING_PERTURBATION_DEG, EBG_POSITION_PERTURBATION_M, get_suite
    from eadrl.figures import closest_pair, pairwise_distances, tracks_by_agent

    rows, steps = evaluate_policy(policy, get_suite("ebg"), n_episodes, progress=progress)
    with atomic_write(out / "ebg_suite_episodes.csv") as temporary:
        rows.to_csv(temporary, index=False)
    starts = []
    for episode in sorted(int(e) for e in rows["episode"].unique()):
        group = rows[rows["episode"] == episode]
        # The closest approach as the replay measures it: centre distances of every pair at every common step.
        times, distances = pairwise_distances(tracks_by_agent([r for r in steps if r["episode"] == episode]))
        (a, b), time_s, distance_m = closest_pair(times, distances) or (("", ""), math.nan, math.nan)
        starts.append(
            {
                "episode": episode,
                "seed": int(group["seed"].iloc[0]),
                "closest_m": distance_m,
                "closest_lengths": distance_m / length_m,
                "closest_pair": f"{a}-{b}",
                "closest_time_s": time_s,
                "arrived": int(group["arrived"].sum()),
            }
        )

    def spread(key: str) -> dict[str, float]:
        values = np.array([start[key] for start in starts], dtype=np.float64)
        return {"median": float(np.median(values)), "min": float(values.min()), "max": float(values.max())}

    summary = {
        "suite": "ebg",
        "policy": policy.name,
        "n_episodes": len(starts),
        "n_vessels": int(rows.groupby("episode")["agent"].nunique().max()),
        "perturbation": {"position_m": EBG_POSITION_PERTURBATION_M, "heading_deg": EBG_HEADING_PERTURBATION_DEG},
        "length_m": length_m,
        "closest_approach_m": spread("closest_m"),
        "closest_approach_lengths": spread("closest_lengths"),
        "arrived": spread("arrived"),
        "episodes": starts,
    }
    write_text_atomic(out / "ebg_suite.json", json.dumps(_json_safe(summary), indent=2) + "\n")
    return summary


#: ``eadrl train`` options (argparse dests) that ``--resume`` may change: they do not change the training
RESUME_FREE_OPTIONS = ("resume", "checkpoint_every", "quiet")
#: the algorithm settings that eadrl train takes by options of their own, not by --hyperparams
_TRAIN_OPTION_SETTINGS = ("learning_starts", "batch_size", "gradient_steps", "policy_kwargs", "noise_std", "tensorboard_log")


def _given_options(argv: Sequence[str], names: Sequence[str]) -> set[str]:
    """The options among ``names`` (argparse dests) that ``argv`` gives, unique prefixes resolved as argparse does."""
    given = set()
    for token in argv:
        if token.startswith("--"):
            name = token[2:].split("=", 1)[0].replace("-", "_")
            matches = [n for n in names if n == name] or [n for n in names if n.startswith(name)]
            if len(matches) == 1:
                given.add(matches[0])
    return given


def _resumed_args(args: argparse.Namespace) -> argparse.Namespace:
    """The settings of the run ``args.resume`` names (its ``args.json``), with the options of
    :data:`RESUME_FREE_OPTIONS` given on the command line.

    :raises ValueError: not a run folder, or options given that differ from the run's
    """
    import json

    run = Path(args.resume)
    record = run / "args.json"
    if not record.is_file():
        raise ValueError(f"--resume: {run} is not a run folder of eadrl train (no {record})")
    recorded = json.loads(record.read_text())
    given = _given_options(args.argv, list(vars(args)))
    conflicts = []
    for name in sorted(given - set(RESUME_FREE_OPTIONS)):
        value = getattr(args, name)
        if name == "out":
            same = Path(value).resolve() == run.resolve()
        else:
            same = json.loads(json.dumps(value, default=str)) == recorded.get(name)
        if not same:
            conflicts.append(f"--{name.replace('_', '-')} {value} (the run's: {recorded.get(name, run)})")
    if conflicts:
        raise ValueError(
            f"--resume {run} trains on with the run's own settings ({record}); conflicting: {'; '.join(conflicts)} "
            "(only --checkpoint-every and --quiet may change)"
        )
    settings = {**recorded, "out": str(run), "resume": str(run), "quiet": args.quiet, "argv": args.argv}
    if "checkpoint_every" in given or "checkpoint_every" not in recorded:
        settings["checkpoint_every"] = args.checkpoint_every
    return argparse.Namespace(**settings)


def _train(args: argparse.Namespace) -> int:
    import json
    import shlex
    import signal
    import warnings

    import torch

    from eadrl import training
    from eadrl.algorithms import algorithm_class
    from eadrl.algorithms.common.model_files import save_model
    from eadrl.evaluation.compare import (
        build_model,
        check_algorithm_overrides,
        load_env_config,
        make_training_env,
        parse_overrides,
    )

    checkpoint = None
    if args.resume is not None:
        args = _resumed_args(args)
        checkpoint = training.resume_point(args.out)
    else:
        missing = [f"--{name}" for name in ("env", "steps", "out") if getattr(args, name) is None]
        if missing:
            raise ValueError(f"{', '.join(missing)} required (or --resume RUN_DIR to continue an interrupted run)")
        manifest = Path(args.out) / training.CHECKPOINT_FOLDER / training.MANIFEST_NAME
        if manifest.is_file():
            raise ValueError(
                f"--out {args.out} already holds a run with a checkpoint ({manifest}): continue it with eadrl train "
                f"--resume {args.out}, or train into another --out"
            )
        overrides = parse_overrides(args.hyperparams)
        check_algorithm_overrides(args.algorithm, overrides)
        flagged = sorted(set(overrides) & set(_TRAIN_OPTION_SETTINGS))
        if flagged:
            raise ValueError(f"--hyperparams: give {flagged} by their own options (eadrl train --help)")
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    if checkpoint is not None:
        env_config = args.env_config
    else:
        env_config = load_env_config(args.config, args.env) if args.config else None
    try:
        env = make_training_env(args.env, args.vessels, env_config)
    except ValueError as error:
        raise ValueError(f"{args.config}: {error}" if args.config else str(error)) from None
    try:
        if checkpoint is None:
            out.mkdir(parents=True, exist_ok=True)
            if args.config:  # the env's settings, to reproduce the run and to evaluate the model on its env
                write_text_atomic(out / ENV_CONFIG_FILE, Path(args.config).read_text())
            settings: dict[str, Any] = {
                "learning_starts": args.learning_starts,
                "batch_size": args.batch_size,
                "gradient_steps": args.gradient_steps,
                "policy_kwargs": {"net_arch": args.net_arch},
                "noise_std": args.noise_std,
                "tensorboard_log": str(out / "tensorboard") if args.tensorboard else None,
            }
            settings.update(overrides)
            model = build_model(args.algorithm, env, settings, args.seed, verbose=1)
            write_text_atomic(out / "command.txt", shlex.join(["eadrl", *args.argv]) + "\n")
            record = {**vars(args), "env_config": env_config}
            write_text_atomic(out / "args.json", json.dumps(record, default=str, indent=2) + "\n")
        else:
            with warnings.catch_warnings(record=True) as caught:  # the missing replay buffer: one line
                warnings.simplefilter("always")
                model = training.load_checkpoint(checkpoint, algorithm_class(args.algorithm), env)
            for warning in caught:
                print(f"eadrl train: warning: {warning.message}", file=sys.stderr)
            commands = (out / "command.txt").read_text() if (out / "command.txt").is_file() else ""
            write_text_atomic(out / "command.txt", commands + shlex.join(["eadrl", *args.argv]) + "\n")
            stage = f", {args.algorithm} stage {checkpoint.stage}" if checkpoint.stage is not None else ""
            since = f" since step {checkpoint.switch_step}" if checkpoint.switch_step is not None else ""
            print(f"resuming {out} from step {checkpoint.num_timesteps} of {args.steps}{stage}{since}")
        result = training.train(model, args.steps, out / training.CHECKPOINT_FOLDER, args.checkpoint_every, not args.quiet)
        if result.signal is not None:
            saved = result.checkpoint
            where = f"checkpoint at step {saved.num_timesteps} in {saved.folder}" if saved else "no step since the start"
            print(
                f"eadrl train: stopped by {signal.Signals(result.signal).name}: {where}; continue with: eadrl train "
                f"--resume {out}",
                file=sys.stderr,
            )
            return 128 + result.signal
        save_model(model, out / "model.zip")
    finally:
        env.close()  # a road env gives up the process's libsumo simulation
    print(f"saved {out / 'model.zip'} after {model.num_timesteps} steps")
    return 0


def _format_interval(value: dict[str, float]) -> str:
    return f"{value['mean']:.3g} [{value['low']:.3g}, {value['high']:.3g}]"


def _evaluate(args: argparse.Namespace) -> int:
    import json

    import torch

    from eadrl.envs.common.trace import STEP_COLUMNS
    from eadrl.evaluation.metrics import aggregate
    from eadrl.evaluation.policy import make_policy, policy_world
    from eadrl.evaluation.report import build_report
    from eadrl.evaluation.runner import check_policy_world, evaluate_policy
    from eadrl.evaluation.suites import get_suite

    torch.set_num_threads(args.threads)  # a learned policy's results must not depend on the machine's core count
    suite = get_suite(args.suite)
    if args.config:
        suite = suite.with_config(Path(args.config))
    else:
        _note_training_config(args.policy)
    check_policy_world(policy_world(args.policy), [suite])
    policy = make_policy(args.policy, args.algorithm, trust_model=args.trust_model)
    rows, steps = evaluate_policy(policy, suite, args.episodes, progress=not args.quiet)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_write(out / "episodes.csv") as temporary:
        rows.to_csv(temporary, index=False)
    _write_table_atomic(steps, out / "steps.csv", STEP_COLUMNS)
    summary = {
        "suite": suite.name,
        "world": suite.world,
        "policy": policy.name,
        "n_episodes": int(rows["episode"].nunique()),
        "n_rows": len(rows),
        "seeds": sorted({int(s) for s in rows["seed"]}),
        "bootstrap_seed": args.seed,
        "env_config": args.config,
        **aggregate(rows, suite.world, seed=args.seed),
    }
    write_text_atomic(out / "metrics.json", json.dumps(_json_safe(summary), indent=2) + "\n")
    build_report([out], out, progress=False)
    print(f"{policy.name} on {suite.name}: {summary['n_episodes']} episodes, {len(rows)} vehicle rows (mean [95% CI])")
    print(f"  {'iqm_return':<34} {_format_interval(summary['iqm_return'])}")
    for name, value in summary["aggregates"].items():
        if value["n"]:
            print(f"  {name:<34} {_format_interval(value)}")
    print(f"wrote {out / 'episodes.csv'}, {out / 'steps.csv'}, {out / 'metrics.json'}, {out / 'index.html'}")
    return 0


def _note_training_config(policy: str) -> None:
    """Say so when a saved model was trained with ``--config`` and is evaluated without it."""
    saved = Path(policy).parent / ENV_CONFIG_FILE
    if policy.endswith(".zip") and saved.is_file():
        print(
            f"note: {policy} was trained on the env settings of {saved}; this runs the suite's own envs "
            f"(add --config {saved} to evaluate it on its training env)",
            file=sys.stderr,
        )


def _json_safe(value: Any) -> Any:
    """``value`` with NaN and infinities as None (strict JSON)."""
    import math

    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _compare(args: argparse.Namespace) -> int:
    from eadrl.evaluation.compare import (
        baseline_score,
        compare_jobs,
        env_folder_name,
        load_env_config,
        parse_overrides,
        parse_seeds,
        run_jobs,
        stability_table,
        summarise_comparison,
    )

    seeds = parse_seeds(args.seeds)
    out = Path(args.out)
    overrides = parse_overrides(args.hyperparams)
    env_config = load_env_config(args.config, args.env) if args.config else {}
    jobs = compare_jobs(
        args.algorithms, args.env, seeds, args.steps, out, args.vessels, args.threads, overrides, args.label, env_config
    )
    done = sum(job.done_file.is_file() for job in jobs)
    print(f"{len(jobs)} jobs ({', '.join(args.algorithms)} x seeds {seeds[0]}-{seeds[-1]}), {done} finished before")
    from tqdm.auto import tqdm

    with tqdm(total=len(jobs), initial=done, desc="training jobs", disable=args.quiet) as bar:
        run_jobs(jobs, args.backend, args.workers, args.ray_address, on_done=lambda _: bar.update(1))
    baseline = baseline_score(args.env, args.vessels, int(jobs[0].hyperparams.get("eval_episodes", 10)), env_config)
    summary = summarise_comparison(out / env_folder_name(args.env), baseline)
    if baseline is not None:
        print(f"best classical baseline on the evaluation episodes: {baseline[0]} ({baseline[1]:.2f})")
    for algorithm, entry in summary["algorithms"].items():
        print(f"{algorithm}:")
        for name, value in stability_table(entry).items():
            text = (
                _format_interval(value) if isinstance(value, dict) else f"{value:.4g}" if isinstance(value, float) else value
            )
            print(f"  {name:<44} {text}")
    print(f"wrote {out / env_folder_name(args.env) / 'stability.json'}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from eadrl.evaluation.report import build_report

    page = build_report([Path(d) for d in args.run_dirs], Path(args.out), progress=not args.quiet)
    print(f"wrote {page}")
    return 0


def _config(args: argparse.Namespace) -> int:
    from eadrl.envs.maritime.task import MaritimeConfig
    from eadrl.envs.road.config import RoadConfig

    tables = []
    if args.world in ("sea", "all"):
        tables.append(MaritimeConfig.describe())
    if args.world in ("road", "all"):
        tables.append(RoadConfig.describe())
    print("\n\n".join(tables))
    return 0


def _bounded_int(text: str, low: int, high: int | None, expected: str) -> int:
    """``text`` as an integer in ``low..high`` (``high`` None: no upper bound), else an argparse error."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
    if value < low or (high is not None and value > high):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text}")
    return value


def _positive_int(text: str) -> int:
    return _bounded_int(text, 1, None, "a positive integer")


def _non_negative_int(text: str) -> int:
    return _bounded_int(text, 0, None, "an integer >= 0")


def _vessel_count(text: str) -> int:
    return _bounded_int(text, MIN_VESSELS, MAX_VESSELS, f"a number of vessels in {MIN_VESSELS}..{MAX_VESSELS}")


def _training_seed(text: str) -> int:
    from eadrl.evaluation.compare import TRAINING_SEED_LIMIT

    high = TRAINING_SEED_LIMIT - 1
    return _bounded_int(text, 0, high, f"a training seed in 0-{high} (larger ones belong to the evaluation suites)")


def _out_folder(text: str) -> str:
    """An output folder: absent (it is made) or a folder, with no file in its place or above it."""
    path = Path(text)
    for part in (path, *path.parents):
        if part.exists() and not part.is_dir():
            raise argparse.ArgumentTypeError(f"expected an output folder, got {text} ({part} is a file)")
    return text


def _noise_std(text: str) -> float:
    """A Gaussian action noise std in [0, 1] (SB3 adds it to actions scaled to [-1, 1])."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1.0:  # False for NaN
        raise argparse.ArgumentTypeError(f"expected a finite std in [0, 1] (actions are scaled to [-1, 1]), got {text}")
    return value


def _video_file(text: str) -> str:
    """A ``--video`` path: a .gif or .mp4 file, with no file in the place of a folder above it."""
    from eadrl.video import VIDEO_SUFFIXES

    path = Path(text)
    if path.suffix.lower() not in VIDEO_SUFFIXES or path.is_dir():
        raise argparse.ArgumentTypeError(f"expected a {' or '.join(VIDEO_SUFFIXES)} file, got {text!r}")
    for part in path.parents:
        if part.exists() and not part.is_dir():
            raise argparse.ArgumentTypeError(f"expected a {' or '.join(VIDEO_SUFFIXES)} file, got {text} ({part} is a file)")
    return text


def _add_video_options(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--video",
        type=_video_file,
        metavar="PATH",
        help="also write the top view over the episode (time, vessel names, ship domains, COLREGs roles) as an animated "
        "GIF, PATH.gif, and where ffmpeg is on PATH also as PATH.mp4 (PATH ends in .gif or .mp4)",
    )
    command.add_argument(
        "--video-every",
        type=_positive_int,
        default=1,
        metavar="STEPS",
        help="one video frame every STEPS decision steps, and the last (default: 1)",
    )


def build_parser() -> argparse.ArgumentParser:
    from eadrl.algorithms import ALGORITHMS
    from eadrl.evaluation.compare import PARALLEL_ENVS
    from eadrl.evaluation.policy import CLASSICAL_POLICIES
    from eadrl.evaluation.suites import SUITES
    from eadrl.training import DEFAULT_CHECKPOINT_EVERY

    algorithms = tuple(ALGORITHMS)
    classical = "|".join(CLASSICAL_POLICIES)
    parser = argparse.ArgumentParser(prog="eadrl", description=__doc__.split("\n\n")[0] if __doc__ else None)
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="run a seeded five-vessel LOS demo and write pictures and traces")
    demo.add_argument("--out", type=_out_folder, default="runs/demo", help="output folder (default: runs/demo)")
    demo.add_argument("--seed", type=_non_negative_int, default=0, help="scenario seed (default: 0)")
    demo.add_argument("--vessels", type=_vessel_count, default=5, help="number of vessels, 2-50 (default: 5)")
    _add_video_options(demo)
    demo.set_defaults(handler=_demo)
    train = commands.add_parser("train", help="train EADRL or a baseline and save the model in a run folder")
    # --env, --steps and --out: required unless --resume (_train checks)
    train.add_argument("--env", help=f"a gymnasium id (e.g. eadrl/SeaEncounter-v0) or one of {PARALLEL_ENVS}")
    train.add_argument("--algorithm", choices=algorithms, default="EADRL")
    train.add_argument("--steps", type=_positive_int, help="env steps (with several vessels: vessel-steps)")
    train.add_argument("--seed", type=_training_seed, default=0, help="training seed, 0-999999 (default: 0)")
    train.add_argument("--vessels", type=_vessel_count, default=5, help="vessels of sea-parallel (default: 5)")
    train.add_argument(
        "--net-arch", type=_positive_int, nargs="+", default=[64, 64], help="hidden layer sizes (default: 64 64)"
    )
    train.add_argument("--batch-size", type=_positive_int, default=256, help="minibatch size (default: 256)")
    train.add_argument(
        "--learning-starts", type=_non_negative_int, default=1000, help="env steps before learning starts (default: 1000)"
    )
    train.add_argument(
        "--gradient-steps",
        type=_positive_int,
        default=1,
        help="gradient steps per env step of all slots (default: 1; try --vessels)",
    )
    train.add_argument("--noise-std", type=_noise_std, default=0.1, help="std of the Gaussian action noise (default: 0.1)")
    train.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="more settings of the algorithm (values read as YAML), e.g. final_regression_weight=0.29",
    )
    train.add_argument("--threads", type=_positive_int, default=1, help="torch threads (default: 1)")
    train.add_argument("--tensorboard", action="store_true", help="log to <out>/tensorboard")
    train.add_argument(
        "--config",
        metavar="FILE.yaml",
        help="the env's settings: a YAML mapping of its config fields (see eadrl config), kept in the run folder",
    )
    train.add_argument("--out", type=_out_folder, help="run folder")
    train.add_argument(
        "--checkpoint-every",
        type=_non_negative_int,
        default=DEFAULT_CHECKPOINT_EVERY,
        metavar="STEPS",
        help=f"save a checkpoint (model, replay buffer, RNG states) in OUT/checkpoint every STEPS env steps and on "
        f"SIGINT/SIGTERM (default: {DEFAULT_CHECKPOINT_EVERY}; 0: only on a signal)",
    )
    train.add_argument(
        "--resume",
        metavar="RUN_DIR",
        help="continue the interrupted run in RUN_DIR from its checkpoint, with the run's own settings (args.json)",
    )
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(handler=_train)
    replay = commands.add_parser(
        "replay", help="replay an AIS scenario with every controlled vessel driven by a saved policy (or a classical one)"
    )
    replay.add_argument("--scenario", help="scenario file (default: the Singapore EBG reconstruction)")
    replay.add_argument(
        "--model",
        default=str(BUNDLED_EBG_MODEL),
        help="saved model, a sea controller (los, pp, apf, colregs-rules) or const:a1,a2 (default: the bundled EADRL model)",
    )
    replay.add_argument("--algorithm", choices=algorithms, help="class of the saved model (default: from its run folder)")
    replay.add_argument(
        "--trust-model",
        action="store_true",
        help=TRUST_MODEL_HELP,
    )
    replay.add_argument("--seed", type=_non_negative_int, default=0, help="episode seed (default: 0)")
    replay.add_argument("--out", type=_out_folder, default="runs/replay", help="output folder (default: runs/replay)")
    replay.add_argument(
        "--suite-episodes",
        type=_non_negative_int,
        default=10,
        help="perturbed starts of the ebg suite to run besides the replay (closest approach and arrivals, median and "
        "range; default: 10, all; 0: none)",
    )
    replay.add_argument("--threads", type=_positive_int, default=1, help="torch threads (default: 1)")
    replay.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_video_options(replay)
    replay.set_defaults(handler=_replay)
    evaluate = commands.add_parser(
        "evaluate", help="run a policy on a named evaluation suite and write metrics with intervals"
    )
    evaluate.add_argument("--policy", required=True, help=f"MODEL.zip, {classical} or const:a1,a2,...")
    evaluate.add_argument("--algorithm", choices=algorithms, help="class of a saved model (default: from its run folder)")
    evaluate.add_argument(
        "--trust-model",
        action="store_true",
        help=TRUST_MODEL_HELP,
    )
    evaluate.add_argument("--suite", required=True, choices=tuple(SUITES), help="evaluation suite (seeds from 1,000,000)")
    evaluate.add_argument("--episodes", type=_positive_int, help="run only the suite's first N episodes")
    evaluate.add_argument("--seed", type=_non_negative_int, default=0, help="seed of the bootstrap intervals (default: 0)")
    evaluate.add_argument(
        "--config",
        metavar="FILE.yaml",
        help=f"env settings over the suite's (e.g. a run folder's {ENV_CONFIG_FILE}, to evaluate on the training env)",
    )
    evaluate.add_argument("--out", type=_out_folder, required=True, help="output folder")
    evaluate.add_argument("--threads", type=_positive_int, default=1, help="torch threads (default: 1)")
    evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    evaluate.set_defaults(handler=_evaluate)
    compare = commands.add_parser("compare", help="train algorithms x seeds under one protocol and summarise stability")
    compare.add_argument("--algorithms", nargs="+", choices=algorithms, required=True)
    compare.add_argument(
        "--env", required=True, help=f"an env with settings in hyperparams/common.yml, or one of {PARALLEL_ENVS}"
    )
    compare.add_argument("--seeds", nargs="+", required=True, help="training seeds: N, N-M or N,M,... (below 1,000,000)")
    compare.add_argument("--steps", type=_positive_int, required=True, help="env steps per job")
    compare.add_argument(
        "--out", type=_out_folder, required=True, help="comparison folder (run folders go to OUT/<env>/<algorithm>/seed_<s>)"
    )
    compare.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="settings over hyperparams/, for every algorithm alike",
    )
    compare.add_argument("--label", help="run folder name of a variant (one algorithm with --hyperparams, e.g. an ablation)")
    compare.add_argument("--config", help="YAML file of env settings for training and evaluation (eadrl config)")
    compare.add_argument("--backend", choices=("local", "ray"), default="local", help="local processes or Ray tasks")
    compare.add_argument("--workers", type=_positive_int, default=1, help="jobs at a time (local processes; default: 1)")
    compare.add_argument("--ray-address", help="Ray cluster to join (default: RAY_ADDRESS, else a local Ray)")
    compare.add_argument("--vessels", type=_vessel_count, default=5, help="vessels of sea-parallel (default: 5)")
    compare.add_argument("--threads", type=_positive_int, default=1, help="torch threads per job (default: 1)")
    compare.add_argument("--quiet", action="store_true", help="no progress bar")
    compare.set_defaults(handler=_compare)
    report = commands.add_parser("report", help="draw the paper's figures and an HTML page from run and evaluation folders")
    report.add_argument("run_dirs", nargs="+", help="training run folders, comparison folders or evaluation folders")
    report.add_argument("--out", type=_out_folder, required=True, help="output folder (index.html and the figures)")
    report.add_argument("--quiet", action="store_true", help="no progress bar")
    report.set_defaults(handler=_report)
    config = commands.add_parser("config", help="print the documented maritime and road settings")
    config.add_argument(
        "--world",
        choices=("sea", "road", "all"),
        default="all",
        help="the sea's settings, the road's or both (default)",
    )
    config.set_defaults(handler=_config)
    return parser


def _show_warning(
    command: str, fallback: Callable[..., None], message: Warning | str, category: type[Warning], filename: str, *rest: Any
) -> None:
    """``warnings.showwarning`` of the CLI: eadrl's own warnings as one line ``eadrl <command>: warning: ...`` on
    stderr, other packages' as ``fallback`` shows them."""
    if Path(filename).resolve().is_relative_to(_PACKAGE_DIR):
        print(f"eadrl {command}: warning: {message}", file=sys.stderr)
    else:
        fallback(message, category, filename, *rest)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eadrl`` command."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv
    from eadrl.evaluation.compare import JobsFailed

    try:
        with warnings.catch_warnings():
            warnings.showwarning = functools.partial(_show_warning, args.command, warnings.showwarning)
            code = int(args.handler(args))
        sys.stdout.flush()  # here, where a closed pipe is caught, not at exit
        return code
    except BrokenPipeError:  # the output piped into a command that stopped reading it (`| head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error when Python exits
        return 1
    except (FileNotFoundError, ValueError) as error:
        print(f"eadrl {args.command}: {error}", file=sys.stderr)
        return 2
    except JobsFailed as error:
        print(f"eadrl {args.command}: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
