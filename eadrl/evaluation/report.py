"""``eadrl report``: the EADRL paper's Fig. 4 figures from training run and evaluation folders, on one HTML page.

Inputs are the folders other commands write: training run folders (``job.json``, ``evaluations.csv``,
``training_episodes.csv``, SB3's ``progress.csv``, ``done.json``; ``eadrl compare`` writes them under
``<out>/<env>/<ALGO>/seed_<s>/`` with an optional ``<out>/<env>/stability.json``) and evaluation folders
(``metrics.json``, ``episodes.csv``, ``steps.csv`` from ``eadrl evaluate``). Every figure is drawn only when its
data exist; the page embeds them as data URIs, so it opens from disk with no server and no network.
Headless: matplotlib's Agg canvas, no display needed.
"""

from __future__ import annotations

import base64
import functools
import html
import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from tqdm import tqdm

from eadrl.figures import KNOTS_PER_M_S, pairwise_distances, tracks_by_agent
from eadrl.io import save_figure_atomic, write_text_atomic

#: resolution of every figure [dots per inch]
DPI = 90
#: number of equal step bins for the training-episode returns and the losses (their steps differ between seeds)
N_STEP_BINS = 40
#: the suite whose per-kind crash rates are drawn (Fig. 4l)
ADVERSE_SUITE = "road-adverse"
#: the ``metrics.json`` metric holding the share of crashed episodes
CRASH_METRIC = "crash"
#: the car metrics of the violins (Fig. 4i-k): ``episodes.csv`` column, axis label
ROAD_METRICS = (
    ("mean_speed_m_s", "mean speed [m/s]"),
    ("lateral_error_rms_m", "lateral error rms [m]"),
    ("jerk_rms_m_s3", "jerk rms [m/s³]"),
    ("yaw_rate_rms_rad_s", "yaw rate rms [rad/s]"),
    ("min_gap_m", "min bumper gap [m]"),
    ("ttc_exposure_s", "TTC exposure [s]"),
)
WORLDS = ("sea", "road")
STAGE_COLUMNS = {1: "function_learning", 2: "optimisation_learning"}
STAGE_LINESTYLES = {0: "-", 1: "-", 2: "--"}
STEP_COLUMN = "time/total_timesteps"
#: the ``steps.csv`` columns the sea traces read
TRACE_COLUMNS = ("episode", "agent", "time_s", "x_m", "y_m", "heading_rad", "speed_m_s")
EXPECTED = "a training run folder (job.json), a folder holding some at any depth, or an evaluation folder (metrics.json)"
PAGE_STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 72em; color: #222; }
h2 { border-bottom: 1px solid #999; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #eee; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figcaption { font-size: 0.85em; max-width: 40em; }
img { max-width: 100%; }
"""


@dataclass(frozen=True)
class TrainingRun:
    """One training run folder: what ``job.json`` says and the tables beside it (``None`` where absent)."""

    path: Path
    algorithm: str
    env: str
    seed: int
    steps: int
    done: dict[str, Any] | None
    evaluations: pd.DataFrame | None
    episodes: pd.DataFrame | None
    progress: pd.DataFrame | None


@dataclass(frozen=True)
class EvaluationRun:
    """One evaluation folder (one policy on one suite): ``metrics.json`` and its tables (``None`` where absent)."""

    path: Path
    suite: str
    world: str
    policy: str
    n_episodes: int
    aggregates: dict[str, dict[str, float]]
    by_kind: dict[str, dict[str, dict[str, float]]]
    episodes: pd.DataFrame | None
    steps: pd.DataFrame | None


@dataclass(frozen=True)
class _FigureJob:
    """A figure to draw into ``name`` (a PNG file name) with its caption."""

    name: str
    caption: str
    draw: Callable[[], Figure]


@dataclass
class _Section:
    """A part of the page: its heading, its tables (HTML) and its figures."""

    title: str
    tables: list[str] = field(default_factory=list)
    figures: list[_FigureJob] = field(default_factory=list)


# ---------------------------------------------------------------------------------------------------- reading


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON ({error})") from error
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def _read_csv(path: Path, columns: Sequence[str] = ()) -> pd.DataFrame | None:
    """The table, or ``None`` when the file is missing or has no rows.

    :param path: the CSV file
    :param columns: columns the table must have
    """
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return None
    missing = [column for column in columns if column not in frame]
    if missing:
        raise ValueError(f"{path}: missing columns {', '.join(missing)}")
    return frame if len(frame) else None


def _required(data: dict[str, Any], keys: Sequence[str], path: Path) -> None:
    missing = [key for key in keys if key not in data]
    if missing:
        raise ValueError(f"{path}: missing {', '.join(missing)}")


def load_training_run(path: Path) -> TrainingRun:
    """Read a training run folder; the CSV files and ``done.json`` are optional.

    :param path: the folder holding ``job.json``
    """
    job = _read_json(path / "job.json")
    _required(job, ("algorithm", "env", "seed", "steps"), path / "job.json")
    done = _read_json(path / "done.json") if (path / "done.json").is_file() else None
    return TrainingRun(
        path=path,
        algorithm=str(job.get("label") or job["algorithm"]),  # a labelled variant (ablation) is its own curve
        env=str(job["env"]),
        seed=int(job["seed"]),
        steps=int(job["steps"]),
        done=done,
        evaluations=_read_csv(path / "evaluations.csv", ("step", "return")),
        episodes=_read_csv(path / "training_episodes.csv", ("step", "return")),
        progress=_read_csv(path / "progress.csv"),
    )


def load_evaluation(path: Path) -> EvaluationRun:
    """Read an evaluation folder; ``episodes.csv`` and ``steps.csv`` are optional.

    :param path: the folder holding ``metrics.json``
    """
    metrics = _read_json(path / "metrics.json")
    _required(metrics, ("suite", "world", "policy", "n_episodes", "aggregates"), path / "metrics.json")
    if metrics["world"] not in WORLDS:
        raise ValueError(f"{path / 'metrics.json'}: world must be one of {WORLDS}, got {metrics['world']!r}")
    return EvaluationRun(
        path=path,
        suite=str(metrics["suite"]),
        world=str(metrics["world"]),
        policy=str(metrics["policy"]),
        n_episodes=int(metrics["n_episodes"]),
        aggregates=dict(metrics["aggregates"]),
        by_kind=dict(metrics.get("by_kind", {})),
        episodes=_read_csv(path / "episodes.csv", ("episode", "kind", "agent")),
        steps=_read_csv(path / "steps.csv", TRACE_COLUMNS),
    )


def find_inputs(run_dirs: Sequence[Path]) -> tuple[list[TrainingRun], list[EvaluationRun]]:
    """The training runs (folders with ``job.json``) and evaluations (folders with ``metrics.json``) at or below
    each given folder.

    :param run_dirs: folders to search
    :return: the runs sorted by (env, algorithm, seed), the evaluations by (suite, policy)
    """
    if not run_dirs:
        raise ValueError(f"run_dirs: expected at least one folder: {EXPECTED}")
    run_paths: set[Path] = set()
    evaluation_paths: set[Path] = set()
    for given in map(Path, run_dirs):
        if not given.is_dir():
            raise ValueError(f"run_dirs: {given} is not a folder; expected {EXPECTED}")
        runs = {p.parent.resolve() for p in given.rglob("job.json")}
        evaluations = {p.parent.resolve() for p in given.rglob("metrics.json")}
        if not runs and not evaluations:
            raise ValueError(f"run_dirs: {given} holds no job.json or metrics.json; expected {EXPECTED}")
        run_paths |= runs
        evaluation_paths |= evaluations
    training = sorted(map(load_training_run, run_paths), key=lambda r: (r.env, r.algorithm, r.seed))
    evaluated = sorted(map(load_evaluation, evaluation_paths), key=lambda e: (e.suite, e.policy))
    _check_unique([((r.env, r.algorithm, r.seed), r.path) for r in training], "training runs of (env, algorithm, seed)")
    _check_unique([((e.suite, e.policy), e.path) for e in evaluated], "evaluations of (suite, policy)")
    return training, evaluated


def _check_unique(items: list[tuple[tuple[Any, ...], Path]], what: str) -> None:
    seen: dict[tuple[Any, ...], Path] = {}
    for key, path in items:
        if key in seen:
            raise ValueError(f"run_dirs: two {what} {key}: {seen[key]} and {path}; give one of them")
        seen[key] = path


# ---------------------------------------------------------------------------------------------------- statistics


def step_bins(steps: np.ndarray, max_step: float, n_bins: int = N_STEP_BINS) -> np.ndarray:
    """The centre of the equal-width bin over [0, ``max_step``] holding each step (the last bin is closed).

    :param steps: env steps
    :param max_step: the right edge of the last bin [env steps]
    :param n_bins: number of bins
    """
    width = max(float(max_step), 1.0) / n_bins
    index = np.clip(np.floor(np.asarray(steps, dtype=float) / width), 0, n_bins - 1)
    return (index + 0.5) * width


def across_seeds(samples: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard deviation across seeds of the per-seed means at each x.

    :param samples: columns ``seed``, ``x``, ``value`` (several rows per seed and x are averaged first)
    :return: index x (sorted), columns ``mean``, ``std`` (ddof 1; 0 where one seed has data) and ``n_seeds``
    """
    per_seed = samples.dropna(subset=["value"]).groupby(["x", "seed"])["value"].mean()
    stats = per_seed.groupby(level="x").agg(["mean", "std", "count"])
    return pd.DataFrame({"mean": stats["mean"], "std": stats["std"].fillna(0.0), "n_seeds": stats["count"]})


def closest_approach_episode(steps: pd.DataFrame) -> tuple[Any, float | None]:
    """The episode whose agents came closest to each other (centre distance), or the first one when no episode
    has two agents.

    :param steps: trace rows (``episode``, ``agent``, ``time_s``, ``x_m``, ``y_m``, ...)
    :return: the episode and its closest approach [m] (``None`` when no episode has a pair of agents)
    """
    if not len(steps):
        raise ValueError("steps: expected trace rows, got an empty table")
    episodes = sorted(steps["episode"].unique())
    best: tuple[Any, float | None] = (episodes[0], None)
    for episode in episodes:
        distances = _episode_distances(steps, episode)[1]
        values = np.concatenate([np.zeros(0), *distances.values()])
        values = values[np.isfinite(values)]
        if values.size and (best[1] is None or values.min() < best[1]):
            best = (episode, float(values.min()))
    return best


def _episode_tracks(steps: pd.DataFrame, episode: Any) -> dict[str, dict[str, np.ndarray]]:
    rows = steps[steps["episode"] == episode].sort_values(["agent", "time_s"])
    return tracks_by_agent([{str(k): v for k, v in row.items()} for row in rows.to_dict("records")])


def _episode_distances(steps: pd.DataFrame, episode: Any) -> tuple[np.ndarray, dict[tuple[str, str], np.ndarray]]:
    tracks = _episode_tracks(steps, episode)
    if len(tracks) < 2:
        return np.zeros(0), {}
    return pairwise_distances(tracks)


# ---------------------------------------------------------------------------------------------------- figures


#: widest figure [in]: more groups make the boxes narrower, not the page wider
MAX_WIDTH_IN = 14.0


def _figure(n_rows: int = 1, n_cols: int = 1, width_in: float = 6.4, row_height_in: float = 2.8) -> tuple[Figure, Any]:
    figure = Figure(figsize=(width_in, row_height_in * n_rows), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure, figure.subplots(n_rows, n_cols, squeeze=False)


def _colours(names: Sequence[str]) -> dict[str, str]:
    """A colour per name, distinct for up to 20 names: matplotlib's default cycle up to 10, then tab20's."""
    unique = sorted(set(names))
    if len(unique) <= 10:
        return {name: f"C{k}" for k, name in enumerate(unique)}
    tab20 = colormaps["tab20"]
    palette = [to_hex(tab20(k)) for k in range(tab20.N)]
    return {name: palette[k % len(palette)] for k, name in enumerate(unique)}


def _legend(axes: Axes, **kwargs: Any) -> None:
    """A legend right of the axes: it never hides data, and matplotlib need not search for a free spot."""
    axes.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5), **kwargs)


def _draw_band(axes: Axes, stats: pd.DataFrame, colour: str, label: str, linestyle: str = "-") -> None:
    x = stats.index.to_numpy(dtype=float)
    mean, std = stats["mean"].to_numpy(), stats["std"].to_numpy()
    axes.plot(x, mean, color=colour, linestyle=linestyle, label=label)
    axes.fill_between(x, mean - std, mean + std, color=colour, alpha=0.2, linewidth=0)


def _evaluation_samples(runs: Sequence[TrainingRun]) -> pd.DataFrame:
    frames = [
        pd.DataFrame({"algorithm": r.algorithm, "seed": r.seed, "x": r.evaluations["step"], "value": r.evaluations["return"]})
        for r in runs
        if r.evaluations is not None
    ]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _training_samples(runs: Sequence[TrainingRun]) -> pd.DataFrame:
    with_episodes = [r for r in runs if r.episodes is not None]
    if not with_episodes:
        return pd.DataFrame()
    max_step = max(float(r.episodes["step"].max()) for r in with_episodes if r.episodes is not None)
    frames = [
        pd.DataFrame(
            {
                "algorithm": r.algorithm,
                "seed": r.seed,
                "x": step_bins(r.episodes["step"].to_numpy(), max_step),
                "value": r.episodes["return"],
            }
        )
        for r in with_episodes
        if r.episodes is not None
    ]
    return pd.concat(frames, ignore_index=True)


def draw_reward_bands(env: str, runs: Sequence[TrainingRun]) -> Figure:
    """Fig. 4a/4g: per algorithm, the evaluation return and the training episode return (binned by step), mean
    ± std across seeds, over env steps.

    :param env: the env id (for the title)
    :param runs: the env's training runs, with evaluations or training episodes
    """
    panels = [
        (f"{env}: evaluation return, mean ± std across seeds", _evaluation_samples(runs)),
        (f"training episode return ({N_STEP_BINS} step bins), mean ± std across seeds", _training_samples(runs)),
    ]
    panels = [(title, samples) for title, samples in panels if len(samples)]
    colours = _colours([r.algorithm for r in runs])
    figure, axes = _figure(len(panels))
    for panel, (title, samples) in zip(axes[:, 0], panels, strict=True):
        for algorithm, group in samples.groupby("algorithm", sort=True):
            stats = across_seeds(group)
            _draw_band(panel, stats, colours[str(algorithm)], f"{algorithm} ({group['seed'].nunique()} seeds)")
        panel.set_title(title, fontsize=9)
        panel.set_ylabel("return")
        _legend(panel)
    axes[-1, 0].set_xlabel("env steps")
    return figure


def loss_samples(runs: Sequence[TrainingRun], kind: str) -> pd.DataFrame:
    """Long table (algorithm, stage, seed, x, value) of one loss (``critic`` or ``actor``): EADRL's per-stage
    columns where the run logged them (stage 1 and 2), else ``train/<kind>_loss`` (stage 0)."""
    with_progress = [r for r in runs if r.progress is not None and STEP_COLUMN in r.progress]
    if not with_progress:
        return pd.DataFrame()
    max_step = max(float(r.progress[STEP_COLUMN].max()) for r in with_progress if r.progress is not None)
    frames = []
    for run in with_progress:
        progress = run.progress
        assert progress is not None
        staged = {s: f"{prefix}/{kind}_loss" for s, prefix in STAGE_COLUMNS.items() if f"{prefix}/{kind}_loss" in progress}
        columns = staged or ({0: f"train/{kind}_loss"} if f"train/{kind}_loss" in progress else {})
        x = step_bins(progress[STEP_COLUMN].to_numpy(), max_step)
        for stage, column in columns.items():
            frames.append(
                pd.DataFrame({"algorithm": run.algorithm, "stage": stage, "seed": run.seed, "x": x, "value": progress[column]})
            )
    samples = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return samples.dropna(subset=["value"]) if len(samples) else samples


def _switch_steps(runs: Sequence[TrainingRun]) -> dict[str, list[float]]:
    """The ``eadrl/switch_step`` of each run that logged one, per algorithm [env steps]."""
    steps: dict[str, list[float]] = {}
    for run in runs:
        if run.progress is not None and "eadrl/switch_step" in run.progress:
            logged = pd.to_numeric(run.progress["eadrl/switch_step"], errors="coerce").dropna()
            if len(logged):
                steps.setdefault(run.algorithm, []).append(float(logged.iloc[0]))
    return steps


def draw_losses(env: str, runs: Sequence[TrainingRun]) -> Figure:
    """Fig. 4d/4h: critic (and actor) loss over env steps, mean ± std across seeds; EADRL's function learning
    stage solid, its optimisation learning stage dashed, each seed's switch step dotted.

    :param env: the env id (for the title)
    :param runs: the env's training runs, some with a ``progress.csv``
    """
    panels = [(kind, samples) for kind in ("critic", "actor") if len(samples := loss_samples(runs, kind))]
    colours = _colours([r.algorithm for r in runs])
    switches = _switch_steps(runs)
    figure, axes = _figure(len(panels))
    for panel, (kind, samples) in zip(axes[:, 0], panels, strict=True):
        for (algorithm, stage), group in samples.groupby(["algorithm", "stage"], sort=True):
            stage_id = cast(int, stage)
            label = f"{algorithm}" + (f" stage {stage_id}" if stage_id else "")
            _draw_band(panel, across_seeds(group), colours[str(algorithm)], label, STAGE_LINESTYLES[stage_id])
        for algorithm, steps in switches.items():
            for k, step in enumerate(sorted(steps)):
                switch_label = f"{algorithm} switch" if k == 0 else None
                panel.axvline(step, color=colours[algorithm], linestyle=":", linewidth=1.0, label=switch_label)
        if (samples["value"] > 0).all():
            panel.set_yscale("log")
        panel.set_ylabel(f"{kind} loss")
        panel.set_title(f"{env}: {kind} loss ({N_STEP_BINS} step bins), mean ± std across seeds", fontsize=9)
        _legend(panel)
    axes[-1, 0].set_xlabel("env steps")
    return figure


def _trace_note(evaluation: EvaluationRun, episode: Any, closest_m: float | None) -> str:
    n = evaluation.steps["episode"].nunique() if evaluation.steps is not None else 0
    if closest_m is None:
        return f"episode {episode} (first of {n}; no pair of vessels)"
    return f"episode {episode}: closest approach {closest_m:.0f} m of {n} episodes"


def draw_sea_trace(evaluation: EvaluationRun, quantity: str, episode: Any, note: str) -> Figure:
    """Fig. 4b/4c/4e: vessel speeds [kn], unwrapped headings [deg] or pairwise encounter distances [m] over time
    in one episode.

    :param evaluation: a sea evaluation with ``steps.csv``
    :param quantity: ``speeds``, ``headings`` or ``distances``
    :param episode: the episode to draw
    :param note: which episode this is and why (for the title)
    """
    assert evaluation.steps is not None
    figure, axes = _figure()
    panel = axes[0, 0]
    if quantity == "distances":
        times, distances = _episode_distances(evaluation.steps, episode)
        for (a, b), values in distances.items():
            panel.plot(times / 60.0, values, label=f"{a}-{b}")
        panel.set_yscale("log")
        panel.set_ylabel("encounter distance [m]")
    else:
        for agent, track in _episode_tracks(evaluation.steps, episode).items():
            if quantity == "speeds":
                values = track["speed_m_s"] * KNOTS_PER_M_S
            else:
                values = np.rad2deg(np.unwrap(track["heading_rad"].astype(float)))
            panel.plot(track["time_s"] / 60.0, values, label=agent)
        panel.set_ylabel("speed [kn]" if quantity == "speeds" else "heading, unwrapped [deg]")
    panel.set_xlabel("time [min]")
    panel.set_title(f"{evaluation.policy} on {evaluation.suite}: {quantity}, {note}", fontsize=9)
    _legend(panel)
    return figure


def _grouped_positions(n_groups: int, n_members: int) -> np.ndarray:
    """x of member j in group i: i + (j - (n - 1) / 2) * width, groups one unit apart; shape (n_groups, n_members)."""
    width = 0.8 / n_members
    return np.arange(n_groups)[:, None] + (np.arange(n_members)[None, :] - (n_members - 1) / 2.0) * width


def draw_trajectory_errors(suite: str, evaluations: Sequence[EvaluationRun]) -> Figure:
    """Fig. 4f: trajectory length error (driven minus nominal path length) [m] of every vessel, a box per
    scenario kind and policy.

    :param suite: the suite (for the title)
    :param evaluations: the suite's sea evaluations with ``episodes.csv``
    """
    rows = pd.concat(
        [e.episodes.assign(policy=e.policy) for e in evaluations if e.episodes is not None], ignore_index=True
    ).dropna(subset=["trajectory_length_error_m"])
    kinds = sorted(rows["kind"].astype(str).unique())
    policies = sorted(rows["policy"].unique())
    colours = _colours(policies)
    positions = _grouped_positions(len(kinds), len(policies))
    figure, axes = _figure(width_in=min(MAX_WIDTH_IN, max(6.4, 0.35 * len(kinds) * len(policies))), row_height_in=3.6)
    panel = axes[0, 0]
    for i, kind in enumerate(kinds):
        for j, policy in enumerate(policies):
            values = rows.loc[(rows["kind"].astype(str) == kind) & (rows["policy"] == policy), "trajectory_length_error_m"]
            if len(values):
                boxes = panel.boxplot(
                    [values.to_numpy(dtype=float)],
                    positions=[positions[i, j]],
                    widths=0.7 * 0.8 / len(policies),
                    patch_artist=True,
                    flierprops={"markersize": 3},
                )
                boxes["boxes"][0].set_facecolor(colours[policy])
    panel.set_xticks(range(len(kinds)), kinds, fontsize=7, rotation=20)
    panel.set_ylabel("trajectory length error [m]")
    panel.set_title(f"{suite}: trajectory length error per vessel and episode", fontsize=9)
    _legend(panel, handles=[Patch(color=colours[p], label=p) for p in policies])
    return figure


def draw_road_metrics(suite: str, evaluations: Sequence[EvaluationRun]) -> Figure:
    """Fig. 4i-k: violins of the car metrics per policy (median line, 25-75 % box, outliers as dots).

    :param suite: the suite (for the title)
    :param evaluations: the suite's road evaluations with ``episodes.csv``
    """
    with_episodes = [e for e in evaluations if e.episodes is not None]
    colours = _colours([e.policy for e in with_episodes])
    figure, axes = _figure(2, 3, width_in=min(MAX_WIDTH_IN, max(9.0, 1.2 * 3 * len(with_episodes))), row_height_in=2.6)
    for panel, (column, label) in zip(axes.ravel(), ROAD_METRICS, strict=True):
        data = []
        for k, evaluation in enumerate(with_episodes):
            assert evaluation.episodes is not None
            values = pd.to_numeric(evaluation.episodes.get(column, pd.Series(dtype=float)), errors="coerce").to_numpy()
            values = values[np.isfinite(values)]
            if values.size:
                data.append((k, evaluation.policy, values))
        if not data:
            panel.text(0.5, 0.5, "no data", ha="center", va="center", transform=panel.transAxes)
        else:
            positions = [k for k, _, _ in data]
            parts = panel.violinplot([v for _, _, v in data], positions=positions, showmedians=True, showextrema=False)
            for body, (_, policy, _) in zip(parts["bodies"], data, strict=True):
                body.set_facecolor(colours[policy])
            panel.boxplot([v for _, _, v in data], positions=positions, widths=0.12, flierprops={"markersize": 2})
        panel.set_xticks(range(len(with_episodes)), [e.policy for e in with_episodes], fontsize=7)
        panel.set_ylabel(label, fontsize=8)
    figure.suptitle(f"{suite}: car metrics per episode", fontsize=9)
    return figure


def draw_crash_rates(suite: str, evaluations: Sequence[EvaluationRun]) -> Figure:
    """Fig. 4l: crash rate per scenario kind and policy with the bootstrap interval of ``metrics.json``, and,
    where crashes happened, the share of episodes per crash type.

    :param suite: the adverse suite (for the title)
    :param evaluations: the suite's road evaluations
    """
    kinds = sorted({kind for e in evaluations for kind, m in e.by_kind.items() if CRASH_METRIC in m})
    types = _crash_type_rates(evaluations)
    colours = _colours([e.policy for e in evaluations])
    figure, axes = _figure(1 + bool(len(types)))
    positions = _grouped_positions(len(kinds), len(evaluations))
    width = 0.8 / len(evaluations)
    panel = axes[0, 0]
    for j, evaluation in enumerate(evaluations):
        for i, kind in enumerate(kinds):
            stat = evaluation.by_kind.get(kind, {}).get(CRASH_METRIC)
            if stat is not None:
                mean = float(stat["mean"])
                error = [[mean - float(stat["low"])], [float(stat["high"]) - mean]]
                label = evaluation.policy if i == 0 else None
                panel.bar(positions[i, j], mean, width, yerr=error, capsize=2, color=colours[evaluation.policy], label=label)
    panel.set_xticks(range(len(kinds)), kinds, fontsize=7, rotation=20)
    panel.set_ylabel("crash rate")
    panel.set_title(f"{suite}: crash rate per scenario kind (bootstrap interval)", fontsize=9)
    _legend(panel)
    if len(types):
        panel = axes[1, 0]
        type_positions = _grouped_positions(len(types.columns), len(types.index))
        for j, policy in enumerate(types.index):
            panel.bar(
                type_positions[:, j],
                types.loc[policy].to_numpy(),
                width=0.8 / len(types.index),
                color=colours[policy],
                label=policy,
            )
        panel.set_xticks(range(len(types.columns)), list(types.columns), fontsize=7)
        panel.set_ylabel("share of episodes")
        panel.set_title("crash rate per crash type", fontsize=9)
        _legend(panel)
    return figure


def _crash_type_rates(evaluations: Sequence[EvaluationRun]) -> pd.DataFrame:
    """Share of the (episode, agent) rows per crash type: index policy, columns crash types (empty: no crash)."""
    rates = {}
    for evaluation in evaluations:
        episodes = evaluation.episodes
        if episodes is not None and "crash_type" in episodes:
            types = episodes["crash_type"].dropna().astype(str)
            rates[evaluation.policy] = types[types != ""].value_counts() / len(episodes)
    return pd.DataFrame(rates).T.fillna(0.0).sort_index(axis=1) if rates else pd.DataFrame()


# ---------------------------------------------------------------------------------------------------- HTML


def _file_part(name: str) -> str:
    """A name safe in a file name: runs of other characters than letters, digits, ``.``, ``_`` and ``-`` become ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _number(value: Any) -> str:
    """A value for a table cell: 4 significant digits, whole numbers from 10 000 on, ``n/a`` when not finite."""
    number = math.nan if value is None else float(value)
    if not math.isfinite(number):
        return "n/a"
    return f"{number:.0f}" if abs(number) >= 1e4 else f"{number:.4g}"


def _interval(stat: Any) -> str:
    """``mean [low, high]`` of a metric dict, or the number itself."""
    if isinstance(stat, dict):
        return f"{_number(stat.get('mean'))} [{_number(stat.get('low'))}, {_number(stat.get('high'))}]"
    return _number(stat)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], caption: str) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>\n" for row in rows)
    return f"<table>\n<caption>{html.escape(caption)}</caption>\n<tr>{head}</tr>\n{body}</table>\n"


def _final_evaluation(run: TrainingRun) -> tuple[str, str]:
    """The last evaluation step and the mean return of its episodes (``n/a`` without evaluations)."""
    if run.evaluations is None:
        return "n/a", "n/a"
    last = run.evaluations["step"].max()
    return _number(last), _number(run.evaluations.loc[run.evaluations["step"] == last, "return"].mean())


def _runs_table(env: str, runs: Sequence[TrainingRun]) -> str:
    switches = {(r.algorithm, r.seed): s[0] for r in runs if (s := _switch_steps([r]).get(r.algorithm))}
    rows = []
    for run in runs:
        done = (
            f"yes ({_number(run.done.get('steps'))} steps, {_number(run.done.get('wall_s'))} s)"
            if run.done is not None
            else "no"
        )
        rows.append(
            [
                run.algorithm,
                str(run.seed),
                str(run.steps),
                done,
                *_final_evaluation(run),
                _number(switches.get((run.algorithm, run.seed))),
            ]
        )
    header = ["algorithm", "seed", "steps", "done", "last evaluation step", "final eval return", "switch step"]
    return _table(header, rows, f"{env}: training runs (final eval return: mean over the last evaluation's episodes)")


def _stability_tables(env: str, runs: Sequence[TrainingRun]) -> list[str]:
    """A table per ``stability.json`` (written by ``eadrl compare`` beside the env's algorithm folders,
    ``<out>/<env>/stability.json``): a row per metric, a column per algorithm."""
    from eadrl.evaluation.compare import stability_table

    tables = []
    for path in sorted({r.path.parent.parent / "stability.json" for r in runs}):
        if not path.is_file():
            continue
        stability = _read_json(path)
        algorithms = stability.get("algorithms")
        if not isinstance(algorithms, dict) or not all(isinstance(entry, dict) for entry in algorithms.values()):
            raise ValueError(f"{path}: expected {{'algorithms': {{algorithm: {{metric: ...}}}}}} as eadrl compare writes it")
        columns = {name: stability_table(entry) for name, entry in sorted(algorithms.items())}
        metrics = list(dict.fromkeys(m for table in columns.values() for m in table))
        rows = [[m, *(_cell(table.get(m)) for table in columns.values())] for m in metrics]
        baseline = stability.get("baseline") or {}
        caption = f"{env}: stability across seeds, mean [95% bootstrap interval]"
        if baseline:
            caption += f"; best classical baseline {baseline.get('policy')}: {_number(baseline.get('mean_return'))}"
        tables.append(_table(["metric", *columns], rows, caption))
    return tables


def _cell(value: Any) -> str:
    """A table cell of a metric dict, a number or a text."""
    return value if isinstance(value, str) else _interval(value)


def _aggregates_table(suite: str, evaluations: Sequence[EvaluationRun]) -> str:
    metrics = list(dict.fromkeys(m for e in evaluations for m in e.aggregates))
    rows = [[e.policy, str(e.n_episodes), *(_interval(e.aggregates.get(m)) for m in metrics)] for e in evaluations]
    return _table(["policy", "episodes", *metrics], rows, f"{suite}: aggregate metrics, mean [low, high] (bootstrap interval)")


def _training_section(env: str, runs: Sequence[TrainingRun]) -> _Section:
    section = _Section(f"Training: {env}", [_runs_table(env, runs), *_stability_tables(env, runs)])
    if any(r.evaluations is not None or r.episodes is not None for r in runs):
        section.figures.append(
            _FigureJob(
                f"reward_bands_{_file_part(env)}.png",
                "Rewards during training, mean ± std across seeds (paper Fig. 4a/4g).",
                functools.partial(draw_reward_bands, env, runs),
            )
        )
    if any(len(loss_samples([r], "critic")) or len(loss_samples([r], "actor")) for r in runs):
        section.figures.append(
            _FigureJob(
                f"losses_by_stage_{_file_part(env)}.png",
                "Training losses per stage, mean ± std across seeds, EADRL's switch steps dotted (paper Fig. 4d/4h).",
                functools.partial(draw_losses, env, runs),
            )
        )
    return section


def _sea_figures(suite: str, evaluations: Sequence[EvaluationRun]) -> list[_FigureJob]:
    jobs = []
    captions = {
        "speeds": "Vessel speeds (paper Fig. 4b).",
        "headings": "Vessel headings, unwrapped (paper Fig. 4c).",
        "distances": "Encounter distances between vessels (paper Fig. 4e).",
    }
    for evaluation in evaluations:
        if evaluation.steps is None:
            continue
        episode, closest_m = closest_approach_episode(evaluation.steps)
        note = _trace_note(evaluation, episode, closest_m)
        for quantity, caption in captions.items():
            if quantity != "distances" or closest_m is not None:
                name = f"sea_{quantity}_{_file_part(evaluation.policy)}_{_file_part(suite)}.png"
                jobs.append(_FigureJob(name, caption, functools.partial(draw_sea_trace, evaluation, quantity, episode, note)))
    with_errors = [
        e
        for e in evaluations
        if e.episodes is not None
        and "trajectory_length_error_m" in e.episodes
        and e.episodes["trajectory_length_error_m"].notna().any()
    ]
    if with_errors:
        jobs.append(
            _FigureJob(
                f"sea_trajectory_errors_{_file_part(suite)}.png",
                "Trajectory length errors per scenario kind and policy (paper Fig. 4f).",
                functools.partial(draw_trajectory_errors, suite, with_errors),
            )
        )
    return jobs


def _road_figures(suite: str, evaluations: Sequence[EvaluationRun]) -> list[_FigureJob]:
    jobs = []
    if any(e.episodes is not None for e in evaluations):
        jobs.append(
            _FigureJob(
                f"road_metrics_{_file_part(suite)}.png",
                "Car metrics per policy (paper Fig. 4i-k).",
                functools.partial(draw_road_metrics, suite, evaluations),
            )
        )
    if suite == ADVERSE_SUITE and any(CRASH_METRIC in m for e in evaluations for m in e.by_kind.values()):
        jobs.append(
            _FigureJob(
                f"road_crash_rates_{_file_part(suite)}.png",
                "Adverse scenarios: crash rate per kind and per crash type (paper Fig. 4l).",
                functools.partial(draw_crash_rates, suite, evaluations),
            )
        )
    return jobs


def _evaluation_section(suite: str, evaluations: Sequence[EvaluationRun]) -> _Section:
    worlds = {e.world for e in evaluations}
    if len(worlds) > 1:
        raise ValueError(
            f"run_dirs: suite {suite!r} is evaluated in several worlds {sorted(worlds)}: {[str(e.path) for e in evaluations]}"
        )
    world = worlds.pop()
    figures = _sea_figures(suite, evaluations) if world == "sea" else _road_figures(suite, evaluations)
    return _Section(f"Evaluation: {suite} ({world})", [_aggregates_table(suite, evaluations)], figures)


def _page(sections: Sequence[_Section], out: Path, n_runs: int, n_evaluations: int) -> str:
    parts = [
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>eadrl report</title>\n',
        f"<style>{PAGE_STYLE}</style>\n</head>\n<body>\n<h1>eadrl report</h1>\n",
        f"<p>{n_runs} training runs, {n_evaluations} evaluation folders.</p>\n",
    ]
    for section in sections:
        parts.append(f"<section>\n<h2>{html.escape(section.title)}</h2>\n")
        parts.extend(section.tables)
        for job in section.figures:
            data = base64.b64encode((out / job.name).read_bytes()).decode("ascii")
            parts.append(
                f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(job.name)}">'
                f"<figcaption>{html.escape(job.name)}: {html.escape(job.caption)}</figcaption></figure>\n"
            )
        parts.append("</section>\n")
    parts.append("</body>\n</html>\n")
    return "".join(parts)


def build_report(run_dirs: Sequence[Path], out: Path, progress: bool = True) -> Path:
    """Draw the figures of the runs and evaluations at or below ``run_dirs`` into ``out`` and write
    ``out/index.html``, one self-contained page (figures as data URIs, inline CSS, no scripts or links), and
    ``out/tables.md``, the key numbers as markdown (:func:`markdown_tables`).

    :param run_dirs: training run folders, folders holding them at any depth, or evaluation folders
    :param out: output folder (created)
    :param progress: show a progress bar over the figures
    :return: the path of ``index.html``
    """
    training, evaluated = find_inputs(run_dirs)
    sections = [_training_section(env, [r for r in training if r.env == env]) for env in sorted({r.env for r in training})]
    for suite in sorted({e.suite for e in evaluated}):
        sections.append(_evaluation_section(suite, [e for e in evaluated if e.suite == suite]))
    out.mkdir(parents=True, exist_ok=True)
    jobs = [job for section in sections for job in section.figures]
    for job in tqdm(jobs, desc="eadrl report", unit="figure", disable=not progress):
        save_figure_atomic(job.draw(), out / job.name)
    page = out / "index.html"
    write_text_atomic(page, _page(sections, out, len(training), len(evaluated)))
    write_text_atomic(out / "tables.md", markdown_tables(training, evaluated))
    return page


#: the metrics of the markdown tables, per world (every metric is in the HTML page)
MARKDOWN_METRICS: dict[str, tuple[str, ...]] = {
    "sea": ("arrived", "collision", "grounding", "off_path", "missed_destination", "timeout", "domain_violation",
            "min_distance_lengths", "colregs_violations_per_encounter", "colregs_give_way_compliance",
            "trajectory_length_error_m", "cross_track_rms_m", "heading_rate_rms_deg_s", "return"),
    "road": ("arrived", "crash", "off_road", "timeout", "ttc_exposure_s", "min_gap_m", "lateral_error_rms_m",
             "mean_speed_m_s", "yaw_rate_rms_rad_s", "jerk_rms_m_s3", "return"),
}  # fmt: skip


def _markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows]) + "\n"


def markdown_tables(training: Sequence[TrainingRun], evaluated: Sequence[EvaluationRun]) -> str:
    """The report's key numbers as markdown (``tables.md``): per evaluation suite, each policy's
    :data:`MARKDOWN_METRICS` as ``mean [low, high]``; per compared env, its ``stability.json``."""
    from eadrl.evaluation.compare import stability_table

    parts = []
    for suite in sorted({e.suite for e in evaluated}):
        runs = sorted((e for e in evaluated if e.suite == suite), key=lambda e: e.policy)
        metrics = MARKDOWN_METRICS[runs[0].world]
        rows = [[f"`{e.policy}`", str(e.n_episodes), *(_interval(e.aggregates.get(m)) for m in metrics)] for e in runs]
        parts.append(f"### {suite}\n\n" + _markdown(["policy", "episodes", *metrics], rows))
    for path in sorted({r.path.parent.parent / "stability.json" for r in training}):
        if path.is_file():
            stability = _read_json(path)
            columns = {name: stability_table(entry) for name, entry in sorted(stability["algorithms"].items())}
            labels = list(dict.fromkeys(m for table in columns.values() for m in table))
            rows = [[m, *(_cell(table.get(m)) for table in columns.values())] for m in labels]
            parts.append(f"### {stability['env']}: stability\n\n" + _markdown(["metric", *columns], rows))
    return "\n".join(parts)
