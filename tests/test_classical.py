"""The classical anti-sway controller (agents.classical.lqr_model, agents.classical.lqr): the linear design and the
reference path."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import scipy.linalg

from agents.classical.lqr_model import (
    DEFAULT_WEIGHTS,
    STORM_WEIGHTS,
    LQRConfig,
    LQRWeights,
    axis_model,
    closed_loop_eigenvalues,
    discrete_axis_model,
    lqr_gain,
    plan_reference,
    sway_omega2,
)
from crane_env import CraneParams, LoadParams
from crane_env.physics.kinematics import tip_state

CRANE = CraneParams()
DT = CRANE.control_period
LOADS = [
    LoadParams(mass=2000.0, length=5.0, width=2.0, height=2.0, attach_height=1.0, drag_coefficient=1.3),
    LoadParams(mass=12000.0, length=2.0, width=1.0, height=1.0, attach_height=0.5, drag_coefficient=0.8),
    LoadParams(),
    LoadParams(mass=2000.0, length=2.0, width=1.0, height=2.0, attach_height=0.0),
]


def _closed_loop(omega2: float, damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    phi, gamma = discrete_axis_model(omega2, damping, DT)
    return phi, gamma, lqr_gain(omega2, damping, DT)


def _scheduled_weight_sets() -> list[LQRWeights]:
    """The weight set the wind schedule picks for mean drags per mass (m/s²) of 0 (calm) to 0.4
    (above the storm end of the schedule), in steps that pick each set once."""
    from agents.classical.lqr_kernel import kernel_params, weight_level, weight_sets

    params = kernel_params(LQRConfig())
    sets = weight_sets(params)
    return [sets[weight_level(params, drag)] for drag in (0.0, 0.1, 0.15, 0.2, 0.4)]


def test_the_wind_schedule_goes_from_the_calm_to_the_storm_design() -> None:
    sets = _scheduled_weight_sets()
    assert sets[0] == DEFAULT_WEIGHTS and sets[-1] == STORM_WEIGHTS
    assert [w.c for w in sets] == sorted((w.c for w in sets), reverse=True) and len(set(sets)) == 5


@pytest.mark.parametrize("load", LOADS)
def test_closed_loop_is_stable_over_rope_length_and_load(load: LoadParams) -> None:
    for weights in _scheduled_weight_sets():
        for rho in np.linspace(CRANE.winch_limits[0], CRANE.winch_limits[1], 25):
            for damping in (0.0, 0.05, 0.3):  # aerodynamic damping b (1/s): calm to a light box in a storm
                eig = closed_loop_eigenvalues(sway_omega2(float(rho), load), damping, DT, weights)
                assert np.max(np.abs(eig)) < 1.0 - 1e-4, (weights, rho, damping, eig)


def test_converges_on_the_linear_pendulum() -> None:
    for rho in (1.0, 5.0, 25.0):
        phi, gamma, k = _closed_loop(sway_omega2(rho, LoadParams()), 0.0)
        z = np.array([1.0, 0.0, 0.5, 0.2, 0.0])  # 1 m off, swinging
        for _ in range(int(120 / DT)):
            z = phi @ z - gamma[:, 0] * (k @ z)
        assert np.all(np.abs(z) < 1e-3), (rho, z)


def test_integral_action_leaves_no_steady_error_in_a_steady_wind() -> None:
    """A constant force per mass d on the load that the feed-forward does not know (a steady wind):
    C's position error goes to zero and the rope leans in the wind."""
    omega2 = sway_omega2(10.0, LoadParams())
    phi, gamma, k = _closed_loop(omega2, 0.0)
    a, _ = axis_model(omega2, 0.0)
    m = np.zeros((6, 6))
    m[:5, :5] = a
    m[1, 5] = m[3, 5] = 1.0  # d enters both accelerations, c̈ and s̈
    w = scipy.linalg.expm(m * DT)[:5, 5]
    d = 0.8  # m/s²: about 4.7° of lean
    z = np.zeros(5)
    for _ in range(int(300 / DT)):
        z = phi @ z - gamma[:, 0] * (k @ z) + w * d
    assert abs(z[0]) < 1e-4 and abs(z[1]) < 1e-5
    assert z[2] == pytest.approx(d / omega2, rel=1e-3)


def _random_tasks(n: int) -> list[tuple[np.ndarray, np.ndarray, LoadParams]]:
    import gymnasium as gym

    import crane_env  # noqa: F401  (registers the tracks)
    from agents.base import observed_load
    from crane_env.envs.contract import OBSERVATION

    env = gym.make("CraneWindPickPlace-v0")
    out = []
    for seed in range(1000, 1000 + n):
        obs, info = env.reset(seed=seed)
        joints = obs[OBSERVATION.slice("joints")].astype(float)
        out.append((joints, np.asarray(info["target"]), observed_load(obs)))
    env.close()
    return out


def test_reference_stays_within_the_joint_limits_and_clears_the_ground() -> None:
    lim = CRANE.limits
    for start, target, load in _random_tasks(40):
        plan = plan_reference(start, target, load, CRANE)
        for j in (1, 2, 3):
            assert np.all(plan.q[:, j] >= lim[j, 0] - 1e-9) and np.all(plan.q[:, j] <= lim[j, 1] + 1e-9)
        assert np.all(np.abs(plan.qd) <= np.asarray(CRANE.max_speeds) + 1e-9)
        bottom = plan.com[:, 2] - 0.5 * load.height  # the upright hanging box's underside
        assert np.min(bottom) > 0.25, (start, target, np.min(bottom))
        assert np.allclose(plan.com[-1], target, atol=1e-6)  # it ends on the target, at rest
        assert np.allclose(plan.qd[-1], 0.0)


def test_reference_hoists_first_and_lowers_last() -> None:
    load = LoadParams()
    th = math.radians(60.0)
    tip_z = 2.5 + 10.0 * math.cos(th)
    up = plan_reference(np.array([0.0, 10.0, th, 12.0]), np.array([-5.0, 8.0, tip_z - 4.0]), load, CRANE)
    assert up.qd[1, 3] < 0  # hoists from the first steps
    down = plan_reference(np.array([0.0, 10.0, th, 3.0]), np.array([-5.0, 8.0, 1.5]), load, CRANE)
    first = int(np.argmax(np.abs(down.qd[:, 3]) > 0))
    assert first > 0.3 * down.end and np.all(down.qd[first:, 3] >= -1e-12)  # lowers late, only down


@pytest.mark.parametrize("load", LOADS)
@pytest.mark.parametrize("rho", [1.0, 5.0, 20.0])
def test_observer_model_has_the_compound_pendulums_modes(load: LoadParams, rho: float) -> None:
    """The observer's double pendulum (undamped) swings at the compound pendulum's frequencies: its
    sway mode is the period of shaping.pendulum_period in each plane (x: radial, y: tangential at the
    start heading); the disturbance state is a free integrator."""
    from agents.classical.lqr_model import observer_model
    from agents.classical.shaping import pendulum_period

    for axis, plane in ((0, "radial"), (1, "tangential")):
        a, b = observer_model(rho, load, 0.0, CRANE.gravity, axis)
        omegas = np.sort(np.abs(np.linalg.eigvals(a[:4, :4]).imag))
        assert np.all(np.abs(np.linalg.eigvals(a[:4, :4]).real) < 1e-9)  # undamped: no growth, no decay
        period = pendulum_period(rho, load, CRANE.gravity, plane)
        assert np.min(np.abs(omegas - 2 * math.pi / period)) < 1e-6 * (2 * math.pi / period)
        assert b[1, 0] == 1.0 and np.all(a[4] == 0.0)


def test_observer_model_is_the_simple_pendulum_without_an_attachment_offset() -> None:
    from agents.classical.lqr_model import observer_model

    load = LoadParams(mass=2000.0, length=2.0, width=1.0, height=2.0, attach_height=0.0)
    a, _ = observer_model(8.0, load, 0.0, 9.81, 0)
    assert a[1, 0] == pytest.approx(-9.81 / 8.0) and a[1, 2] == 0.0 and a[3, 0] == 0.0


def test_observer_tracks_c_on_the_noisy_track() -> None:
    """Passively (a shaped open-loop agent drives), the LQR's noisy-track observer estimates C's
    offset from the tip and its rate for the period ahead from the delayed, noisy rope angle, far
    better than the rope angle's own reading would: checked against the true state in info
    (``observer_state``, the estimate the controller acted on)."""
    import gymnasium as gym

    import crane_env  # noqa: F401
    from agents import load_agent
    from agents.classical.lqr import LQRAgent

    env = gym.make("CraneWindNoisy-v0")
    driver, lqr = load_agent("direct_zv"), LQRAgent()
    obs, info = env.reset(seed=1001)
    err_s, err_v, true_v = [], [], []
    for _ in range(600):
        lqr.act(obs, info)
        action = np.clip(np.asarray(driver.act(obs, info), dtype=float), -1.0, 1.0)
        lqr.given(action)  # the observer must know the command that was really given
        obs, _, term, trunc, info = env.step(action)
        state = lqr.observer_state
        assert state is not None
        s = state["rope_offset"] + state["box_offset"]
        sd = state["rope_offset_rate"] + state["box_offset_rate"]
        q, qd = np.asarray(info["joints"]), np.asarray(info["joint_velocities"])
        tip = tip_state(*q[:3], *qd[:3], 0.0, 0.0, 0.0, CRANE.boom_foot_offset, CRANE.boom_foot_height)
        err_s.append(s - (np.asarray(info["load_com"])[:2] - tip[:2]))
        v = np.asarray(info["load_velocity"])[:2] - tip[3:5]
        err_v.append(sd - v)
        true_v.append(v)
        assert not (term or trunc)
    env.close()
    rms_s, rms_v = np.sqrt(np.mean(np.square(err_s))), np.sqrt(np.mean(np.square(err_v)))
    # measured 0.025 m and 0.49 of the rate; with one mean inertia for both axes 0.037 m and 0.77
    assert rms_s < 0.03, rms_s  # m
    assert rms_v < 0.6 * np.sqrt(np.mean(np.square(true_v))), (rms_v, np.sqrt(np.mean(np.square(true_v))))


@pytest.mark.parametrize("load", [ld for ld in LOADS if ld.attach_height > 0])
def test_the_rocking_design_has_the_double_pendulums_modes_and_is_stable(load: LoadParams) -> None:
    """The seven-state model (c, ċ, a, ȧ, e, ė, I) swings at the observer model's two frequencies
    (docs/model.md §2's small oscillations for the default load), and its LQR is stable over the rope
    range, the scheduled weights and the damping; a load that cannot rock (h = 0) is refused."""
    from agents.classical.lqr_model import observer_model, rocking_axis_model, rocking_lqr_gain

    with pytest.raises(ValueError, match="attach_height"):
        rocking_lqr_gain(5.0, LOADS[-1])

    for axis in (0, 1):
        a7, _ = rocking_axis_model(5.0, load, 0.0, CRANE.gravity, axis)
        a5, _ = observer_model(5.0, load, 0.0, CRANE.gravity, axis)
        w7 = np.sort(np.abs(np.linalg.eigvals(a7).imag))[-4:]
        w5 = np.sort(np.abs(np.linalg.eigvals(a5[:4, :4]).imag))
        np.testing.assert_allclose(w7, w5, rtol=1e-9)
    periods = sorted(2 * math.pi / w for w in w7[::2])
    if load == LoadParams():
        np.testing.assert_allclose(periods, [1.311, 4.952], atol=1e-3)  # docs/model.md §2, tangential plane
    from agents.classical.lqr_model import _zero_order_hold

    for weights in (DEFAULT_WEIGHTS, STORM_WEIGHTS):
        for rho in np.linspace(CRANE.winch_limits[0], CRANE.winch_limits[1], 12):
            for damping in (0.0, 0.3):
                for axis in (0, 1):
                    phi, gamma = _zero_order_hold(
                        *rocking_axis_model(float(rho), load, damping, CRANE.gravity, axis), DT
                    )
                    k = rocking_lqr_gain(float(rho), load, damping, DT, weights, 0.1, CRANE.gravity, axis)
                    eig = np.linalg.eigvals(phi - np.outer(gamma, k))
                    assert np.max(np.abs(eig)) < 1.0 - 1e-4, (rho, damping, axis, eig)


def test_the_rocking_design_damps_the_rocking_faster_than_the_slow_mode_design() -> None:
    """On the seven-state model, the double pendulum's own LQR damps the box's rocking mode more than
    the slow-mode gain fed a + e does (the reason to try it on the noisy track)."""
    from agents.classical.lqr_model import (
        _FIVE_OF_SEVEN,
        _zero_order_hold,
        rocking_axis_model,
        rocking_lqr_gain,
    )

    load, rho = LoadParams(), 5.0
    phi, gamma = _zero_order_hold(*rocking_axis_model(rho, load, 0.0, CRANE.gravity, 1), DT)
    k5 = lqr_gain(sway_omega2(rho, load), 0.0, DT) @ _FIVE_OF_SEVEN
    k7 = rocking_lqr_gain(rho, load, 0.0, DT, DEFAULT_WEIGHTS, 0.1, CRANE.gravity, 1)

    def rocking_decay(k: np.ndarray) -> float:  # |z| per period of the fastest-turning closed-loop pole
        eig = np.linalg.eigvals(phi - np.outer(gamma, k))
        return float(np.abs(eig[np.argmax(np.abs(np.angle(eig)))]))

    assert rocking_decay(k7) < rocking_decay(k5) - 0.01, (rocking_decay(k7), rocking_decay(k5))


def test_the_lqr_refuses_a_bad_rocking_bound_and_reports_its_filter_only_on_the_noisy_track() -> None:
    import gymnasium as gym

    import crane_env  # noqa: F401
    from agents.classical.lqr import LQRAgent, LQRConfig

    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="rocking"):
            LQRAgent(LQRConfig(rocking=bad))
    for env_id, noisy in (("CraneWindPickPlace-v0", False), ("CraneWindNoisy-v0", True)):
        env = gym.make(env_id)
        agent = LQRAgent(LQRConfig(rocking=0.1))
        obs, info = env.reset(seed=1002)
        for _ in range(50):
            obs, *_ = env.step(agent.act(obs, info))
        state = agent.observer_state
        assert (state is not None) == noisy
        assert (agent.quarter_turn is not None) == noisy
        if state is not None:
            assert set(state) == {
                "rope_offset",
                "rope_offset_rate",
                "box_offset",
                "box_offset_rate",
                "unexplained_force",
            }
            assert all(v.shape == (2,) and np.all(np.isfinite(v)) for v in state.values())
        env.close()


def test_the_box_offset_from_the_observation_is_c_minus_the_attachment() -> None:
    """On a track that observes the true state, the rocking design reads e = C − P from body_z and
    its rate from omega: checked against info's C and P, the rate against their finite difference."""
    import gymnasium as gym

    import crane_env  # noqa: F401
    from agents import load_agent
    from agents.base import observed_load
    from agents.classical.lqr_kernel import box_offset

    env = gym.make("CraneWindPickPlace-v0")
    driver = load_agent("direct_zv")
    obs, info = env.reset(seed=1003)
    h = observed_load(obs).attach_height
    offsets, rates = [], []
    for _ in range(150):
        e0, e1, ed0, ed1 = box_offset(np.asarray(obs, dtype=float), h)
        e, ed = np.array([e0, e1]), np.array([ed0, ed1])
        truth = (np.asarray(info["load_com"]) - np.asarray(info["attachment"]))[:2]
        np.testing.assert_allclose(e, truth, atol=1e-5)  # float32 observation
        offsets.append(e)
        rates.append(ed)
        obs, _, term, trunc, info = env.step(driver.act(obs, info))
        assert not (term or trunc)
    env.close()
    offsets_, rates_ = np.array(offsets), np.array(rates)
    assert np.max(np.abs(offsets_)) > 1e-2  # the box did rock: the check is not on zeros
    # the trapezoid rule on 0.1 s samples of a ~1 s rocking: a few per cent
    difference = np.diff(offsets_, axis=0) / DT - 0.5 * (rates_[1:] + rates_[:-1])
    assert np.sqrt(np.mean(difference**2)) < 0.05 * np.sqrt(np.mean(rates_**2))


def test_the_drive_model_stops_on_the_joint_limits_as_the_drives_do() -> None:
    """The noisy-track drive model is the drives' own (crane_env.physics.actuators): a telescope driven
    out at full speed parks on its bound, it does not drift past it."""
    from agents.classical.lqr_kernel import _drive_period, kernel_params

    params = kernel_params(LQRConfig())
    q, qd = np.array([0.0, 19.0, 1.0, 5.0]), np.zeros(4)
    q1, qd1, record = np.empty(4), np.empty(4), np.empty(8)
    for _ in range(100):
        _drive_period(params, q, qd, np.array([0.0, 1.0, 0.0, 0.0]), 0.0, 0.0, 0.0, q1, qd1, record)
        q, qd = q1.copy(), qd1.copy()
    assert q[1] == pytest.approx(CRANE.limits[1][1], abs=1e-9) and qd[1] == pytest.approx(0.0, abs=1e-9)


def test_a_joint_on_its_bound_hands_the_radial_motion_to_the_other() -> None:
    import dataclasses

    from agents.classical.lqr_kernel import _joint_command, kernel_params, plan_table

    start, target = np.array([0.0, 20.0, 1.0, 5.0]), np.array([18.0, 0.0, 3.0])
    plan = plan_reference(start, target, LoadParams(), CRANE)
    table = plan_table(plan)  # rows 0 and 1: the reference now and one period on

    def command(crane: CraneParams) -> np.ndarray:  # 1 m/s radially out (φ = 0: along x)
        out = np.empty(4)
        params = kernel_params(LQRConfig(crane=crane))
        _joint_command(params, start, 1.0, 0.0, table[0], table[1], float(plan.com[0, 2]), out)
        return out

    out = command(CRANE)
    assert abs(out[1]) < 1e-3 and out[2] > 0.0  # the telescope on its 20 m bound takes no share: the luff all
    roomy = dataclasses.replace(CRANE, telescope_limits=(8.0, 30.0))
    both = command(roomy)  # with room to telescope, both share the motion
    assert both[1] > 0.5 and 0.0 < both[2] < out[2]


# noisy-track episodes (selection seeds, as the other tests of the filter): in 1003 a 3.9 t box of
# 2.8 × 1.5 × 1.7 m turns to and fro in 14.5 m/s of wind; in 1014 a 6.4 t box keeps its heading in 4.7 m/s
def _heading_record(seed: int, **kwargs: object) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(the filter's quarter_turn, whether the box is truly nearer a quarter turn, the commands) per
    step of the LQR on one noisy episode."""
    import gymnasium as gym

    import crane_env  # noqa: F401
    from agents.classical.lqr import LQRAgent, LQRConfig

    env = gym.make("CraneWindNoisy-v0")
    agent = LQRAgent(LQRConfig(clock_rate=1.1, **kwargs))  # type: ignore[arg-type]
    obs, info = env.reset(seed=seed)
    picks, truth, commands = [], [], []
    done = False
    while not done:
        command = agent.act(obs, info)
        commands.append(command)
        obs, _, term, trunc, info = env.step(command)
        done = term or trunc
        picks.append(agent.quarter_turn)
        yaw = float(info["bryant"][2]) % math.pi
        truth.append(math.pi / 4 < yaw < 3 * math.pi / 4)
    env.close()
    return np.array(picks), np.array(truth), commands


def test_the_heading_filter_follows_a_box_that_turns_in_the_wind() -> None:
    """The noisy track does not observe the box's axes, yet the rocking inertia per world axis turns
    with the box. The filter runs under the start heading and a quarter turn, and picks the heading
    the rope's readings fit better: checked against the true yaw in info, on an episode in which a
    light box turns to and fro (so neither constant guess would pass)."""
    picks, truth, _ = _heading_record(1003)
    assert picks.dtype == bool  # never None on the noisy track
    assert 0.3 < truth.mean() < 0.7, truth.mean()
    agreement = float(np.mean(picks == truth))
    assert agreement > 0.8, agreement


def test_without_a_turn_the_heading_filter_changes_nothing() -> None:
    """On an episode in which the box keeps near its start heading the filter never switches, and the
    commands are bitwise those of the start-heading design (``heading_filter=False``)."""
    picks, truth, commands = _heading_record(1014)
    assert not truth.any() and not picks.any()
    off_picks, _, off_commands = _heading_record(1014, heading_filter=False)
    assert all(p is None for p in off_picks)
    assert len(commands) == len(off_commands)
    assert all(np.array_equal(a, b) for a, b in zip(commands, off_commands, strict=True))


@pytest.mark.parametrize("name", ["heading_memory", "heading_margin"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_the_lqr_refuses_bad_heading_filter_settings(name: str, bad: float) -> None:
    from agents.classical.lqr import LQRAgent, LQRConfig

    with pytest.raises(ValueError, match=name):
        LQRAgent(LQRConfig(**{name: bad}))  # type: ignore[arg-type]


# --- the configuration ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "bad"),
    [
        ("crane", None),
        ("weights", (0.1, 0.2)),
        ("storm_weights", 1.0),
        ("storm_schedule", (0.25, 0.05)),
        ("storm_schedule", (0.05,)),
        ("mean_wind_time_constant", -1.0),
        ("wind_time_constant", float("nan")),
        ("null_gain", float("inf")),
        ("height_gain", -0.1),
        ("integral_limit", 0.0),
        ("speed_margin", 1.5),
        ("accel_margin", 0.0),
        ("rope_sigma", 0.0),
        ("process_noise", (0.01, -0.01, 0.05)),
        ("process_noise", (0.01, 0.01)),
        ("sensor_delay_steps", 1.5),
        ("dead_time_steps", -1),
        ("per_axis", 1),
        ("heading_filter", "yes"),
        ("clock_rate", 2.5),
    ],
)
def test_the_lqr_config_refuses_a_bad_field_by_name(name: str, bad: object) -> None:
    from agents.classical.lqr import LQRConfig

    with pytest.raises(ValueError, match=name):
        LQRConfig(**{name: bad})  # type: ignore[arg-type]


def test_the_lqr_presets_are_the_shipped_designs_by_name() -> None:
    import dataclasses

    from agents import FAST_CLOCK, load_agent
    from agents.classical.lqr import LQR_PRESETS, LQRAgent, LQRConfig

    assert set(LQR_PRESETS) == {"lqr", "lqr_pendulum", "lqr_fast"}
    assert LQR_PRESETS["lqr"] == LQRConfig()
    assert (
        LQR_PRESETS["lqr_fast"] == dataclasses.replace(LQRConfig(), clock_rate=FAST_CLOCK)
        and FAST_CLOCK == 1.1
    )
    assert LQR_PRESETS["lqr_pendulum"].rocking is None
    for name, config in LQR_PRESETS.items():
        agent = LQRAgent.from_preset(name)
        assert agent.name == name and agent.config == config and agent.base_clock_rate == config.clock_rate
        loaded = load_agent(name)
        assert isinstance(loaded, LQRAgent) and loaded.config == config
    with pytest.raises(dataclasses.FrozenInstanceError):
        LQR_PRESETS["lqr"].clock_rate = 2.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="name"):
        LQRAgent.from_preset("lqr_slow")
    with pytest.raises(ValueError, match="config"):
        LQRAgent({"clock_rate": 1.1})  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["lqr", "lqr_fast", "lqr_pendulum"])
def test_the_lqr_acts_without_the_anemometer_as_in_calm_air(name: str) -> None:
    """``observe_wind=False`` (42 entries): the LQR reads the missing anemometer as calm air. In a calm
    episode (where the anemometer reads 0) its commands are bitwise those it gives with the anemometer;
    an observation of another length is refused by name, and changes nothing."""
    import gymnasium as gym

    import crane_env  # noqa: F401
    from agents import load_agent

    calm = {"wind_speed": 0.0, "gusts": False, "turbulence_intensity": 0.0}
    commands: dict[bool, list[np.ndarray]] = {}
    for observe in (True, False):
        env = gym.make("CraneWind-v0", observe_wind=observe)
        agent = load_agent(name)
        obs, info = env.reset(seed=1001, options=calm)
        assert obs.shape == ((44,) if observe else (42,))
        commands[observe] = []
        for _ in range(60):
            command = agent.act(obs, info)
            commands[observe].append(command)
            obs, _, term, trunc, info = env.step(command)
            assert not (term or trunc)
        if not observe:
            twin = copy.deepcopy(agent)
            with pytest.raises(ValueError, match="obs"):
                agent.act(obs[:40], info)
            # the refused call changed nothing: the next command is the untouched twin's
            assert np.array_equal(agent.act(obs, info), twin.act(obs, info))
        env.close()
    assert any(np.any(c != 0) for c in commands[False])
    assert all(np.array_equal(a, b) for a, b in zip(commands[True], commands[False], strict=True))
