"""The fixed-step integrators (DP5, the environments'; RK4) against the accurate solver, and
reproducibility of the compiled core."""

from __future__ import annotations

import numpy as np
import pytest

from crane_env import paper_cycle, simulate


@pytest.fixture(scope="module")
def cycle_runs() -> dict[str, object]:
    controls = paper_cycle()
    return {
        m: simulate(controls, duration=90.0, wind_speed=20.0, wind_direction=0.0, method=m)
        for m in ("accurate", "rk4", "dp5")
    }


def test_rk4_matches_the_accurate_solver_on_the_paper_cycle(cycle_runs) -> None:
    """Paper cycle, 20 m/s wind: RK4 at 0.05 s stays within 1 mm of DOP853 (rtol = atol = 1e-10) over 90 s."""
    acc, rk4 = cycle_runs["accurate"], cycle_runs["rk4"]
    np.testing.assert_array_equal(acc.t, rk4.t)
    err = np.linalg.norm(acc.com - rk4.com, axis=1)
    assert err.max() < 1e-3, f"max |ΔC| = {err.max():.3e} m"
    np.testing.assert_allclose(acc.joints, rk4.joints, atol=1e-12)  # same actuator plan
    # the comparison is not vacuous: the load moved metres and swung tens of degrees
    assert np.ptp(acc.com[:, 0]) > 5.0 and np.degrees(acc.sway_angle.max()) > 10.0
    # and a coarse RK4 does show an error: the test can tell integrators apart
    coarse = simulate(paper_cycle(), duration=90.0, wind_speed=20.0, method="rk4", substeps=1)
    assert np.linalg.norm(acc.com - coarse.com, axis=1).max() > err.max()


def test_dp5_matches_the_accurate_solver_with_one_step_per_period(cycle_runs) -> None:
    """The environments' integrator: one Dormand–Prince 5 step per 0.1 s stays within 0.5 mm of
    DOP853 over the paper cycle with 20 m/s wind (seen: 0.21 mm), where one RK4 step per period errs
    by 3.5 mm."""
    acc, dp5 = cycle_runs["accurate"], cycle_runs["dp5"]
    err = np.linalg.norm(acc.com - dp5.com, axis=1)
    assert err.max() < 5e-4, f"max |ΔC| = {err.max():.3e} m"
    coarse_rk4 = simulate(paper_cycle(), duration=90.0, wind_speed=20.0, method="rk4", substeps=1)
    assert np.linalg.norm(acc.com - coarse_rk4.com, axis=1).max() > 5 * err.max()
    # halving the step shrinks the error by about 2^5 where the truncation error dominates
    fine = simulate(
        paper_cycle(), duration=90.0, wind_speed=20.0, wind_direction=0.0, method="dp5", substeps=2
    )
    assert np.linalg.norm(acc.com - fine.com, axis=1).max() < err.max() / 8


def test_dp5_leaves_the_end_of_period_evaluation_in_aux() -> None:
    """FSAL: after a period, aux holds the tension, force and area of a fresh RHS at the new state."""
    from crane_env.physics.dynamics import AUX_SIZE, STATE_SIZE, rhs
    from crane_env.physics.integrators import DP5_SCRATCH_ROWS, dp5_period
    from crane_env.simulation import plan_open_loop

    plan = plan_open_loop(paper_cycle(), duration=90.0, wind_speed=15.0, wind_direction=0.5)
    y = plan.y0.copy()
    k, aux = np.zeros((DP5_SCRATCH_ROWS, STATE_SIZE)), np.zeros(AUX_SIZE)
    for p in range(200):  # into the slewing, where the tip accelerates
        assert (
            dp5_period(y, plan.q[p], plan.qd[p], plan.qdd[p], plan.winds[p], plan.model, plan.dt, 1, k, aux)
            == 0
        )
    dy, fresh = np.zeros(STATE_SIZE), np.zeros(AUX_SIZE)
    p = 199
    rhs(plan.dt, y, plan.q[p], plan.qd[p], plan.qdd[p], plan.winds[p], plan.model, dy, fresh)
    np.testing.assert_array_equal(aux, fresh)
    np.testing.assert_array_equal(k[6], dy)
    # the tension changes by kN per period here, so a value left from an earlier stage would show
    start = np.zeros(AUX_SIZE)
    rhs(0.0, y, plan.q[p + 1], plan.qd[p + 1], plan.qdd[p + 1], plan.winds[p + 1], plan.model, dy, start)
    assert abs(aux[0] - 7000 * 9.81) > 1000 and abs(aux[0] - start[0]) > 1.0


def test_wind_changes_the_cycle(cycle_runs) -> None:
    calm = simulate(paper_cycle(), duration=90.0, method="rk4")
    shift = np.linalg.norm(cycle_runs["rk4"].com - calm.com, axis=1).max()
    assert shift > 0.05  # 20 m/s moves a 7 t box by centimetres at least


def test_rk4_is_bitwise_reproducible() -> None:
    a = simulate(paper_cycle(), duration=30.0, wind_speed=15.0, wind_direction=1.0, method="rk4")
    b = simulate(paper_cycle(), duration=30.0, wind_speed=15.0, wind_direction=1.0, method="rk4")
    assert np.array_equal(a.states, b.states)


def test_t_reached_is_optional_and_leaves_the_normal_path_unchanged() -> None:
    """The optional ``t_reached`` output says how far a period got and changes nothing else (the
    slack event search is a separate call, off the normal path)."""
    from crane_env.physics.dynamics import AUX_SIZE, STATE_SIZE
    from crane_env.physics.integrators import DP5_SCRATCH_ROWS, dp5_period, rk4_period
    from crane_env.simulation import plan_open_loop

    plan = plan_open_loop(paper_cycle(), duration=30.0, wind_speed=15.0, wind_direction=0.5)
    for period, n_sub in ((dp5_period, 1), (dp5_period, 2), (rk4_period, 2)):
        ya, yb = plan.y0.copy(), plan.y0.copy()
        ka, kb = np.zeros((DP5_SCRATCH_ROWS, STATE_SIZE)), np.zeros((DP5_SCRATCH_ROWS, STATE_SIZE))
        aa, ab, reached = np.zeros(AUX_SIZE), np.zeros(AUX_SIZE), np.zeros(1)
        for p in range(120):
            args = (plan.q[p], plan.qd[p], plan.qdd[p], plan.winds[p], plan.model, plan.dt, n_sub)
            assert period(ya, *args, ka, aa) == 0
            assert period(yb, *args, kb, ab, reached) == 0
            assert reached[0] == plan.dt
        np.testing.assert_array_equal(ya, yb)
        np.testing.assert_array_equal(aa, ab)


def test_the_env_step_still_ends_on_a_slack_rope_with_a_finite_state() -> None:
    """A winch that pays out faster than free fall slackens the rope in the first period: the env's
    step (dp5_period inside) terminates with ``"slack_rope"`` and finite observation and info."""
    from crane_env import CraneParams
    from crane_env.envs import CraneWindEnv

    crane = CraneParams(max_speeds=(0.18, 0.18, 0.036, 10.0), ramp_time=0.05)
    # (the paper scenario refuses this crane: its cycle would pay out 25 m of rope into the ground)
    env = CraneWindEnv(crane=crane, wind_speed=0.0, scenario="pick_and_place")
    env.reset(seed=0)
    _, start = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 0.0, 1.0], np.float32))
    assert terminated and not truncated and info["failure"] == "slack_rope"
    # the state is the one at the slack event, not at the period's end: here the winch's acceleration
    # (200 m/s², above g) slackens the rope at once, so the joints have not moved yet (they would have
    # paid out 0.1 m by the end of the period)
    assert info["joints"][3] == pytest.approx(start["joints"][3], abs=1e-6) and info["cable_tension"] < 0
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    arrays = [v for v in info.values() if isinstance(v, np.ndarray)]
    assert arrays and all(np.all(np.isfinite(v)) for v in arrays)
    env.close()
