"""CraneWindMixture-v0 (crane_env.envs.mixture): one track drawn per episode, seeded, the tracks' own
episodes unchanged; the generalist configurations, and training on them through rl-zoo3 (train.py's
short generalist run is in test_train.py)."""

from __future__ import annotations

import copy
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from inprocess import argv_main, run_main

import crane_env  # noqa: F401  (registers the ids)
from agents.learning import training
from crane_env.envs import CraneWindEnv
from crane_env.envs.mixture import ALL_TRACKS, TrackMixtureEnv
from crane_env.envs.tracks import track

ROOT = Path(__file__).resolve().parent.parent
HYPERPARAMS = training.HYPERPARAMS
EXPERIMENTS = ROOT / "experiments" / "hyperparams"
#: every CraneWindMixture-v0 configuration, shipped and tried, with its kind
GENERALIST_CONFIGS = {
    "ppo.yml": (HYPERPARAMS / "ppo.yml", "settle"),  # the shipped ppo
    "sac.yml": (HYPERPARAMS / "sac.yml", "settle"),  # the shipped sac
    "ppo_plain_generalist.yml": (
        EXPERIMENTS / "ppo_plain_generalist.yml",
        "plain",
    ),  # ppo_plain until 2026-12-21
    "ppo_generalist.yml": (EXPERIMENTS / "ppo_generalist.yml", "residual"),
    "sac_generalist.yml": (EXPERIMENTS / "sac_generalist.yml", "residual"),
    "ppo_clock_generalist.yml": (EXPERIMENTS / "ppo_clock_generalist.yml", "clocked"),
    "sac_clock_generalist.yml": (EXPERIMENTS / "sac_clock_generalist.yml", "clocked"),
    "ppo_clock_generalist_lr3.yml": (EXPERIMENTS / "ppo_clock_generalist_lr3.yml", "clocked"),
    "ppo_clock_generalist_sde.yml": (EXPERIMENTS / "ppo_clock_generalist_sde.yml", "clocked"),
    "ppo_schedule_paired.yml": (EXPERIMENTS / "ppo_schedule_paired.yml", "paired"),
    "ppo_schedule.yml": (EXPERIMENTS / "ppo_schedule.yml", "schedule"),  # shipped as ppo until 2026-12-21
    "sac_schedule.yml": (EXPERIMENTS / "sac_schedule.yml", "schedule"),  # shipped as sac until 2026-12-21
    "ppo_settle_residual_lr1e4.yml": (EXPERIMENTS / "ppo_settle_residual_lr1e4.yml", "settle"),
    "sac_settle_residual_gamma99.yml": (EXPERIMENTS / "sac_settle_residual_gamma99.yml", "settle"),
    "sac_schedule_paired.yml": (EXPERIMENTS / "sac_schedule_paired.yml", "paired"),
}


def _rollout(env: gym.Env, seed: int, steps: int) -> tuple[list[str], np.ndarray]:
    """The tracks and observations of a few episodes of ``steps`` steps under a fixed action sequence."""
    rng = np.random.default_rng(7)
    tracks, obs_all = [], []
    obs, info = env.reset(seed=seed)
    for _ in range(3):
        tracks.append(info["track"])
        for _ in range(steps):
            obs, _, term, trunc, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
            obs_all.append(obs)
            if term or trunc:
                break
        obs, info = env.reset()
    return tracks, np.array(obs_all)


def test_the_same_seed_gives_bitwise_the_same_tracks_and_trajectories() -> None:
    a = _rollout(gym.make("CraneWindMixture-v0"), 11, 40)
    b = _rollout(gym.make("CraneWindMixture-v0"), 11, 40)
    c = _rollout(gym.make("CraneWindMixture-v0"), 12, 40)
    assert a[0] == b[0] and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])


def test_tracks_are_drawn_with_their_weights() -> None:
    env = TrackMixtureEnv()
    counts = dict.fromkeys(ALL_TRACKS, 0)
    env.reset(seed=0)
    n = 400
    for _ in range(n):
        counts[env.reset()[1]["track"]] += 1
    # binomial(400, 1/4): sd 8.7; 4.5 sd either side
    assert all(61 <= c <= 139 for c in counts.values()), counts
    weighted = TrackMixtureEnv(tracks=("paper", "storm"), weights=(3.0, 1.0))
    weighted.reset(seed=1)
    storm = sum(weighted.reset()[1]["track"] == "storm" for _ in range(n))
    assert 65 <= storm <= 135, storm  # 100 expected, sd 8.7


def test_an_episode_is_the_tracks_own_episode() -> None:
    """The mixture only chooses: its episode equals the track's env reset with the seed it drew."""
    env = TrackMixtureEnv()
    obs, info = env.reset(seed=5)
    name = info["track"]
    # the same draws as reset(seed=5): the track index, then the episode's seed
    rng = np.random.default_rng(5)
    k = int(rng.choice(len(ALL_TRACKS), p=env.probabilities))
    episode_seed = int(rng.integers(2**63))
    assert ALL_TRACKS[k] == name
    ref = CraneWindEnv(**track(name).kwargs)
    ref_obs, _ = ref.reset(seed=episode_seed)
    assert np.array_equal(obs, ref_obs)
    for action in np.random.default_rng(0).uniform(-1, 1, (30, 4)):
        o1, r1, *_ = env.step(action)
        o2, r2, *_ = ref.step(action)
        assert np.array_equal(o1, o2) and r1 == r2


def test_every_track_is_reached_and_each_keeps_its_options() -> None:
    env = TrackMixtureEnv()
    seen = {}
    env.reset(seed=3)
    while len(seen) < 4:
        obs, info = env.reset()
        seen[info["track"]] = (obs, info)
    names = env.observation_names
    noisy_obs = seen["noisy"][0]
    assert not np.any(noisy_obs[[names.index(f"com_velocity_{c}") for c in "xyz"]])  # unobserved there
    assert np.linalg.norm(seen["storm"][1]["wind_velocity"][:2]) > 12.0  # a storm: U >= 20 m/s
    for name, sub in zip(env.track_names, env.envs):  # each track's env has exactly its options
        assert sub.options == CraneWindEnv(**track(name).kwargs).options, name
    assert env.observation_space == gym.make("CraneWind-v0").observation_space


def test_options_and_episode_are_those_of_the_episodes_track() -> None:
    env = TrackMixtureEnv(tracks=("paper", "storm"))
    for i in range(6):
        _, info = env.reset(seed=None if i else 11)
        sub = env.envs[env.track_names.index(info["track"])]
        assert env.options is sub.options and env.episode is sub.episode


def test_overrides_apply_to_every_track() -> None:
    env = TrackMixtureEnv(reward_weights={"sway": 7.0})
    assert all(dict(e.options.reward_weights)["sway"] == 7.0 for e in env.envs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"tracks": ()}, "tracks"),
        ({"tracks": "paper"}, "tracks"),
        ({"tracks": ("paper", "moon")}, "track"),
        ({"weights": (1.0, 2.0)}, "weights"),
        ({"weights": (1.0, 1.0, -1.0, 1.0)}, "weights"),
        ({"weights": (1.0, 1.0, np.nan, 1.0)}, "weights"),
        ({"wind_speed": -3.0}, "wind_speed"),
    ],
)
def test_bad_arguments_raise_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        TrackMixtureEnv(**kwargs)


def test_tracks_that_observe_differently_are_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    from crane_env.envs import mixture

    made = []

    def make(**kwargs):  # the second track's env without the anemometer (42 entries, not 44)
        made.append(1)
        return CraneWindEnv(**{**kwargs, "observe_wind": len(made) != 2})

    monkeypatch.setattr(mixture, "CraneWindEnv", make)
    with pytest.raises(ValueError, match="observes differently"):
        TrackMixtureEnv(tracks=("paper", "noisy"))


@pytest.mark.parametrize("seed", [None, 3])
def test_a_refused_reset_changes_neither_the_state_nor_the_generator(seed: int | None) -> None:
    env = TrackMixtureEnv()
    env.reset(seed=21)
    env.step(np.zeros(4, np.float32))
    untouched = copy.deepcopy(env)
    with pytest.raises(ValueError, match="wind_speed"):
        env.reset(seed=seed, options={"wind_speed": 99.0})
    assert env.track == untouched.track and np.array_equal(env.episode.state, untouched.episode.state)
    # the next unseeded reset is the untouched copy's: same track, same episode
    (obs, info), (ref_obs, ref_info) = env.reset(), untouched.reset()
    assert info["track"] == ref_info["track"] and np.array_equal(obs, ref_obs)
    assert np.array_equal(env.episode.target, untouched.episode.target)


# --- the generalist configurations -------------------------------------------------------------------
@pytest.mark.parametrize("name", GENERALIST_CONFIGS)
def test_generalist_configs_load_and_name_only_known_keys(name: str) -> None:
    from stable_baselines3 import PPO, SAC

    path, kind = GENERALIST_CONFIGS[name]
    hp = training.load_hyperparams(path, "CraneWindMixture-v0")
    assert hp["env_id"] == "CraneWindMixture-v0"
    training.check_hyperparams(hp, SAC if name.startswith("sac") else PPO, None, path)
    residual = training.residual_of(hp)
    if kind in ("schedule", "paired"):  # the clock schedules: the LQR's clock alone, no residual
        assert residual is None
        paired = {"paired": True} if kind == "paired" else {}
        assert training.schedule_of(hp) == {"reference": "lqr_fast", "clock": 0.3, "period": 0, **paired}
    elif kind == "plain":
        assert residual is None and training.schedule_of(hp) is None
    elif kind == "settle":  # the per-step residuals on the compiled lqr_fast, trained on the settle time
        assert residual == {"reference": "lqr_fast", "scale": 0.1, "clock": 0.3}
        assert training.settle_of(hp) == {"failure_penalty": 100.0} and training.schedule_of(hp) is None
    elif kind == "clocked":  # the clocked residuals: on the LQR, which has a clock
        assert residual == {"reference": "lqr", "scale": 0.1, "clock": 0.5}
    else:
        assert (
            residual is not None and residual["reference"] == "lqr_pendulum" and 0 < residual["scale"] <= 0.2
        )
    # rl-zoo3 passes every key it does not know to the algorithm: none of this script's own keys
    assert not {"residual", "eval_env_kwargs", "env_id"} & set(yaml.safe_load(path.read_text())[hp["env_id"]])


def test_residual_of_reads_both_spellings_and_refuses_others() -> None:
    assert training.residual_of({"residual": {"reference": "zv", "scale": 0.1}}) == {
        "reference": "zv",
        "scale": 0.1,
    }
    zoo = {"vec_env_wrapper": [{training.RESIDUAL_WRAPPER: {"reference": "lqr", "scale": 0.3}}]}
    assert training.residual_of(zoo) == {"reference": "lqr", "scale": 0.3}
    assert training.residual_of({}) is None
    with pytest.raises(ValueError, match="vec_env_wrapper"):
        training.residual_of({"vec_env_wrapper": "some.Other"})
    with pytest.raises(ValueError, match="residual"):
        training.residual_of({"vec_env_wrapper": [{training.RESIDUAL_WRAPPER: {"reference": "lqr"}}]})
    clocked = {"reference": "lqr", "scale": 0.1, "clock": 0.5}  # the clocked residual's optional key
    assert training.residual_of({"vec_env_wrapper": [{training.RESIDUAL_WRAPPER: clocked}]}) == clocked
    with pytest.raises(ValueError, match="residual"):
        training.residual_of({"residual": {**clocked, "tempo": 2}})


def test_a_block_for_an_unknown_env_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "x.yml"
    path.write_text(yaml.safe_dump({"Pendulum-v1": {"n_envs": 1}}))
    with pytest.raises(ValueError, match="Pendulum-v1"):
        training.load_hyperparams(path)


class _ZooLoader(yaml.SafeLoader):
    """rl-zoo3 writes its config.yml as a pickled OrderedDict; read it as plain data, no code run."""


_ZooLoader.add_constructor(
    "tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
    lambda loader, node: dict(loader.construct_sequence(node.value[0], deep=True)),
)


#: (file, block) -> (steps of the short run, overrides beside n_envs 2, the policy's action shape): every
#: block of every shipped file, and two experiments for the residual wrapper (plain and clocked); a
#: schedule's step is a whole episode
ZOO_RUNS: dict[tuple[Path, str], tuple[int, dict[str, int], tuple[int, ...]]] = {
    (HYPERPARAMS / "ppo.yml", "CraneWind-v0"): (
        512,
        {"batch_size": 256},
        (5,),
    ),  # the residual: 4 joints + the clock
    (HYPERPARAMS / "ppo.yml", "CraneWindMixture-v0"): (512, {"batch_size": 256}, (5,)),
    (EXPERIMENTS / "ppo_schedule.yml", "CraneWindMixture-v0"): (16, {}, (1,)),  # a schedule: the clock alone
    (HYPERPARAMS / "sac.yml", "CraneWind-v0"): (64, {"buffer_size": 1000, "learning_starts": 32}, (5,)),
    (HYPERPARAMS / "sac.yml", "CraneWindMixture-v0"): (
        64,
        {"buffer_size": 1000, "learning_starts": 32},
        (5,),
    ),
    (EXPERIMENTS / "sac_schedule.yml", "CraneWindMixture-v0"): (8, {"learning_starts": 4}, (1,)),
    # the shipped plain PPO: the curve, the features, the bonus and the frontier start curriculum
    (HYPERPARAMS / "ppo_plain.yml", "CraneWind-v0"): (256, {"n_steps": 128, "batch_size": 64}, (4,)),
    # the plain paper stages: the curve, the features, the bonus and the start curriculum on rl-zoo3's batch
    (EXPERIMENTS / "ppo_plain_paper_stages.yml", "CraneWind-v0"): (
        256,
        {"n_steps": 128, "batch_size": 64},
        (4,),
    ),
    (EXPERIMENTS / "ppo_generalist.yml", "CraneWindMixture-v0"): (512, {}, (4,)),
    (EXPERIMENTS / "ppo_clock_generalist.yml", "CraneWindMixture-v0"): (512, {}, (5,)),  # + the clock
}


def test_every_block_of_every_shipped_file_has_an_rl_zoo3_run() -> None:
    blocks = {(path, env) for path in HYPERPARAMS.glob("*.yml") for env in yaml.safe_load(path.read_text())}
    assert blocks == {key for key in ZOO_RUNS if key[0].parent == HYPERPARAMS}
    assert {path.name for path, _ in blocks} == {"ppo.yml", "sac.yml", "ppo_plain.yml"}


@pytest.mark.parametrize(
    ("path", "env"), list(ZOO_RUNS), ids=[f"{p.parent.name}/{p.name}:{e}" for p, e in ZOO_RUNS]
)
def test_rl_zoo3_trains_every_block_with_its_hyperparameters(tmp_path: Path, path: Path, env: str) -> None:
    """A new user's command, ``python -m rl_zoo3.train --conf-file``, trains the block (here with fewer
    envs and steps) with every hyperparameter of it: the residual wrapper (the clocked one too), the
    clock schedule's env wrapper, the env options and the normalisation included."""
    from stable_baselines3 import PPO, SAC

    steps, extra, action_shape = ZOO_RUNS[(path, env)]
    algo = "sac" if path.name.startswith("sac") else "ppo"
    overrides = {"n_envs": 2, **extra}
    from rl_zoo3.train import train

    # `python -m rl_zoo3.train ARGS` runs train() on sys.argv: run here, in this process (tests/inprocess.py)
    res = run_main(
        argv_main(train, "rl_zoo3.train"),
        [
            "--algo", algo, "--env", env, "--gym-packages", "crane_env",
            "--conf-file", str(path), "-n", str(steps), "--seed", "3", "--eval-freq", "-1",
            "--vec-env", "dummy", "-f", str(tmp_path), "--hyperparams", *(f"{k}:{v}" for k, v in overrides.items()),
        ],
        cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (run,) = (tmp_path / algo).glob(f"{env}_*")
    saved = dict(yaml.load((run / env / "config.yml").read_text(), Loader=_ZooLoader))
    ours = yaml.safe_load(path.read_text())[env]
    for key, value in ours.items():
        got = saved[key]
        if key == "normalize" and "gamma" in ours:  # rl-zoo3 sets VecNormalize's gamma to the algorithm's
            value = {**value, "gamma": ours["gamma"]}
        if key == "policy_kwargs" and algo == "sac":  # SB3's SAC adds its default use_sde=False in place
            got = {k: v for k, v in got.items() if k != "use_sde"}
        assert got == overrides.get(key, value), key
    model = (SAC if algo == "sac" else PPO).load(run / f"{env}.zip", device="cpu")
    assert model.num_timesteps == steps and model._n_updates > 0  # it learned
    assert model.gamma == ours["gamma"]
    assert model.action_space.shape == action_shape
    assert (run / env / "vecnormalize.pkl").exists()
