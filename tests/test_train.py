"""agents.learning.training (train.py): smoke runs of both algorithms, a trained model acting through load_agent,
Ctrl-C and --resume, and the wheel: it ships the training, its hyperparameters and the trained models,
and the installed package finds them from any directory."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from inprocess import run_main

import agents
from crane_env.envs.contract import OBSERVATION

ROOT = Path(__file__).resolve().parent.parent
#: the plain PPO for every track at once (experiments/): a generalist block of its own
GENERALIST = ROOT / "experiments" / "hyperparams" / "ppo_plain_generalist.yml"


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _run(*args: str) -> subprocess.CompletedProcess:
    """``python -m agents.learning.training ARGS``, run as ``main(ARGS)`` in this process (tests/inprocess.py:
    the same code, files and messages, without a fresh interpreter's imports); the Ctrl-C test starts
    train.py, the thin CLI, and the reproducibility test a second interpreter."""
    from agents.learning.training import main

    return run_main(main, [*args, "--no-progress"], cwd=ROOT)


def _run_subprocess(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m agents.learning.training ARGS`` in a fresh interpreter."""
    return subprocess.run(
        [sys.executable, "-m", "agents.learning.training", *args, "--no-progress"],
        check=False,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def tiny_sac_config(tmp_path_factory) -> Path:
    """SAC with learning starting at once, so a few hundred steps do train."""
    hp = yaml.safe_load((ROOT / "agents/learning/hyperparams/sac.yml").read_text())
    hp["CraneWind-v0"].update(learning_starts=100, buffer_size=10_000, batch_size=64)
    path = tmp_path_factory.mktemp("cfg") / "sac.yml"
    path.write_text(yaml.safe_dump(hp))
    return path


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_smoke_training_saves_a_usable_model(algo: str, tmp_path: Path, tiny_sac_config: Path) -> None:
    out = tmp_path / algo
    extra = ["--config", str(tiny_sac_config)] if algo == "sac" else []
    steps = "512" if algo == "ppo" else "300"
    res = _run(
        "--algo",
        algo,
        "--timesteps",
        steps,
        "--n-envs",
        "2",
        "--seed",
        "1",
        "--out",
        str(out),
        "--eval-freq",
        "256",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "256",
        *extra,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    for name in ("final_model.zip", "vecnormalize.pkl", "run.json", "best_model.zip", "evaluations.npz"):
        assert (out / name).exists(), name
    meta = json.loads((out / "run.json").read_text())
    assert meta["algo"] == algo and meta["final_timesteps"] >= int(steps)
    config = tiny_sac_config if algo == "sac" else ROOT / "agents/learning/hyperparams/ppo.yml"
    assert meta["hyperparams"] == {
        **yaml.safe_load(config.read_text())["CraneWind-v0"],
        "env_id": "CraneWind-v0",
    }
    assert list((out / "tb").rglob("events.out.tfevents.*"))  # TensorBoard logs
    agent = agents.load_agent(out)  # ppo.yml's quick start is a residual on lqr_fast: a real observation
    obs, info = gym.make("CraneWind-v0").reset(seed=1000)
    action = agent.act(obs, info)
    assert action.shape == (4,) and np.all(np.abs(action) <= 1)


def test_same_seed_same_model(tmp_path: Path) -> None:
    """One run in a fresh interpreter, one in this process (after whatever ran here before): the seed
    alone decides the model."""
    runs = []
    for k, run in enumerate((_run_subprocess, _run)):
        out = tmp_path / f"r{k}"
        res = run(
            "--algo",
            "ppo",
            "--timesteps",
            "512",
            "--n-envs",
            "2",
            "--seed",
            "3",
            "--out",
            str(out),
            "--eval-freq",
            "100000",
            "--eval-episodes",
            "1",
            "--checkpoint-freq",
            "100000",
        )
        assert res.returncode == 0, res.stderr[-2000:]
        runs.append(agents.load_agent(out / "final_model.zip"))
    obs = np.linspace(-1, 1, OBSERVATION.size).astype(np.float32)
    policies = [getattr(r, "policy", r) for r in runs]  # the quick start is a residual: its policies
    assert np.array_equal(policies[0].act(obs, {}), policies[1].act(obs, {}))


def test_ctrl_c_saves_a_checkpoint_and_resume_continues(tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    cmd = [
        sys.executable,
        str(ROOT / "train.py"),
        "--algo",
        "ppo",
        "--timesteps",
        "10000000",
        "--n-envs",
        "2",
        "--seed",
        "0",
        "--out",
        str(out),
        "--eval-freq",
        "1000000",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "1000000",
        "--no-progress",
    ]
    # a child of a background job inherits an ignored SIGINT, which Python then leaves ignored
    proc = subprocess.Popen(  # only signal.signal runs between fork and exec
        cmd,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,  # noqa: PLW1509
    )
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "run.json").exists():
        time.sleep(0.5)
    time.sleep(8)  # let it learn a few rollouts
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr[-2000:]
    ckpts = list((out / "checkpoints").glob("rl_model_*_steps.zip"))
    assert len(ckpts) == 1 and "interrupted" in stdout
    done = int(ckpts[0].stem.split("_")[-2])
    assert done > 0
    interrupted = json.loads((out / "run.json").read_text())
    assert interrupted["interrupted_at"] == done and interrupted["wall_time_s"] >= 7.5
    res = _run(
        "--algo",
        "ppo",
        "--timesteps",
        str(done + 1024),
        "--n-envs",
        "2",
        "--seed",
        "0",
        "--out",
        str(out),
        "--eval-freq",
        "1000000",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "1000000",
        "--resume",
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert f"resuming from rl_model_{done}_steps.zip" in res.stdout
    meta = json.loads((out / "run.json").read_text())
    assert meta["final_timesteps"] >= done + 1024
    assert meta["wall_time_s"] > interrupted["wall_time_s"] and "interrupted_at" not in meta  # both runs
    assert os.path.exists(out / "final_model.zip")


def test_residual_run_acts_as_reference_plus_policy(tmp_path: Path) -> None:
    """A residual config trains a correction; load_agent returns reference + scale · policy."""
    out = tmp_path / "residual"
    res = _run(
        "--config",
        str(ROOT / "experiments/hyperparams/ppo_residual.yml"),
        "--timesteps",
        "512",
        "--n-envs",
        "2",
        "--seed",
        "0",
        "--out",
        str(out),
        "--eval-freq",
        "100000",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "100000",
    )
    assert res.returncode == 0, res.stderr[-2000:]
    agent = agents.load_agent(out)
    assert "residual on direct_zv" in agent.name
    import gymnasium as gym

    env = gym.make("CraneWind-v0")
    obs, info = env.reset(seed=0)
    agent.reset()
    reference, policy = agents.load_agent("direct_zv"), agents.load_agent(out / "final_model.zip").policy
    expected = np.clip(reference.act(obs, info) + 0.3 * policy.act(obs, info), -1, 1)
    np.testing.assert_allclose(agent.act(obs, info), expected, atol=1e-6)


def test_learning_curve_plot(tmp_path: Path) -> None:
    from agents.learning.learning_curve import main as plot_main

    run = tmp_path / "run"
    run.mkdir()
    np.savez(
        run / "evaluations.npz",
        timesteps=np.array([100, 200, 300]),
        results=np.array([[-3.0, -2.0], [-2.0, -1.0], [-1.0, 0.0]]),
        ep_lengths=np.ones((3, 2)),
    )
    (run / "run.json").write_text(
        json.dumps({"algo": "ppo", "residual": {"reference": "direct_zv", "scale": 0.3}})
    )
    out = tmp_path / "lc.png"
    assert plot_main([str(run), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 5000
    # the return axis bounded; inverted bounds are a usage error (exit 2), no figure written
    assert plot_main([str(run), "--out", str(tmp_path / "lim.png"), "--ylim", "-5", "1"]) == 0
    assert (tmp_path / "lim.png").stat().st_size > 5000
    with pytest.raises(SystemExit) as exc:
        plot_main([str(run), "--out", str(tmp_path / "bad.png"), "--ylim", "1", "-5"])
    assert exc.value.code == 2 and not (tmp_path / "bad.png").exists()


def test_learning_curve_labels_name_the_run_and_its_clock(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    from agents.learning import learning_curve

    def fake_run(name: str, meta: dict) -> Path:
        folder = tmp_path / name
        folder.mkdir()
        np.savez(folder / "evaluations.npz", timesteps=np.array([1, 2]), results=np.zeros((2, 2)))
        (folder / "run.json").write_text(json.dumps(meta))
        return folder

    run = fake_run("clocked", {"algo": "ppo", "residual": {"reference": "lqr", "scale": 0.1, "clock": 0.5}})
    labels: list[str] = []
    real = Figure.savefig

    def grab(fig: Figure, *args: object, **kwargs: object) -> None:
        labels.extend(t.get_text() for t in fig.axes[0].get_legend().get_texts())
        real(fig, *args, **kwargs)

    import unittest.mock

    scheduled = fake_run(
        "scheduled", {"algo": "sac", "schedule": {"reference": "lqr_fast", "clock": 0.3, "period": 0}}
    )
    paired = fake_run(
        "paired",
        {"algo": "ppo", "schedule": {"reference": "lqr_fast", "clock": 0.3, "period": 0, "paired": True}},
    )
    xlabels: list[str] = []
    ylabels: list[str] = []

    def grab_x(fig: Figure, *args: object, **kwargs: object) -> None:
        xlabels.append(fig.axes[0].get_xlabel())
        ylabels.append(fig.axes[0].get_ylabel())
        grab(fig, *args, **kwargs)

    with unittest.mock.patch.object(Figure, "savefig", grab_x):
        learning_curve.plot_learning_curves([run], tmp_path / "x.png", references={"lqr": np.array([-2.0])})
        learning_curve.plot_learning_curves([scheduled], tmp_path / "y.png")
        learning_curve.plot_learning_curves(
            [paired], tmp_path / "z.png", references={"lqr": np.array([-1.25])}
        )
    assert labels == [
        "clocked: PPO, residual on lqr, clock ±0.5",
        "lqr alone (mean -2)",
        "scheduled: SAC, clock schedule of lqr_fast ±0.3",
        "paired: PPO, clock schedule of lqr_fast ±0.3, paired reward",
        "lqr alone (mean -1.2)",
    ]
    assert xlabels[0] == "environment steps" and "one per episode" in xlabels[1]
    assert ylabels[0].startswith("episode return") and ylabels[1].startswith("schedule return")
    assert ylabels[2].startswith("advantage over the reference")


def test_evaluations_reuse_the_same_wind(tmp_path: Path) -> None:
    """With a frozen policy (learning rate 0, no normalisation) every evaluation scores the same:
    the evaluation episodes are reseeded each time, so they compare policies, not weather."""
    hp = yaml.safe_load((ROOT / "agents/learning/hyperparams/ppo.yml").read_text())
    hp["CraneWind-v0"].update(learning_rate=0.0, normalize=None)
    cfg = tmp_path / "frozen.yml"
    cfg.write_text(yaml.safe_dump(hp))
    out = tmp_path / "frozen"
    res = _run(
        "--config",
        str(cfg),
        "--timesteps",
        "1024",  # two evaluations, at 512 and 1024
        "--n-envs",
        "2",
        "--seed",
        "0",
        "--out",
        str(out),
        "--eval-freq",
        "512",
        "--eval-episodes",
        "2",
        "--checkpoint-freq",
        "100000",
    )
    assert res.returncode == 0, res.stderr[-2000:]
    results = np.load(out / "evaluations.npz")["results"]
    assert len(results) >= 2 and np.all(results == results[0])


def test_select_checkpoint_ships_the_best_scoring_one(tmp_path: Path) -> None:
    from agents.learning.select_checkpoint import candidates
    from agents.learning.select_checkpoint import main as select

    run = tmp_path / "run"
    res = _run(
        "--config",
        str(ROOT / "experiments/hyperparams/ppo_residual.yml"),
        "--timesteps",
        "1024",
        "--n-envs",
        "2",
        "--seed",
        "0",
        "--out",
        str(run),
        "--eval-freq",
        "100000",
        "--eval-episodes",
        "1",
        "--checkpoint-freq",
        "512",
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert [c[0] for c in candidates(run)] == [512, 1024, 1024]  # two checkpoints and the final model
    shipped = tmp_path / "shipped"
    # selection never looks at evaluation seeds
    with pytest.raises(SystemExit):
        select([str(run), "--out", str(shipped), "--episodes", "1", "--seed", "5"])
    assert (
        select(
            [str(run), "--out", str(shipped), "--episodes", "1", "--tracks", "paper,noisy", "--workers", "1"]
        )
        == 0
    )
    selection = json.loads((shipped / "selection.json").read_text())
    best = selection["best"]
    assert len(selection["scores"]) == 3 and best in selection["scores"]
    assert selection["seed"] == 1000 and selection["tracks"] == ["paper", "noisy"]
    meta = json.loads((run / "run.json").read_text())
    assert len(meta["observation_names"]) == OBSERVATION.size and meta["training_seeds"][0] >= 1_000_000
    assert all(
        (-best["success_rate"], best["track_settle_excess"]) <= (-s["success_rate"], s["track_settle_excess"])
        for s in selection["scores"]
    )
    agent = agents.load_agent(shipped)
    assert "residual on direct_zv" in agent.name
    # --stride 2: the first checkpoint and the final model, not the one between
    args = [str(run), "--out", str(tmp_path / "s2"), "--episodes", "1", "--tracks", "paper", "--workers", "1"]
    assert select([*args, "--stride", "2", "--against", "lqr,direct_zv"]) == 0
    selection2 = json.loads((tmp_path / "s2/selection.json").read_text())
    scored = [Path(s["model"]).name for s in selection2["scores"]]
    assert scored == ["rl_model_512_steps.zip", "final_model.zip"]
    # --against: scored on the same episode as the benchmark scores it, never shipped
    from agents.benchmark import resolve_tracks
    from agents.benchmark import run as run_benchmark
    from agents.learning.select_checkpoint import score

    assert [a["agent"] for a in selection2["against"]] == ["lqr", "direct_zv"]
    lqr_records = run_benchmark(["lqr"], resolve_tracks("paper"), [1000], workers=1)
    assert selection2["against"][0] == {"agent": "lqr", **score(lqr_records)}
    assert "residual on direct_zv" in agents.load_agent(tmp_path / "s2").name
    with pytest.raises(SystemExit):
        select([*args, "--stride", "0"])
    import gymnasium as gym

    obs, info = gym.make("CraneWind-v0").reset(seed=0)
    agent.reset()
    assert agent.act(obs, info).shape == (4,)


def test_linear_schedules_decay_to_zero_and_bad_strings_raise() -> None:
    from agents.learning import training

    kwargs = training.resolve_schedules({"learning_rate": "lin_3e-4", "clip_range": 0.2, "n_steps": 8})
    lr = kwargs["learning_rate"]
    # SB3 calls schedules with the progress remaining: 1 at the start, 0 at the end
    assert (
        lr(1.0) == pytest.approx(3e-4) and lr(0.5) == pytest.approx(1.5e-4) and lr(0.0) == pytest.approx(0.0)
    )
    assert kwargs["clip_range"] == 0.2 and kwargs["n_steps"] == 8
    with pytest.raises(ValueError, match="learning_rate"):
        training.resolve_schedules({"learning_rate": "exp_3e-4"})
    with pytest.raises(ValueError, match="clip_range"):
        training.resolve_schedules({"clip_range": "lin_x"})


# --- the wheel ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel of the package, built offline from a copy of the sources (the checkout stays clean)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.egg-info", "build")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for name in ("crane_env", "agents"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    cmd = [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation", "-q"]
    res = subprocess.run(
        [*cmd, "-w", str(tmp / "dist")], check=False, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr[-3000:]
    (built,) = (tmp / "dist").glob("crane_wind-*.whl")
    return built


def test_wheel_ships_the_training_its_hyperparameters_and_the_models(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"agents/learning/training.py", "agents/scale/sweep.py", "agents/learning/residual.py"} <= names
    configs = sorted(
        p.relative_to(ROOT).as_posix() for p in (ROOT / "agents/learning/hyperparams").glob("*.yml")
    )
    assert {"agents/learning/hyperparams/ppo.yml", "agents/learning/hyperparams/sac.yml"} <= set(configs)
    assert set(configs) <= names
    for algo in agents.TRAINED_NAMES:
        shipped = sorted(
            p.relative_to(ROOT).as_posix() for p in (ROOT / "agents/models" / algo).rglob("*") if p.is_file()
        )
        assert f"agents/models/{algo}/best_model.zip" in shipped
        assert f"agents/models/{algo}/best_model_vecnormalize.pkl" in shipped
        assert set(shipped) <= names, set(shipped) - names


INSTALLED_CHECK = """
import sys
from pathlib import Path

site = Path(sys.argv[1]).resolve()
import agents
from agents.learning import training
from agents.scale import sweep

assert Path(agents.__file__).resolve().is_relative_to(site), agents.__file__
assert training.HYPERPARAMS.is_relative_to(site) and sweep.training is training
for name in ("ppo.yml", "agents/learning/hyperparams/ppo_plain.yml", "agents/learning/hyperparams/sac.yml"):
    path = training.resolve_config(name)
    assert path.is_relative_to(site), (name, path)
    assert training.load_hyperparams(path)["n_envs"] >= 1
# only a bare name or agents/learning/hyperparams/<name> falls back to the shipped files
assert training.resolve_config("elsewhere/ppo.yml") == Path("elsewhere/ppo.yml")
spec = sweep.load_sweep(Path(sys.argv[2]))  # configs spelled agents/learning/hyperparams/<name>
assert all(Path(c).is_relative_to(site) for c in spec["train"]["config"].values()), spec["train"]
for algo in agents.TRAINED_NAMES:
    assert (agents.MODELS_DIR / algo / "best_model.zip").is_file()
    assert agents.MODELS_DIR.is_relative_to(site)
print("ok")
"""


def test_the_installed_package_finds_its_files_from_any_directory(wheel: Path, tmp_path: Path) -> None:
    """The wheel unpacked (as pip installs it) and run from an unrelated directory: the training's
    default and named configs, the sweep's configs and the shipped models all come from the package."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(ROOT / "sweeps" / "smoke.yml", elsewhere / "smoke.yml")
    env = {**os.environ, "PYTHONPATH": str(site)}
    check = subprocess.run(
        [sys.executable, "-c", INSTALLED_CHECK, str(site), "smoke.yml"],
        check=False,
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert check.returncode == 0 and check.stdout.strip() == "ok", check.stderr[-3000:]
    usage = subprocess.run(
        [sys.executable, "-m", "agents.learning.training", "--help"],
        check=False,
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert usage.returncode == 0 and "--resume" in usage.stdout, usage.stderr[-3000:]


def test_training_and_sweep_reach_nothing_outside_the_package() -> None:
    """No path climbs out of agents/ (the repository's train.py, sweeps/ or hyperparams by ../)."""
    for name in ("learning/training.py", "scale/sweep.py"):
        source = (ROOT / "agents" / name).read_text()
        for pattern in ("parent.parent", "parents[", "spec_from_file_location", '"../', "'../"):
            assert pattern not in source, f"agents/{name}: {pattern}"


def test_a_short_generalist_run_trains_on_the_mixture_and_stops_on_the_wall_clock(tmp_path: Path) -> None:
    out = tmp_path / "plain"
    # --eval-freq 64: an evaluation at 128 steps, inside the first rollout (also within 6 s when loaded)
    res = _run(
        "--algo", "ppo", "--config", str(GENERALIST), "--env", "CraneWindMixture-v0", "--n-envs", "2",
        "--timesteps", "100000000",
        "--max-minutes", "0.1", "--out", str(out), "--eval-freq", "64", "--eval-episodes", "1",
        "--override", '{"n_steps": 128, "batch_size": 64}',
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    meta = json.loads((out / "run.json").read_text())
    assert meta["hyperparams"]["env_id"] == "CraneWindMixture-v0"
    assert meta["config"] == str(GENERALIST)  # a file outside the package: as given
    assert 0 < meta["final_timesteps"] < 100_000_000  # stopped by the clock, not the step count
    assert 6.0 <= meta["wall_time_s"] < 120.0
    with np.load(out / "evaluations.npz") as ev:
        assert len(ev["timesteps"]) >= 1
    # the learning curve's reference line runs the evaluation's episodes: the same first observations
    import gymnasium as gym

    from agents.learning import training
    from agents.learning.learning_curve import reference_returns

    venv = training.make_vec_env(2, 1000, {}, None, "CraneWindMixture-v0")
    venv.seed(1000)
    first = venv.reset()
    for i in range(2):
        assert np.array_equal(first[i], gym.make("CraneWindMixture-v0").reset(seed=1000 + i)[0])
    (ret,) = reference_returns(out, "direct_zv")
    assert np.isfinite(ret) and ret < 0


def test_max_minutes_must_be_positive(tmp_path: Path) -> None:
    res = _run("--max-minutes", "0", "--out", str(tmp_path / "x"))
    assert res.returncode == 2 and "--max-minutes" in res.stderr


def test_selection_ranks_by_the_tracks_medians_not_a_median_pooled_over_tracks() -> None:
    """A checkpoint slower on every track can have the lower pooled median (the tracks' settle excesses
    differ in scale); ``track_settle_excess``, the mean of the per-track medians, ranks it last."""
    from types import SimpleNamespace

    from agents.learning.select_checkpoint import score

    def records(excess_by_track: dict[str, list[float]]) -> list[SimpleNamespace]:
        return [
            SimpleNamespace(
                track=t,
                metrics=SimpleNamespace(
                    success=True, settle_excess=e, final_error=0.01, residual_amplitude=0.02
                ),
            )
            for t, values in excess_by_track.items()
            for e in values
        ]

    fast = score(records({"paper": [1.0, 1.0, 1.0], "storm": [4.0, 4.0, 4.0, 4.0, 4.0]}))
    slow = score(records({"paper": [1.5, 1.5, 1.5, 1.5, 1.5], "storm": [4.5, 4.5, 4.5]}))
    assert slow["median_settle_excess"] < fast["median_settle_excess"]  # pooled: misleading
    assert fast["track_settle_excess"] == 2.5 and slow["track_settle_excess"] == 3.0


def test_help_says_how_each_shipped_model_was_trained() -> None:
    """``train.py --help`` ends with every shipped model's training command, read from its run.json."""
    from agents.learning.run_report import shipped_commands
    from agents.learning.training import build_parser
    from agents.registry import MODELS_DIR

    text = shipped_commands()
    for folder in MODELS_DIR.iterdir():
        command = json.loads((folder / "run.json").read_text())["command"]
        assert f"  {folder.name}: " in text and command in text, folder.name
    assert (
        "ppo_plain: python train.py --config ppo_plain.yml --env CraneWind-v0 --seed 7 --max-minutes 45"
        in text
    )
    assert shipped_commands() in build_parser().format_help()  # the epilog, as written
