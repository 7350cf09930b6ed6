"""The CLI fuzz campaign: every command-line entry point driven with hostile arguments, configs and
damaged run folders, counting everything that is not a clean answer.

Each case is one command line of one entry point (``train.py``, ``python -m agents.benchmark``,
``select_checkpoint``, ``learning_curve``, the sweep, every ``experiments/*.py``), drawn at random
from hostile option values (zero, negative, non-finite, non-numeric, out of the seed ranges),
malformed or ill-typed configs and ``--override`` values, outputs that cannot be written, unknown
agents, and run folders damaged on purpose (truncated or mis-shaped ``evaluations.npz``, truncated
checkpoints, another run's checkpoints, garbage ``run.json`` and ``selection.json``). Now and then a
case is a short training into a fresh folder, or a ``--resume`` of one: the harness's only cases that
do work. Commands that would run episodes (the benchmark, select_checkpoint, the experiments) always
carry one bad argument, so they never run an episode (the benchmark's seeds are evaluation seeds).

Each case runs its ``main(argv)`` in this process (stdout and stderr captured, the working directory
a scratch folder) and is checked: no traceback, exit status 0 or 2, a refusal (2) reported on the last
line of stderr as ``prog: error: ...`` and with no file of the scratch folder changed, and after a
training no run's files mixed with another's (every checkpoint's identity is its run.json's).

Counted: cases per entry point, exits 0 and 2, and what must stay 0: tracebacks, other exit statuses,
refusals without the one-line error, files changed by a refusal, runs mixed. It exits 1 when one of
those is not 0. Deterministic for a seed (the trainings' wall times aside).

    python benchmarks/fuzz_cli.py --cases 500 [--seed 0] [--trainings 0.02] [--json out.json]
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import shutil
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
try:
    import agents
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))
    import agents

from agents.cli_errors import CliParser, at_least

#: A valid selection.json (the shipped ppo's), mutated by the cases.
SELECTION = ROOT / "agents" / "models" / "ppo_residual" / "selection.json"
#: A short PPO training (one 128-step rollout over 2 sub-environments).
SHORT_PPO = json.dumps({"n_steps": 64, "batch_size": 64})
TRAIN_FAST = ["--n-envs", "2", "--eval-freq", "128", "--eval-episodes", "1", "--checkpoint-freq", "128"]


def _pick(rng: np.random.Generator, options: list[Any]) -> Any:
    return options[int(rng.integers(len(options)))]


def _tree(folder: Path) -> dict[str, str]:
    """Every file and folder under ``folder``, with its content's hash (folders: "")."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else ""
        for p in sorted(folder.rglob("*"))
    }


def _truncate(path: Path, rng: np.random.Generator) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(rng.integers(0, max(1, len(data))))])


# --- the scratch folder's fixtures -------------------------------------------------------------------
def make_fixtures(scratch: Path, rng: np.random.Generator) -> None:
    """The files the cases name: configs, selection files, run folders (made up: their arrays and
    JSON, not a training) and damaged copies of them."""
    (scratch / "cfg").mkdir()
    (scratch / "cfg" / "malformed.yml").write_text("CraneWind-v0:\n  n_envs: [2\n")
    (scratch / "cfg" / "empty.yml").write_text("")
    (scratch / "cfg" / "list.yml").write_text("- 1\n- 2\n")
    (scratch / "cfg" / "not_mapping.yml").write_text("CraneWind-v0: 3\n")
    (scratch / "cfg" / "bad_values.yml").write_text(
        "CraneWind-v0:\n  policy: MlpPolicy\n  gamma: high\n  normalize: {bogus: 1}\n"
    )
    (scratch / "cfg" / "unknown_env.yml").write_text("Pendulum-v1:\n  policy: MlpPolicy\n")
    (scratch / "a_file").write_text("not a folder")
    # selection files: the shipped one, and damaged copies
    good = json.loads(SELECTION.read_text())
    sel = scratch / "sel"
    sel.mkdir()
    (sel / "good.json").write_text(json.dumps(good))
    damaged: dict[str, Any] = {
        "empty_scores": {**good, "scores": []},
        "score_fields": {**good, "scores": [{"steps": 1}]},
        "no_tracks": {k: v for k, v in good.items() if k != "tracks"},
        "scores_dict": {**good, "scores": {"steps": 1}},
        "no_best": {k: v for k, v in good.items() if k != "best"},
        "best_str": {**good, "best": "x"},
        "against_bad": {**good, "against": [{"agent": "lqr"}]},
        "seed_str": {**good, "seed": "1000"},
        "list": [1, 2],
        "nan_steps": {**good, "scores": [{**good["scores"][0], "steps": None}]},
    }
    for name, data in damaged.items():
        (sel / f"{name}.json").write_text(json.dumps(data))
    (sel / "truncated.json").write_text(json.dumps(good)[:40])
    (sel / "binary.json").write_bytes(bytes(range(256)))
    # run folders with an evaluation history and a run.json (made up), for learning_curve
    for name in ("run_ok", "run_trunc", "run_shape", "run_missing", "run_text", "run_empty", "run_badjson"):
        run = scratch / name
        (run / "checkpoints").mkdir(parents=True)
        n = 4
        arrays = {
            "timesteps": np.arange(1, n + 1) * 128,
            "results": rng.normal(-50, 5, (n, 2)),
            "ep_lengths": np.full((n, 2), 900),
        }
        if name == "run_shape":
            arrays["results"] = np.ones((n + 1, 3))
        if name == "run_missing":
            arrays.pop("ep_lengths")
        if name == "run_text":
            arrays["results"] = np.array([["a", "b"]] * n)
        if name == "run_empty":
            arrays = {k: v[:0] for k, v in arrays.items()}
        np.savez(run / "evaluations.npz", **arrays)  # type: ignore[arg-type]
        meta = {"run_id": name, "algo": "ppo", "hyperparams": {"env_id": "CraneWind-v0"}}
        (run / "run.json").write_text("{not json" if name == "run_badjson" else json.dumps(meta))
        (run / "checkpoints" / "rl_model_128_steps.zip").write_bytes(b"PK\x03\x04 truncated")
        (run / "checkpoints" / "rl_model_128_steps.run_id").write_text(name)
    _truncate(scratch / "run_trunc" / "evaluations.npz", rng)


# --- the cases -------------------------------------------------------------------------------------
class Cases:
    """Draws one command line per call: (entry point, argv); ``trained`` holds the fresh trainings'
    folders, which the ``--resume`` cases continue."""

    def __init__(self, rng: np.random.Generator, scratch: Path, trainings: float) -> None:
        self.rng, self.scratch, self.trainings = rng, scratch, trainings
        self.trained: list[Path] = []
        self.fresh = 0

    def s(self, name: str) -> str:
        return str(self.scratch / name)

    def bad_out(self) -> list[str]:
        return ["--out", _pick(self.rng, ["/dev/null/x", self.s("a_file") + "/x", "/proc/version/x"])]

    def draw(self) -> tuple[str, list[str]]:
        rng = self.rng
        if rng.random() < self.trainings:
            return self.training()
        kind = _pick(
            rng, ["train", "train", "train", "benchmark", "select", "curve", "curve", "sweep", "script"]
        )
        return getattr(self, kind)()

    # train.py -------------------------------------------------------------------------------------
    def training(self) -> tuple[str, list[str]]:
        if self.trained and self.rng.random() < 0.5:  # continue one, further or not
            run = _pick(self.rng, self.trained)
            steps = _pick(self.rng, ["256", "384"])
            return "train", [
                "--timesteps",
                steps,
                "--out",
                str(run),
                "--resume",
                "--override",
                SHORT_PPO,
                *TRAIN_FAST,
            ]
        self.fresh += 1
        run = self.scratch / f"trained_{self.fresh}"
        self.trained.append(run)
        return "train", [
            "--timesteps",
            "128",
            "--seed",
            "1",
            "--out",
            str(run),
            "--override",
            SHORT_PPO,
            *TRAIN_FAST,
        ]

    def train(self) -> tuple[str, list[str]]:
        rng, s = self.rng, self.s
        bad: list[list[str]] = [
            ["--timesteps", _pick(rng, ["0", "-5", "abc", "1e3", ""])],
            ["--n-envs", _pick(rng, ["0", "-1", "two"])],
            ["--seed", _pick(rng, ["-1", str(2**31), "x", "1.5"])],
            ["--eval-freq", _pick(rng, ["0", "-3"])],
            ["--eval-episodes", "0"],
            ["--checkpoint-freq", "0"],
            ["--num-threads", "0"],
            ["--max-minutes", _pick(rng, ["inf", "nan", "0", "-1", "x"])],
            ["--algo", _pick(rng, ["dqn", ""])],
            ["--env", _pick(rng, ["Pendulum-v1", "CraneWindStorm-v0"])],
            [
                "--config",
                _pick(
                    rng,
                    [
                        s("cfg/missing.yml"),
                        s("cfg/malformed.yml"),
                        s("cfg/empty.yml"),
                        s("cfg/list.yml"),
                        s("cfg/not_mapping.yml"),
                        s("cfg/bad_values.yml"),
                        s("cfg/unknown_env.yml"),
                        s("a_file"),
                    ],
                ),
            ],
            ["--override", _pick(rng, self.overrides())],
            self.bad_out(),
            ["--out", _pick(rng, [s("run_ok"), s("run_trunc"), s("run_badjson")])],  # another run's files
            [
                "--out",
                _pick(
                    rng, [s("run_trunc"), s("run_shape"), s("run_missing"), s("run_text"), s("run_badjson")]
                ),
                "--resume",
            ],
            ["--out", s("run_ok"), "--resume", "--eval-episodes", "3"],  # the history's is 2
            ["--out", s("run_ok"), "--resume"],  # a truncated checkpoint: none loads
            [_pick(rng, ["--bogus", "--timesteps"])],
        ]
        argv = list(_pick(rng, bad))
        if rng.random() < 0.3:
            argv += _pick(rng, bad)
        if "--out" not in argv:
            argv += ["--out", s(f"fresh_{int(rng.integers(1_000_000))}")]
        return "train", [*argv, "--timesteps", "16"] if "--timesteps" not in argv else argv

    def overrides(self) -> list[str]:
        return [
            "{not json",
            "[1]",
            '"x"',
            json.dumps({"bogus": 1}),
            json.dumps({"gamma": "high"}),
            json.dumps({"gamma": None}),
            json.dumps({"batch_size": 0}),
            json.dumps({"n_steps": 1.5}),
            json.dumps({"policy": "FooPolicy"}),
            json.dumps({"policy_kwargs": {"bogus": 1}}),
            json.dumps({"policy_kwargs": "x"}),
            json.dumps({"normalize": {"bogus": 1}}),
            json.dumps({"normalize": 3}),
            json.dumps({"learning_rate": "lin_x"}),
            json.dumps({"learning_rate": "fast"}),
            json.dumps({"normalize_advantage": "yes"}),
            json.dumps({"env_kwargs": {"wind_sped": 3}}),
            json.dumps({"env_kwargs": {"wind_speed": -4}}),
            json.dumps({"env_kwargs": 5}),
            json.dumps({"callback": ["agents.learning.nothing.Callback"]}),
            json.dumps({"callback": [{"agents.learning.start_curriculum.StartCurriculum": {"start": 2}}]}),
            json.dumps({"callback": [{"agents.learning.start_curriculum.StartCurriculum": "x"}]}),
            json.dumps({"vec_env_wrapper": ["bogus.Wrapper"]}),
            json.dumps({"env_wrapper": ["bogus.Wrapper"]}),
            json.dumps({"n_timesteps": 0}),
        ]

    # the benchmark and select_checkpoint: always one bad argument (no episode ever runs) -------------
    def benchmark(self) -> tuple[str, list[str]]:
        rng = self.rng
        bad = [
            ["--episodes", _pick(rng, ["0", "-1", "x"])],
            ["--seed", _pick(rng, ["-1", "x"])],
            ["--workers", _pick(rng, ["0", "-2"])],
            ["--agents", _pick(rng, ["dqn", "replay,nothing", "", self.s("run_trunc")])],
            ["--tracks", _pick(rng, ["moon", ""])],
            self.bad_out(),
            ["--readme", self.s("missing.md")],
            ["--figures", "/dev/null/f"],
            ["--bogus"],
        ]
        argv = ["--agents", "replay", "--episodes", "1", "--tracks", "paper", "--no-plots", *_pick(rng, bad)]
        if "--out" not in argv:
            argv += ["--out", self.s(f"bench_{int(rng.integers(1_000_000))}")]
        return "benchmark", argv

    def select(self) -> tuple[str, list[str]]:
        rng, s = self.rng, self.s
        run = _pick(rng, [s("run_ok"), s("run_badjson"), s("missing_run"), s("a_file"), s("cfg")])
        argv = [run, "--out", s(f"sel_out_{int(rng.integers(1_000_000))}")]
        bad = [
            ["--last", _pick(rng, ["-1", "x"])],
            ["--workers", _pick(rng, ["0", "-1"])],
            ["--episodes", "0"],
            ["--seed", _pick(rng, ["0", "999", "2000", "1990"])],  # not (all) selection seeds
            ["--stride", "0"],
            ["--tracks", "moon"],
            ["--against", _pick(rng, ["dqn", "a|b"])],
            self.bad_out(),
        ]
        if run == s("run_ok") or rng.random() < 0.7:
            argv += _pick(rng, bad)
        return "select_checkpoint", argv

    # learning_curve: cheap, so it may succeed -------------------------------------------------------
    def curve(self) -> tuple[str, list[str]]:
        rng, s = self.rng, self.s
        out = ["--out", s(f"curves/c{int(rng.integers(1_000_000))}.png")]
        if rng.random() < 0.15:
            out = self.bad_out()
        if rng.random() < 0.5:
            names = sorted(p.name for p in (self.scratch / "sel").iterdir())
            argv = ["--selection", *[s(f"sel/{_pick(rng, names)}") for _ in range(int(rng.integers(1, 3)))]]
        else:
            runs = [
                "run_ok",
                "run_trunc",
                "run_shape",
                "run_missing",
                "run_text",
                "run_empty",
                "run_badjson",
                "missing_run",
                "a_file",
                "cfg",
            ]
            argv = [s(_pick(rng, runs)) for _ in range(int(rng.integers(1, 3)))]
        if rng.random() < 0.15:
            argv += ["--ylim", *_pick(rng, [["1", "0"], ["0", "0"], ["x", "1"]])]
        if rng.random() < 0.1:
            argv += ["--reference", _pick(rng, ["dqn", "lqr_fast"])] if "--selection" not in argv else []
        return "learning_curve", [*argv, *out]

    def sweep(self) -> tuple[str, list[str]]:
        rng, s = self.rng, self.s
        bad = [
            ["--config", s("cfg/missing.yml"), "--out", s("sweep")],
            ["--config", s("cfg/malformed.yml"), "--out", s("sweep")],
            ["--config", s("cfg/list.yml"), "--out", s("sweep")],
            ["--config", s("cfg/empty.yml"), "--out", s("sweep")],
            ["--out", s("sweep")],
            ["--bogus"],
        ]
        return "sweep", list(_pick(rng, bad))

    def script(self) -> tuple[str, list[str]]:
        rng = self.rng
        name = _pick(rng, sorted(p.stem for p in (ROOT / "experiments").glob("*.py")))
        bad = [
            ["--episodes", _pick(rng, ["0", "-1", "x"])],
            ["--seed", _pick(rng, ["0", "5", "2000", "-1"])],  # evaluation or training seeds: refused
            ["--bogus"],
        ]
        extra = {
            "residual_clock": [
                ["ppo", "--seconds", _pick(rng, ["inf", "nan", "0", "-1"])],
                ["no_such_agent"],
            ],
            "plain_start_distance": [["no_such_agent"], ["ppo", "--alphas", _pick(rng, ["2", "x", "-0.5"])]],
            "schedule_rates": [["no_such_agent"]],
            "clock_headroom": [["--rates", _pick(rng, ["x", "0", "99"])]],
            "anemometer_bound": [["--speeds", _pick(rng, ["x", "0", "-3"])]],
            "lqr_sensors": [["--variants", "bogus"]],
            "lqr_variants": [["--variants", "bogus"]],
            "lqr_headroom": [["--tracks", "moon"]],
        }.get(name, [])
        argv = list(_pick(rng, bad + extra))
        if name == "anemometer_bound" and argv[0] in ("--episodes", "--seed"):
            argv = ["--bogus"]  # it takes neither
        return f"experiments/{name}.py", argv


# --- running and checking one case -------------------------------------------------------------------
def entry_points() -> dict[str, Callable[[list[str]], Any]]:
    """``main(argv)`` of every command line, by the name the report uses."""
    import importlib.util

    from agents.benchmark.cli import main as benchmark
    from agents.learning.learning_curve import main as learning_curve
    from agents.learning.select_checkpoint import main as select_checkpoint
    from agents.learning.training import main as train
    from agents.scale.sweep import main as sweep

    found: dict[str, Callable[[list[str]], Any]] = {
        "train": train,
        "benchmark": benchmark,
        "select_checkpoint": select_checkpoint,
        "learning_curve": learning_curve,
        "sweep": sweep,
    }
    for path in sorted((ROOT / "experiments").glob("*.py")):
        spec = importlib.util.spec_from_file_location(f"fuzz_cli_{path.stem}", path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # worker processes unpickle its functions by this name
        spec.loader.exec_module(module)
        found[f"experiments/{path.name}"] = module.main
    return found


def run_case(
    main: Callable[[list[str]], Any], argv: list[str], cwd: Path
) -> tuple[int | None, str, str, str]:
    """(exit status, stdout, stderr, traceback or "") of ``main(argv)`` run in ``cwd``."""
    out, err = io.StringIO(), io.StringIO()
    tb = ""
    code: Any = 0
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exc:
            code = exc.code
        except BaseException:  # noqa: BLE001 - a traceback is what the campaign counts
            tb = traceback.format_exc()
            code = None
    if code is None and not tb:
        code = 0
    if isinstance(code, str):
        code = 1
    return code, out.getvalue(), err.getvalue(), tb


def mixed_runs(run: Path) -> int:
    """The checkpoints in ``run`` whose identity is not its run.json's (0 for an unmixed run)."""
    try:
        own = json.loads((run / "run.json").read_text()).get("run_id")
    except (OSError, ValueError):
        return 0
    mixed = 0
    for model in (run / "checkpoints").glob("rl_model_*_steps.zip"):
        ident = model.with_suffix(".run_id")
        if not ident.exists() or ident.read_text().strip() != own:
            mixed += 1
    return mixed


class Campaign:
    def __init__(self, args: Any) -> None:
        self.args = args
        self.rng = np.random.default_rng(args.seed)
        self.counts: Counter[str] = Counter()
        self.by_entry: Counter[str] = Counter()
        self.exits: Counter[str] = Counter()
        self.tracebacks: dict[str, str] = {}
        self.examples: dict[str, str] = {}

    def defect(self, kind: str, name: str, argv: list[str], detail: str) -> None:
        self.counts[kind] += 1
        self.examples.setdefault(f"{kind}: {name}", f"{' '.join(argv)}\n{detail[-3000:]}")

    def run(self) -> None:
        import warnings

        warnings.simplefilter("ignore")  # SB3's and gymnasium's advice is not what this counts
        mains = entry_points()
        with tempfile.TemporaryDirectory(prefix="fuzz_cli_") as tmp:
            scratch = Path(tmp)
            make_fixtures(scratch, self.rng)
            cases = Cases(self.rng, scratch, self.args.trainings)
            for _ in range(self.args.cases):
                name, argv = cases.draw()
                self.check(name, mains[name], argv, scratch)
            shutil.rmtree(scratch, ignore_errors=True)

    def check(self, name: str, main: Callable[[list[str]], Any], argv: list[str], scratch: Path) -> None:
        before = _tree(scratch)
        code, _, err, tb = run_case(main, argv, scratch)
        self.counts["cases"] += 1
        self.by_entry[name] += 1
        self.exits[str(code)] += 1
        if tb or "Traceback (most recent call last)" in err:
            self.counts["tracebacks"] += 1
            self.tracebacks.setdefault(
                f"{name} {tb.strip().splitlines()[-1] if tb else ''}", f"{argv}\n{tb or err}"
            )
            return
        if code not in (0, 2):
            self.defect("other exit statuses", name, argv, err)
        if code == 2:
            lines = err.strip().splitlines()
            if not lines or ": error: " not in lines[-1]:
                self.defect("refusals without the one-line error", name, argv, err)
            after = _tree(scratch)
            if after != before:
                changed = sorted(set(after.items()) ^ set(before.items()))[:5]
                self.defect("files changed by a refusal", name, argv, f"{changed}")
        if name == "train" and "--out" in argv:
            out = Path(argv[argv.index("--out") + 1])
            if out.is_dir() and (n := mixed_runs(out)):
                self.defect("runs mixed", name, argv, f"{n} checkpoints of another run in {out}")
        if code == 0 and name == "train":
            self.counts["trainings done"] += 1

    def report(self) -> dict[str, Any]:
        c = self.counts
        return {
            "command": " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
            "seed": self.args.seed,
            "cases": c["cases"],
            "cases_by_entry_point": dict(sorted(self.by_entry.items())),
            "exit_statuses": dict(sorted(self.exits.items())),
            "trainings_done": c["trainings done"],
            # what must be 0
            "tracebacks": c["tracebacks"],
            "other_exit_statuses": c["other exit statuses"],
            "refusals_without_the_one_line_error": c["refusals without the one-line error"],
            "files_changed_by_a_refusal": c["files changed by a refusal"],
            "runs_mixed": c["runs mixed"],
        }


MUST_BE_ZERO = (
    "tracebacks",
    "other_exit_statuses",
    "refusals_without_the_one_line_error",
    "files_changed_by_a_refusal",
    "runs_mixed",
)


def main(argv: list[str] | None = None) -> int:
    parser = CliParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=at_least(1), required=True, help="command lines to run in all")
    parser.add_argument("--seed", type=at_least(0), default=0)
    parser.add_argument(
        "--trainings", type=float, default=0.02, help="the share of cases that are short trainings (0-1)"
    )
    parser.add_argument("--json", type=Path, help="also write the counts here")
    args = parser.parse_args(argv)
    if not 0.0 <= args.trainings <= 1.0:
        parser.error(f"--trainings: expected a share in [0, 1], got {args.trainings}")
    campaign = Campaign(args)
    t0 = time.perf_counter()
    campaign.run()
    elapsed = time.perf_counter() - t0
    report = campaign.report()
    report["seconds"] = round(elapsed, 1)
    print(f"agents {getattr(agents, '__version__', '?')}, {elapsed:.0f} s")
    for key, value in report.items():
        print(f"{key}: {value}")
    for key, tb in campaign.tracebacks.items():
        print(f"\nfirst traceback of {key}:\n{tb}")
    for key, example in campaign.examples.items():
        print(f"\nfirst case of {key}:\n{example}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0 if not any(report[k] for k in MUST_BE_ZERO) else 1


if __name__ == "__main__":
    sys.exit(main())
