"""Multi-seed training and benchmark sweeps on Ray Tune.

    python -m agents.scale.sweep --config sweeps/smoke.yml --out DIR [--address auto] [--resume]

A sweep file (YAML, plain data) names a grid or a random search over trial parameters. Every trial runs
:func:`agents.learning.training.main` (what ``train.py`` runs: the same code path, no copy) into its trial
folder, then the benchmark (:mod:`agents.benchmark`) on the model the training kept, in the trial's wind
level and load setting. When all trials are done, the sweep writes

* ``DIR/results.csv``: one row per trial: its parameters, status, best checkpoint (relative to ``DIR``),
  benchmark metrics;
* ``DIR/summary.md``: the metrics by algorithm, wind level and load, mean ± std over the seeds;
* ``DIR/sweep.png``: each metric by algorithm and wind level, every seed a dot, the mean a bar;

(a failed trial's row says why in its ``error`` column) next to Ray Tune's own experiment folder ``DIR/<name>/`` (trial folders, logs, state). ``--resume``
restores that experiment and runs only the trials that have not finished. Local by default
(``ray.init()`` on this machine); ``--address auto`` joins a running cluster, whose nodes need this
package installed (``pip install -e ".[ray]"``) and a shared ``DIR`` (see the README).

Sweep file keys::

    name: smoke                      # experiment name (folder DIR/<name>)
    search: grid                     # grid (every combination) or random
    num_samples: 1                   # grid: repeats of the grid; random: number of trials
    max_concurrent: 2                # trials at once (default: as many as the CPUs allow)
    cpus_per_trial: 1
    parameters:                      # grid: lists of values; random: lists (choice) or {uniform|loguniform|randint: [lo, hi]}
      algo: [ppo, sac]               # train.py --algo
      seed: [0, 1, 2]                # train.py --seed
      wind_speed: [[0, 10], [0, 20]] # the trial's wind level (m/s range): training and benchmark
      randomize_load: [false, true]  # the trial's load setting: training and benchmark
      learning_rate: [3.0e-4]        # any other key: a hyperparameter override (train.py --override)
    train:                           # train.py options for every trial
      timesteps: 300000
      n_envs: 16
      config: {ppo: experiments/hyperparams/ppo_residual.yml, sac: sac.yml}  # a path or a shipped file
      overrides: {sac: {learning_starts: 1000}}   # per-algorithm hyperparameter overrides
    benchmark: {episodes: 20, seed: 1000}        # the paper track at the trial's wind level, selection seeds
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from crane_env.envs.tracks import SELECTION_SEEDS

from ..benchmark import resolve_tracks, summarise, write_outputs
from ..benchmark import run as run_benchmark
from ..cli_errors import CliParser
from ..learning import training

ENV_KEYS = ("wind_speed", "randomize_load")  # trial parameters that set the environment
SCRIPT_PARAMS = ("algo", "seed")  # trial parameters that are train.py options
TRAIN_OPTIONS = ("timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq")
METRICS = (
    "success_rate",
    "median_settle_excess",
    "median_residual_amplitude",
    "median_final_error",
    "median_max_sway",
)
METRIC_LABELS = {
    "success_rate": "success rate (strict)",
    "median_settle_excess": "median settle excess t_s − T* (s)",
    "median_residual_amplitude": "median residual oscillation (m)",
    "median_final_error": "median final error (m)",
    "median_max_sway": "median max sway (deg)",
}
SEARCHES = ("grid", "random")
DISTRIBUTIONS = ("uniform", "loguniform", "randint")

__all__ = [
    "error_text",
    "gather",
    "load_sweep",
    "main",
    "param_space",
    "run_trial",
    "train_trial",
    "trial_metrics",
]


# --- the sweep file ------------------------------------------------------------------------------
def load_sweep(path: Path) -> dict[str, Any]:
    """Read and check a sweep file (ValueError naming the key). Hyperparameter files are resolved as
    ``train.py --config`` does (:func:`agents.learning.training.resolve_config`: a path from the working
    directory, else a file shipped in the package) and made absolute, so trials find them whatever
    their working directory."""
    spec = training.read_yaml(path)  # ValueError naming the file and the line for malformed YAML
    if not isinstance(spec, dict):
        raise ValueError(f"sweep: {path} is not a mapping")
    unknown = set(spec) - {
        "name",
        "search",
        "num_samples",
        "max_concurrent",
        "cpus_per_trial",
        "parameters",
        "train",
        "benchmark",
    }
    if unknown:
        raise ValueError(f"sweep: unknown keys {sorted(unknown)}")
    spec.setdefault("name", Path(path).stem)
    spec.setdefault("search", "grid")
    spec.setdefault("num_samples", 1)
    spec.setdefault("cpus_per_trial", 1)
    for key in ("train", "benchmark"):
        if spec.get(key) is None:
            spec[key] = {}
        if not isinstance(spec[key], dict):
            raise ValueError(f"{key}: expected a mapping, got {spec[key]!r}")
    if not isinstance(spec["name"], str) or not spec["name"] or "/" in spec["name"]:
        raise ValueError(f"name: expected a folder name, got {spec['name']!r}")
    if spec["search"] not in SEARCHES:
        raise ValueError(f"search: expected one of {SEARCHES}, got {spec['search']!r}")
    for key in ("num_samples", "cpus_per_trial", "max_concurrent"):
        if key in spec and not _positive_int(spec[key]):
            raise ValueError(f"{key}: expected an integer >= 1, got {spec[key]!r}")
    params = spec.get("parameters")
    if not isinstance(params, dict) or "algo" not in params:
        raise ValueError("parameters: expected a mapping with at least 'algo'")
    for name, values in params.items():
        if isinstance(values, dict):
            if spec["search"] != "random" or len(values) != 1 or next(iter(values)) not in DISTRIBUTIONS:
                raise ValueError(
                    f"parameters: {name}: a distribution needs search: random and one of {DISTRIBUTIONS}"
                )
        elif not (isinstance(values, list) and values):
            raise ValueError(f"parameters: {name}: expected a non-empty list of values")
    for algo in params["algo"] if isinstance(params["algo"], list) else []:
        if algo not in ("ppo", "sac"):
            raise ValueError(f"parameters: algo: expected ppo or sac, got {algo!r}")
    train = spec["train"]
    unknown = set(train) - set(TRAIN_OPTIONS) - {"config", "overrides"}
    if unknown:
        raise ValueError(
            f"train: unknown keys {sorted(unknown)}; allowed are {sorted(TRAIN_OPTIONS + ('config', 'overrides'))}"
        )
    for key in TRAIN_OPTIONS:
        if key in train and not _positive_int(train[key]):
            raise ValueError(f"train: {key}: expected an integer >= 1, got {train[key]!r}")
    overrides = train.get("overrides") or {}
    if not isinstance(overrides, dict) or not all(isinstance(v, dict) for v in overrides.values()):
        raise ValueError(f"train: overrides: expected a mapping algo -> hyperparameters, got {overrides!r}")
    configs = train.get("config") or {}
    if not isinstance(configs, dict):
        raise ValueError("train: config: expected a mapping algo -> YAML file")
    train["config"] = {a: str(training.resolve_config(c).resolve()) for a, c in configs.items()}
    for a, c in train["config"].items():
        if not Path(c).exists():
            raise ValueError(f"train: config: {a}: {c} does not exist")
    bench = spec["benchmark"]
    unknown = set(bench) - {"episodes", "seed"}
    if unknown:
        raise ValueError(f"benchmark: unknown keys {sorted(unknown)}")
    if "episodes" in bench and not _positive_int(bench["episodes"]):
        raise ValueError(f"benchmark: episodes: expected an integer >= 1, got {bench['episodes']!r}")
    if "seed" in bench and not (_positive_int(bench["seed"]) or bench["seed"] == 0):
        raise ValueError(f"benchmark: seed: expected an integer >= 0, got {bench['seed']!r}")
    return spec


def _positive_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 1


def param_space(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Ray Tune's search space for the sweep's parameters, plus the fixed part every trial reads."""
    from ray import tune

    space: dict[str, Any] = {}
    for name, values in spec["parameters"].items():
        if isinstance(values, dict):
            ((kind, (lo, hi)),) = values.items()
            space[name] = getattr(tune, kind)(lo, hi)
        elif spec["search"] == "grid":
            space[name] = tune.grid_search(values)
        else:
            space[name] = tune.choice(values)
    space["_train"] = dict(spec["train"])
    space["_benchmark"] = dict(spec["benchmark"])
    return space


# --- one trial -------------------------------------------------------------------------------------
def train_argv(params: Mapping[str, Any], out: Path) -> list[str]:
    """The train.py command line of a trial (its parameters, the sweep's train options)."""
    fixed = params.get("_train", {})
    algo = params["algo"]
    argv = ["--algo", algo, "--seed", str(int(params.get("seed", 0))), "--out", str(out), "--no-progress"]
    for key in TRAIN_OPTIONS:
        if key in fixed:
            argv += [f"--{key.replace('_', '-')}", str(int(fixed[key]))]
    if algo in fixed.get("config", {}):
        argv += ["--config", fixed["config"][algo]]
    override: dict[str, Any] = dict((fixed.get("overrides") or {}).get(algo, {}))
    env = {k: params[k] for k in ENV_KEYS if k in params}
    if env:
        override["env_kwargs"] = env
        override["eval_env_kwargs"] = env
    for key, value in params.items():
        if key not in ENV_KEYS + SCRIPT_PARAMS and not key.startswith("_"):
            override[key] = value
    if override:
        argv += ["--override", json.dumps(override)]
    return argv


def trial_metrics(run: Path, params: Mapping[str, Any], out: Path | None = None) -> dict[str, float]:
    """Benchmark the model a train.py run kept on the paper track, at the trial's wind level and with
    its load setting, on selection seeds (a sweep chooses between configurations, so it never looks
    at evaluation seeds); the per-episode results go to ``out`` if given."""
    bench = params.get("_benchmark", {})
    env_kwargs = {k: params[k] for k in ENV_KEYS if k in params}
    if "wind_speed" in env_kwargs and not isinstance(env_kwargs["wind_speed"], (int, float)):
        env_kwargs["wind_speed"] = tuple(float(v) for v in env_kwargs["wind_speed"])
    first = int(bench.get("seed", SELECTION_SEEDS.start))
    seeds = list(range(first, first + int(bench.get("episodes", 20))))
    records = run_benchmark(
        [str(run)], resolve_tracks("paper"), seeds, workers=1, progress=False, env_kwargs=env_kwargs
    )
    if out is not None:
        summary = write_outputs(records, out, {"run": str(run), "env_kwargs": env_kwargs})
    else:
        summary = summarise(records)
    entry = summary["tracks"]["paper"][str(run)]
    return {
        "success_rate": entry["success_rate"],
        "settled": entry["successes"],
        "episodes": entry["episodes"],
        "median_settle_excess": entry["median_settle_excess"],
        "median_residual_amplitude": entry["median_residual_amplitude"],
        "median_final_error": entry["median_final_error"],
        "median_max_sway": entry["median_max_sway"],
    }


class _Tee(io.TextIOBase):
    """A text stream that writes through to ``stream`` and keeps the last few lines written."""

    def __init__(self, stream: Any) -> None:
        self.stream, self.tail = stream, ""

    def write(self, text: str) -> int:
        self.stream.write(text)
        self.tail = (self.tail + text)[-4000:]
        return len(text)

    def flush(self) -> None:
        self.stream.flush()

    def last_line(self) -> str:
        lines = [line.strip() for line in self.tail.splitlines() if line.strip()]
        return lines[-1] if lines else ""


def train_trial(argv: Sequence[str]) -> None:
    """Run :func:`agents.learning.training.main` on ``argv`` in this process; RuntimeError with the reason (the
    last line training wrote to stderr, e.g. argparse's message for a usage error) if it fails."""
    tee = _Tee(sys.stderr)
    try:
        with contextlib.redirect_stderr(tee):
            code: Any = training.main(list(argv))
    except SystemExit as exc:  # a usage error: argparse printed the reason and exited
        code = exc.code
    if code not in (0, None):
        raise RuntimeError(f"train.py exited with {code}: {tee.last_line() or 'no message'}")


def run_trial(params: dict[str, Any]) -> None:
    """Ray Tune's function trainable: the training into the trial folder, then the benchmark; reports once."""
    from ray import tune

    trial_dir = Path(tune.get_context().get_trial_dir())
    run = trial_dir / "run"
    start = time.time()
    argv = train_argv(params, run)
    if (run / "run.json").exists():  # a restarted trial continues its own run (a fresh one is refused)
        argv.append("--resume")
    train_trial(argv)
    metrics = trial_metrics(run, params, trial_dir / "benchmark")
    metrics["train_and_benchmark_s"] = time.time() - start
    tune.report(metrics)


# --- gathering -------------------------------------------------------------------------------------
def _param_text(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "-".join(f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in value)
    return str(value)


def error_text(error: BaseException | None) -> str:
    """One line saying why a trial failed: the trial's own exception (Ray wraps it in a RayTaskError
    whose text is a traceback), as ``Type: message``; "" for no error."""
    if not error:
        return ""
    cause = getattr(error, "cause", None)
    exc = cause if isinstance(cause, BaseException) else error
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    message = lines[-1] if lines else ""
    return f"{type(exc).__name__}: {message}"[:1000] if message else type(exc).__name__


def gather(grid: Any, parameters: Sequence[str], out: Path) -> list[dict[str, Any]]:
    """One row per trial of a Ray Tune ResultGrid: parameters, status, best checkpoint (relative to the
    sweep folder ``out``, so the table stays valid when the folder is moved or committed), metrics,
    and for a failed trial the reason (``error``)."""
    rows = []
    for result in grid:
        config = result.config or {}
        path = Path(result.path) if result.path else None
        metrics = result.metrics or {}
        row: dict[str, Any] = {"trial": path.name if path else ""}
        for p in parameters:
            row[p] = _param_text(config.get(p, ""))
        row["status"] = "error" if result.error else ("done" if "success_rate" in metrics else "incomplete")
        best = path / "run" / "best_model.zip" if path else None
        row["best_checkpoint"] = _below(best, out) if best is not None and best.exists() else ""
        for m in METRICS + ("settled", "episodes", "train_and_benchmark_s"):
            row[m] = metrics.get(m, "")
        row["error"] = error_text(result.error)
        rows.append(row)
    return sorted(rows, key=lambda r: tuple(str(r[p]) for p in parameters))


def _below(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` where it lies below it (Tune's trials do), else as it is."""
    try:
        return str(path.relative_to(root))
    except ValueError:
        return str(path)


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _groups(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[str, str, str], list[Mapping[str, Any]]]:
    out: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        if r["status"] != "done":
            continue
        out.setdefault(
            (str(r["algo"]), str(r.get("wind_speed", "")), str(r.get("randomize_load", ""))), []
        ).append(r)
    return out


def _mean_std(values: Sequence[float]) -> str:
    finite = [float(v) for v in values if v != "" and math.isfinite(float(v))]
    if not finite:
        return "n/a"
    if len(finite) == 1:
        return f"{finite[0]:.3g}"
    return f"{statistics.mean(finite):.3g} ± {statistics.stdev(finite):.2g}"


def summary_markdown(rows: Sequence[Mapping[str, Any]], spec: Mapping[str, Any]) -> str:
    """The metrics by algorithm, wind level and load setting, mean ± std over the seeds."""
    done = sum(r["status"] == "done" for r in rows)
    lines = [
        f"# Sweep `{spec['name']}`",
        "",
        (
            f"{done} of {len(rows)} trials done. Each trial: train.py, then the benchmark on the paper track "
            f"at the trial's level ({spec['benchmark'].get('episodes', 20)} episodes from seed "
            f"{spec['benchmark'].get('seed', SELECTION_SEEDS.start)}); "
            "mean ± std over the seeds (a settle excess is the median over the successful episodes)."
        ),
        "",
        "| algo | wind level (m/s) | randomize_load | seeds | "
        + " | ".join(METRIC_LABELS[m] for m in METRICS)
        + " |",
        "| --- | --- | --- | ---: | " + " | ".join("---:" for _ in METRICS) + " |",
    ]
    for (algo, wind, load), group in sorted(_groups(rows).items()):
        cells = [_mean_std([r[m] for r in group]) for m in METRICS]
        lines.append(
            f"| {algo} | {wind or 'default'} | {load or 'default'} | {len(group)} | "
            + " | ".join(cells)
            + " |"
        )
    failed = [r["trial"] for r in rows if r["status"] != "done"]
    if failed:
        lines += ["", f"Not done: {', '.join(failed)}."]
    return "\n".join(lines) + "\n"


def plot(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """Each metric by algorithm and wind level: a bar at the mean over seeds, a dot per seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _groups(rows)
    winds = sorted({w for _, w, _ in groups})
    series = sorted({(a, load) for a, _, load in groups})
    fig, axes = plt.subplots(1, len(METRICS), figsize=(4.2 * len(METRICS), 3.6), squeeze=False)
    width = 0.8 / max(1, len(series))
    for ax, metric in zip(axes[0], METRICS):
        for s, (algo, load) in enumerate(series):
            label = (
                algo
                if load in ("", "default") or len(series) == len({a for a, _ in series})
                else f"{algo}, load {load}"
            )
            for w, wind in enumerate(winds):
                vals = [
                    float(r[metric])
                    for r in groups.get((algo, wind, load), [])
                    if r[metric] != "" and math.isfinite(float(r[metric]))
                ]
                x = w + (s - (len(series) - 1) / 2) * width
                if vals:
                    ax.bar(
                        x,
                        statistics.mean(vals),
                        width * 0.9,
                        color=f"C{s}",
                        alpha=0.35,
                        label=label if w == 0 else None,
                    )
                    ax.plot([x] * len(vals), vals, "o", color=f"C{s}", ms=4)
        ax.set_xticks(range(len(winds)), [w or "default" for w in winds])
        ax.set_xlabel("wind level (m/s)")
        ax.set_title(METRIC_LABELS[metric], fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- the command ------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    parser = CliParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", type=Path, required=True, help="sweep file (e.g. sweeps/smoke.yml)")
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        help="sweep folder (results.csv, summary.md, sweep.png, Tune's state)",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray cluster address ('auto': the running cluster); default: a local Ray",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="restore the experiment in --out and run the unfinished trials only",
    )
    args = parser.parse_args(argv)
    try:
        spec = load_sweep(args.config)
    except (OSError, ValueError) as err:
        parser.error(str(err))

    import ray
    from ray import tune

    out = args.out.resolve()
    experiment = out / spec["name"]
    if experiment.exists() and not args.resume:
        parser.error(f"{experiment} exists: pass --resume to continue it, or another --out")
    try:  # the outputs must be writable before any trial runs
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        parser.error(f"--out: cannot write to {out}: {err.strerror or err}")
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    trainable = tune.with_resources(run_trial, {"cpu": spec["cpus_per_trial"]})
    if args.resume and tune.Tuner.can_restore(str(experiment)):
        print(f"sweep: resuming {experiment} (finished trials are kept)")
        tuner = tune.Tuner.restore(str(experiment), trainable, resume_unfinished=True, resume_errored=True)
    else:
        if args.resume:
            print(f"sweep: nothing to resume in {experiment}; starting it", file=sys.stderr)
        tuner = tune.Tuner(
            trainable,
            param_space=param_space(spec),
            tune_config=tune.TuneConfig(
                num_samples=spec["num_samples"], max_concurrent_trials=spec.get("max_concurrent")
            ),
            run_config=tune.RunConfig(name=spec["name"], storage_path=str(out), verbose=1),
        )
    grid = tuner.fit()

    rows = gather(grid, list(spec["parameters"]), out)
    write_csv(rows, out / "results.csv")
    (out / "summary.md").write_text(summary_markdown(rows, spec))
    if any(r["status"] == "done" for r in rows):
        plot(rows, out / "sweep.png")
    print((out / "summary.md").read_text())
    print(f"sweep: wrote {out / 'results.csv'}, {out / 'summary.md'}, {out / 'sweep.png'}")
    ray.shutdown()
    return 0 if all(r["status"] == "done" for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
