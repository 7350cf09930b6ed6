"""Reproduce the figure set of the paper (Sections 4.1–4.2) and a summary table of the runs.

Run as ``python -m crane_env.paper --out figures/`` (options ``--method {accurate,rk4}``, ``--no-progress``).

What is simulated (docs/model.md §7), every run exactly once and shared between the figures:

* the three "mathematical pendulum" variants (planar, rotational, spatial) of :data:`PAPER_PENDULUMS`:
  static boom at the start pose, 20 s, wind 0/10/20 m/s toward +x, the **absolute** wind
  (``relative_wind=False``, the paper's form), with the variable and with the fixed effective area
  (the area seen at the initial orientation); without wind the area mode is irrelevant, so there is one
  no-wind run per variant;
* the 90 s work cycle of :func:`paper_cycle` with the **relative** wind (our default: drag on the air
  speed relative to the load) and the variable area, wind 10/20 m/s toward +x and toward +y, plus one
  0 m/s run (which still feels the drag of still air on the moving load) shared by both directions.

Files written to the output directory (all PNG at 120 dpi, matplotlib's Agg canvas, no pyplot state):

* ``pendulum_<variant>_trajectories.png``: P − Ω and C − Ω on the rotation plane x–y and on the lifting
  plane x–z, (a) variable and (b) fixed area, 0/10/20 m/s (paper Figs 3–6, 8–11, 13–16);
* ``pendulum_<variant>_wind_force.png``: |F_w| over time at 10 and 20 m/s, fixed (solid) vs variable
  (dotted) area (paper Figs 7, 12, 17);
* ``cycle_controls.png``: the joint velocities of the work cycle (paper Fig. 18);
* ``cycle_wind_<x|y>_trajectories.png``: C on x–y, x–z and y–z, 0/10/20 m/s (paper Figs 19–24);
* ``cycle_wind_<x|y>_orientation.png``: the box at t = 20/40/60/80 s, 0 vs 20 m/s (paper Figs 25–28);
* ``cycle_variation_<x|y|z>.png``: range-normalised % variation of C's coordinate against the no-wind
  run, wind toward +x and +y, 10 and 20 m/s (paper Figs 29–31; see :func:`percent_variation`);
* ``summary.csv`` and ``summary.md``: one row per run, and in the markdown the comparison with the
  paper's stated fixed-vs-variable wind-force differences.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from .physics.params import JOINT_NAMES, CraneParams, LoadParams
from .physics.rotation import bryant_to_matrix
from .scenarios import PAPER_CYCLE_DURATION, PAPER_PENDULUMS, paper_cycle
from .simulation import SimulationResult, simulate

__all__ = [
    "PAPER_FORCE_DIFFERENCES",
    "SUMMARY_COLUMNS",
    "RunSpec",
    "box_vertices",
    "build_parser",
    "expected_figures",
    "main",
    "percent_variation",
    "run_all",
]

#: Duration of the stationary-boom pendulum runs (s).
PENDULUM_DURATION = 20.0
#: Wind speeds of the paper (m/s).
WIND_SPEEDS = (0.0, 10.0, 20.0)
#: Wind directions of the work cycle: label -> direction the wind blows toward (rad from +x).
CYCLE_DIRECTIONS = {"x": 0.0, "y": math.pi / 2}
#: Times of the load-orientation snapshots (s).
SNAPSHOT_TIMES = (20.0, 40.0, 60.0, 80.0)
#: Window at the end of a run for the residual sway (s).
RESIDUAL_WINDOW = 10.0
#: Sample spacing of the runs (s) per method; the fixed-step RK4 samples whole control periods.
SAMPLE_DT = {"accurate": 0.05, "rk4": 0.1}

#: The paper's *stated* maximum difference between the wind-force magnitudes with the fixed and with
#: the variable effective area (N), by (variant, wind speed m/s) — quoted from Section 4.1, not computed.
PAPER_FORCE_DIFFERENCES: dict[tuple[str, float], float] = {
    ("planar", 10.0): 40.0,
    ("planar", 20.0): 170.0,
    ("rotational", 10.0): 200.0,
    ("rotational", 20.0): 1000.0,
    ("spatial", 10.0): 300.0,
    ("spatial", 20.0): 1200.0,
}

#: Columns of ``summary.csv`` (and of the rows :func:`run_all` returns).
SUMMARY_COLUMNS = (
    "scenario",
    "duration_s",
    "wind_speed_m_s",
    "wind_direction",
    "wind_model",
    "area_mode",
    "max_wind_force_N",
    "max_sway_deg",
    "residual_sway_deg",
    "max_effective_area_m2",
    "failure",
)

_SPEED_COLOURS = {0.0: "tab:blue", 10.0: "tab:orange", 20.0: "tab:red"}
_DPI = 120
_CYCLE = "work_cycle"
_AXIS = {"x": 0, "y": 1, "z": 2}
# faces of the box by vertex index 4·ix + 2·iy + iz (ix, iy, iz ∈ {0: −, 1: +}), see box_vertices
_BOX_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


@dataclass(frozen=True)
class RunSpec:
    """One simulation of the reproduction.

    Attributes:
        scenario: ``"planar"``, ``"rotational"``, ``"spatial"`` (pendulum variants) or ``"work_cycle"``.
        wind_speed: steady wind speed (m/s).
        direction: ``"x"`` or ``"y"`` (wind blowing toward +x / +y) or ``"none"`` without wind.
        area: ``"variable"``, ``"fixed"`` or ``"n/a"`` (absolute wind of 0 m/s: no drag at all).
        relative_wind: drag on the wind relative to the load (True) or on the absolute wind (False).
    """

    scenario: str
    wind_speed: float
    direction: str
    area: str
    relative_wind: bool

    @property
    def duration(self) -> float:
        """Simulated time (s)."""
        return PAPER_CYCLE_DURATION if self.scenario == _CYCLE else PENDULUM_DURATION

    @property
    def wind_direction(self) -> float:
        """Direction the wind blows toward (rad from +x); 0 when there is no wind."""
        return CYCLE_DIRECTIONS.get(self.direction, 0.0)

    @property
    def label(self) -> str:
        """Short human-readable name, e.g. ``"spatial 20 m/s +x fixed"``."""
        wind = "no wind" if self.wind_speed == 0 else f"{self.wind_speed:g} m/s +{self.direction}"
        return f"{self.scenario} {wind} {self.area}"


def _pendulum_spec(variant: str, speed: float, area: str) -> RunSpec:
    """The pendulum run (absolute wind toward +x); the no-wind run is shared by both area modes."""
    if speed == 0:
        return RunSpec(variant, 0.0, "none", "n/a", False)
    return RunSpec(variant, float(speed), "x", area, False)


def _cycle_spec(speed: float, direction: str) -> RunSpec:
    """The work-cycle run (relative wind, variable area); the 0 m/s run is shared by both directions."""
    if speed == 0:
        return RunSpec(_CYCLE, 0.0, "none", "variable", True)
    return RunSpec(_CYCLE, float(speed), direction, "variable", True)


def _all_specs() -> list[RunSpec]:
    specs: list[RunSpec] = []
    for variant in PAPER_PENDULUMS:
        specs.append(_pendulum_spec(variant, 0.0, "n/a"))
        for speed in WIND_SPEEDS[1:]:
            for area in ("variable", "fixed"):
                specs.append(_pendulum_spec(variant, speed, area))
    specs.append(_cycle_spec(0.0, "none"))
    for direction in CYCLE_DIRECTIONS:
        for speed in WIND_SPEEDS[1:]:
            specs.append(_cycle_spec(speed, direction))
    return specs


def expected_figures() -> list[str]:
    """File names of every PNG :func:`run_all` writes."""
    names = []
    for variant in PAPER_PENDULUMS:
        names += [f"pendulum_{variant}_trajectories.png", f"pendulum_{variant}_wind_force.png"]
    names.append("cycle_controls.png")
    for direction in CYCLE_DIRECTIONS:
        names += [f"cycle_wind_{direction}_trajectories.png", f"cycle_wind_{direction}_orientation.png"]
    names += [f"cycle_variation_{axis}.png" for axis in _AXIS]
    return names


def _simulate(spec: RunSpec, method: str) -> SimulationResult:
    if spec.scenario == _CYCLE:
        controls: np.ndarray | None = paper_cycle(spec.duration)
        kwargs: dict = {}
    else:
        case = PAPER_PENDULUMS[spec.scenario]
        controls = None
        kwargs = {"initial_offset": case.offset, "initial_velocity": case.velocity}
    return simulate(
        controls,
        duration=spec.duration,
        wind_speed=spec.wind_speed,
        wind_direction=spec.wind_direction,
        relative_wind=spec.relative_wind,
        fixed_area=spec.area == "fixed",
        method=method,
        sample_dt=SAMPLE_DT[method],
        **kwargs,
    )


# ----------------------------------------------------------------------------------------------------
# derived quantities


def percent_variation(coord_wind: np.ndarray, coord_calm: np.ndarray) -> np.ndarray:
    """Range-normalised percentage variation of a coordinate with wind against the no-wind run.

    ``100·(c_w(t) − c_0(t)) / max_t |c_0(t) − c_0(0)|``: the deviation caused by the wind, as a percentage
    of the largest excursion of the same coordinate from its start in the no-wind run. The paper's plain
    ratio ``(c_w − c_0)/c_0`` (Figs 29–31) is used with world coordinates that cross zero during the
    cycle, where it blows up; this normalisation keeps the same meaning (100 % = as large as the crane's
    own motion of that coordinate) and stays finite. A coordinate that never moves without wind gives NaN.

    Args:
        coord_wind: coordinate(s) with wind (m), shape (n,) or (n, k), sampled like ``coord_calm``.
        coord_calm: the same coordinate(s) without wind (m); if the runs differ in length (a failed run)
            both are cut to the shorter one.

    Returns:
        the variation (%), shape of the shorter input.
    """
    cw = np.asarray(coord_wind, dtype=float)
    c0 = np.asarray(coord_calm, dtype=float)
    n = min(len(cw), len(c0))
    cw, c0 = cw[:n], c0[:n]
    scale = np.max(np.abs(c0 - c0[0]), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 100.0 * (cw - c0) / np.where(scale > 0, scale, np.nan)
    return out


def box_vertices(com: Sequence[float], bryant: Sequence[float], load: LoadParams) -> np.ndarray:
    """The 8 vertices ``C + R·(±a/2, ±b/2, ±c/2)`` of the load box (m, world frame), shape (8, 3).

    Vertex ``4·ix + 2·iy + iz`` has the signs (ix, iy, iz), 0 for − and 1 for +.

    Args:
        com: centre of mass C (m).
        bryant: Bryant angles (Ψ, ϑ, Φ) of the load (rad).
        load: the box dimensions a, b, c (m).
    """
    rot = bryant_to_matrix(*(float(v) for v in bryant))
    half = 0.5 * np.array([load.length, load.width, load.height])
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    return np.asarray(com, dtype=float) + (signs * half) @ rot.T


def _residual_mask(t: np.ndarray, duration: float) -> np.ndarray:
    return t >= duration - RESIDUAL_WINDOW - 1e-9


def _summary_row(spec: RunSpec, res: SimulationResult) -> dict:
    force = np.linalg.norm(res.wind_force, axis=1)
    sway = np.degrees(res.sway_angle)
    tail = sway[_residual_mask(res.t, spec.duration)]
    return {
        "scenario": spec.scenario,
        "duration_s": spec.duration,
        "wind_speed_m_s": spec.wind_speed,
        "wind_direction": "none" if spec.direction == "none" else f"+{spec.direction}",
        "wind_model": "relative" if spec.relative_wind else "absolute",
        "area_mode": spec.area,
        "max_wind_force_N": float(np.max(force)),
        "max_sway_deg": float(np.max(sway)),
        "residual_sway_deg": float(np.max(tail)) if tail.size else math.nan,
        "max_effective_area_m2": float(np.max(res.effective_area)),
        "failure": res.failure or "none",
    }


def _force_differences(runs: dict[RunSpec, SimulationResult]) -> list[dict]:
    """max over time of ||F_fixed(t)| − |F_variable(t)|| (N) per pendulum variant and wind speed."""
    out = []
    for variant in PAPER_PENDULUMS:
        for speed in WIND_SPEEDS[1:]:
            fixed = runs[_pendulum_spec(variant, speed, "fixed")]
            var = runs[_pendulum_spec(variant, speed, "variable")]
            n = min(len(fixed.t), len(var.t))
            diff = np.abs(
                np.linalg.norm(fixed.wind_force[:n], axis=1) - np.linalg.norm(var.wind_force[:n], axis=1)
            )
            k = int(np.argmax(diff))
            paper = PAPER_FORCE_DIFFERENCES[(variant, speed)]
            out.append(
                {
                    "variant": variant,
                    "wind_speed_m_s": speed,
                    "paper_N": paper,
                    "ours_N": float(diff[k]),
                    "ours_over_paper": float(diff[k]) / paper,
                    "time_of_max_s": float(fixed.t[k]),
                    "fixed_force_N": float(np.max(np.linalg.norm(fixed.wind_force, axis=1))),
                }
            )
    return out


def _variation_extremes(runs: dict[RunSpec, SimulationResult]) -> list[dict]:
    """Largest |% variation| of each coordinate of C per wind direction and speed (work cycle)."""
    calm = runs[_cycle_spec(0.0, "none")]
    out = []
    for direction in CYCLE_DIRECTIONS:
        for speed in WIND_SPEEDS[1:]:
            res = runs[_cycle_spec(speed, direction)]
            pv = percent_variation(res.com, calm.com)
            dev = np.abs(res.com[: len(pv)] - calm.com[: len(pv)])
            for axis, i in _AXIS.items():
                out.append(
                    {
                        "direction": f"+{direction}",
                        "wind_speed_m_s": speed,
                        "coordinate": axis,
                        "max_abs_percent": float(np.nanmax(np.abs(pv[:, i]))),
                        "max_abs_deviation_m": float(np.max(dev[:, i])),
                    }
                )
    return out


# ----------------------------------------------------------------------------------------------------
# figures


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path, files: list[Path]) -> None:
    fig.savefig(path, dpi=_DPI)
    files.append(path)


def _speed_label(speed: float) -> str:
    return f"V_w = {speed:g} m/s"


def _plot_pendulum_trajectories(
    variant: str, runs: dict[RunSpec, SimulationResult], path: Path, files: list
) -> None:
    fig = _figure(20, 9.5)
    axes = fig.subplots(2, 4)
    panels = (
        ("attachment", (0, 1), "P − Ω", "rotation plane x–y"),
        ("attachment", (0, 2), "P − Ω", "lifting plane x–z"),
        ("com", (0, 1), "C − Ω", "rotation plane x–y"),
        ("com", (0, 2), "C − Ω", "lifting plane x–z"),
    )
    names = "xyz"
    for row, (area, tag) in enumerate(
        (("variable", "(a) variable effective area"), ("fixed", "(b) fixed area"))
    ):
        for col, (attr, (i, j), what, plane) in enumerate(panels):
            ax = axes[row, col]
            for speed in WIND_SPEEDS:
                res = runs[_pendulum_spec(variant, speed, area)]
                rel = getattr(res, attr) - res.tip
                ax.plot(rel[:, i], rel[:, j], color=_SPEED_COLOURS[speed], lw=1.1, label=_speed_label(speed))
                ax.plot(rel[0, i], rel[0, j], "o", color=_SPEED_COLOURS[speed], ms=4)
            point = what.split()[0]
            ax.set_xlabel(f"{names[i]}_{point} − {names[i]}_Ω (m)")
            ax.set_ylabel(f"{names[j]}_{point} − {names[j]}_Ω (m)")
            ax.set_title(f"{tag}\n{what} on the {plane}", fontsize=10)
            ax.grid(True, alpha=0.3)
            if j == 1:
                ax.set_aspect("equal", adjustable="datalim")
            if col == 0:
                ax.legend(fontsize=8, loc="best")
    fig.suptitle(
        f"{variant.capitalize()} pendulum: trajectories of the attachment point P and the centre of mass C "
        f"relative to the boom tip Ω\n(static boom, 20 s, absolute wind toward +x as in the paper; "
        f"dots mark t = 0)",
        fontsize=12,
    )
    _save(fig, path, files)


def _plot_pendulum_forces(
    variant: str, runs: dict[RunSpec, SimulationResult], diffs: list[dict], path: Path, files: list
) -> None:
    fig = _figure(14, 5)
    axes = fig.subplots(1, 2)
    for ax, speed, tag in zip(axes, WIND_SPEEDS[1:], ("(a)", "(b)")):
        for area, style in (("fixed", "-"), ("variable", ":")):
            res = runs[_pendulum_spec(variant, speed, area)]
            ax.plot(
                res.t,
                np.linalg.norm(res.wind_force, axis=1),
                style,
                color=_SPEED_COLOURS[speed],
                lw=1.6,
                label=f"{area} area",
            )
        d = next(r for r in diffs if r["variant"] == variant and r["wind_speed_m_s"] == speed)
        ax.text(
            0.02,
            0.04,
            f"max ||F_fixed| − |F_variable|| = {d['ours_N']:.0f} N (paper states {d['paper_N']:.0f} N)",
            transform=ax.transAxes,
            fontsize=9,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.8"},
        )
        ax.set_title(f"{tag} {_speed_label(speed)}")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("wind force |F_w| (N)")
        top = max(
            float(np.max(np.linalg.norm(runs[_pendulum_spec(variant, speed, a)].wind_force, axis=1)))
            for a in ("fixed", "variable")
        )
        ax.set_ylim(0, 1.2 * top)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", ncol=2, fontsize=9)
    fig.suptitle(
        f"{variant.capitalize()} pendulum: magnitude of the wind force on the load "
        "(absolute wind toward +x; solid: fixed area, dotted: variable area)",
        fontsize=12,
    )
    _save(fig, path, files)


def _plot_controls(res: SimulationResult, crane: CraneParams, path: Path, files: list) -> None:
    commands = paper_cycle(PAPER_CYCLE_DURATION, crane.control_period)
    t_cmd = np.arange(commands.shape[0] + 1) * crane.control_period
    units = ("rad/s", "m/s", "rad/s", "m/s")
    symbols = ("dφ/dt", "dr/dt", "dθ/dt", "dρ/dt")
    fig = _figure(12, 9)
    axes = fig.subplots(4, 1, sharex=True)
    for k, ax in enumerate(axes):
        step = np.append(commands[:, k], commands[-1, k]) * crane.max_speeds[k]
        ax.step(t_cmd, step, where="post", color="0.6", ls="--", lw=1.0, label="command × max speed")
        ax.plot(res.t, res.joint_velocities[:, k], color=f"C{k}", lw=1.6, label="joint velocity")
        ax.set_ylabel(f"{symbols[k]} ({units[k]})")
        ax.set_title(f"{JOINT_NAMES[k]}", fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t (s)")
    fig.legend(
        handles=[
            Line2D(
                [],
                [],
                color="0.6",
                ls="--",
                lw=1.0,
                label="command × max speed (normalised action, held 0.1 s)",
            ),
            Line2D(
                [], [], color="0.2", lw=1.6, label="joint velocity (follows at most at max speed / 0.5 s)"
            ),
        ],
        loc="outside lower center",
        ncol=2,
        fontsize=9,
    )
    fig.suptitle(
        "Work cycle: control functions (joint velocities; 0.5 s start-up and braking ramps), paper Fig. 18\n"
        "slew φ and luff θ (from the vertical; negative = raising the boom), telescope r, winch ρ (positive = paying out)",
        fontsize=11,
    )
    _save(fig, path, files)


def _plot_cycle_trajectories(
    direction: str, runs: dict[RunSpec, SimulationResult], path: Path, files: list
) -> None:
    fig = _figure(19, 6.5)
    axes = fig.subplots(1, 3)
    planes = ((0, 1, "rotation plane x–y"), (0, 2, "lifting plane x–z"), (1, 2, "lifting plane y–z"))
    names = "xyz"
    for ax, (i, j, plane) in zip(axes, planes):
        for speed in WIND_SPEEDS:
            res = runs[_cycle_spec(speed, direction)]
            ax.plot(
                res.com[:, i], res.com[:, j], color=_SPEED_COLOURS[speed], lw=1.2, label=_speed_label(speed)
            )
        start = runs[_cycle_spec(0.0, direction)].com[0]
        ax.plot(start[i], start[j], "ko", ms=4, label="start (t = 0)")
        ax.set_xlabel(f"{names[i]}_C (m)")
        ax.set_ylabel(f"{names[j]}_C (m)")
        ax.set_title(f"C on the {plane}", fontsize=10)
        ax.grid(True, alpha=0.3)
        if j == 1:
            ax.set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=9)
    fig.suptitle(
        f"Work cycle (90 s): trajectory projections of the load's centre of mass C, wind toward +{direction}\n"
        "relative wind (drag on the air speed relative to the load, our default; the paper uses the absolute "
        "wind), variable effective area",
        fontsize=12,
    )
    _save(fig, path, files)


def _sample_at(res: SimulationResult, t: float) -> int | None:
    k = int(np.argmin(np.abs(res.t - t)))
    return k if abs(res.t[k] - t) < 1e-6 else None


def _draw_box(ax, verts: np.ndarray, colour: str) -> None:
    faces = [[verts[i] for i in face] for face in _BOX_FACES]
    ax.add_collection3d(
        Poly3DCollection(faces, facecolors=colour, edgecolors="k", linewidths=0.6, alpha=0.25)
    )


def _plot_orientation(
    direction: str, runs: dict[RunSpec, SimulationResult], load: LoadParams, path: Path, files: list
) -> None:
    cases = ((0.0, "tab:blue"), (20.0, "tab:red"))
    fig = _figure(14, 12)
    for n, t in enumerate(SNAPSHOT_TIMES):
        ax = fig.add_subplot(2, 2, n + 1, projection="3d")
        centres, lines = [], []
        for speed, colour in cases:
            res = runs[_cycle_spec(speed, direction)]
            k = _sample_at(res, t)
            if k is None:  # the run stopped before t
                continue
            c, p, tip, ang = res.com[k], res.attachment[k], res.tip[k], np.degrees(res.bryant[k])
            _draw_box(ax, box_vertices(c, res.bryant[k], load), colour)
            rope = (tip - p) / np.linalg.norm(tip - p)
            seg = np.array([p, p + 2.0 * rope])
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=colour, lw=2.0)
            ax.plot(*c, "o", color=colour, ms=4)
            centres.append(c)
            lines.append(
                f"{speed:g} m/s: C = ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m, "
                f"(Ψ, ϑ, Φ) = ({ang[0]:.2f}°, {ang[1]:.2f}°, {ang[2]:.1f}°)"
            )
        if not centres:
            continue
        mid = np.mean(centres, axis=0)
        half = max(2.4, 0.5 * float(np.max(np.ptp(np.array(centres), axis=0))) + 2.2)
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_box_aspect((1, 1, 1), zoom=1.1)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        if len(centres) == 2:
            lines.append(f"|ΔC| = {100 * np.linalg.norm(centres[1] - centres[0]):.1f} cm")
        ax.set_title(f"({'abcd'[n]}) t = {t:g} s\n" + "\n".join(lines), fontsize=9)
    handles: list[Patch | Line2D] = [
        Patch(facecolor=col, edgecolor="k", alpha=0.4, label=_speed_label(s)) for s, col in cases
    ]
    handles.append(Line2D([], [], color="0.3", lw=2, label="rope from P toward the tip (first 2 m)"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=10)
    fig.suptitle(
        f"Work cycle: load orientation (box a × b × c = {load.length:g} × {load.width:g} × {load.height:g} m "
        f"from its 8 vertices), wind toward +{direction}\nrelative wind (our default), variable area; "
        "Bryant angles (Ψ, ϑ, Φ)",
        fontsize=12,
    )
    _save(fig, path, files)


def _plot_variation(axis: str, runs: dict[RunSpec, SimulationResult], path: Path, files: list) -> None:
    i = _AXIS[axis]
    calm = runs[_cycle_spec(0.0, "none")]
    fig = _figure(15, 5.5)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, direction, tag in zip(axes, CYCLE_DIRECTIONS, ("(a)", "(b)")):
        for speed, style in ((10.0, "-"), (20.0, ":")):
            res = runs[_cycle_spec(speed, direction)]
            pv = percent_variation(res.com[:, i], calm.com[:, i])
            ax.plot(
                res.t[: len(pv)], pv, style, color=_SPEED_COLOURS[speed], lw=1.6, label=_speed_label(speed)
            )
        ax.axvline(80.0, color="0.5", lw=0.8, ls="--")
        ax.text(80.5, 0.02, "end of forcing", transform=ax.get_xaxis_transform(), fontsize=8, color="0.4")
        ax.set_title(f"{tag} wind toward +{direction}")
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(f"100·({axis}_w − {axis}_0) / max|{axis}_0 − {axis}_0(0)| (%)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=9)
    scale = float(np.max(np.abs(calm.com[:, i] - calm.com[0, i])))
    fig.suptitle(
        f"Work cycle: variation of the {axis} coordinate of C against the no-wind run (paper Figs 29–31), "
        "solid 10 m/s, dotted 20 m/s\n"
        f"range-normalised: deviation {axis}_w(t) − {axis}_0(t) in % of the no-wind excursion "
        f"max_t|{axis}_0(t) − {axis}_0(0)| = {scale:.2f} m\n(one definition for x, y and z: the paper's plain ratio "
        "to the coordinate diverges where it crosses 0); relative wind (our default), variable area",
        fontsize=11,
    )
    _save(fig, path, files)


# ----------------------------------------------------------------------------------------------------
# tables


def _fmt(value: object, digits: int = 6) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.{digits}g}"
    return str(value)


def _write_csv(rows: list[dict], path: Path, files: list) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=SUMMARY_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row[k]) for k in SUMMARY_COLUMNS})
    files.append(path)


def _write_markdown(
    rows: list[dict],
    diffs: list[dict],
    variations: list[dict],
    figures: list[Path],
    method: str,
    path: Path,
    files: list,
) -> None:
    load = LoadParams()
    md = [
        "# Reproduction of the paper's simulations",
        "",
        (
            "Generated by `python -m crane_env.paper`; every number below is computed from the runs except the "
            "paper's quoted values, which are labelled as such."
        ),
        "",
        f"- integrator: `{method}`, samples every {SAMPLE_DT[method]:g} s",
        (
            f"- load: {load.mass:g} kg box a × b × c = {load.length:g} × {load.width:g} × {load.height:g} m, "
            f"C_D = {load.drag_coefficient:g}, rope attached {load.attach_height:g} m above C"
        ),
        (
            "- pendulum variants (static boom, 20 s): absolute wind toward +x (the paper's setting); the fixed "
            "area is the one seen at the initial orientation; without wind there is no drag, so one run serves "
            "both area modes (area `n/a`)"
        ),
        (
            "- work cycle (90 s): relative wind (our default), variable area, wind toward +x or +y; the 0 m/s run "
            "(direction `none`) still feels the drag of the still air on the moving load"
        ),
        f"- residual sway: the largest sway angle in the last {RESIDUAL_WINDOW:g} s of the run",
        "",
        *_runs_table(rows),
        *_differences_table(diffs),
        *_variations_table(variations),
        "## Figures",
        "",
        *(f"- `{p.name}`" for p in figures),
        "",
    ]
    path.write_text("\n".join(md), encoding="utf-8")
    files.append(path)


def _runs_table(rows: list[dict]) -> list[str]:
    md = [
        "## Runs",
        "",
        (
            "| scenario | wind (m/s) | direction | wind model | area | max \\|F_w\\| (N) | max sway (deg) "
            "| residual sway (deg) | max A_eff (m²) | failure |"
        ),
        "| --- | ---: | --- | --- | --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        md.append(
            f"| {r['scenario']} | {r['wind_speed_m_s']:g} | {r['wind_direction']} | {r['wind_model']} "
            f"| {r['area_mode']} | {r['max_wind_force_N']:.1f} | {r['max_sway_deg']:.3f} "
            f"| {r['residual_sway_deg']:.3f} | {r['max_effective_area_m2']:.3f} | {r['failure']} |"
        )
    return [*md, ""]


def _differences_table(diffs: list[dict]) -> list[str]:
    md = [
        "## Paper's stated wind-force differences",
        "",
        (
            "Largest difference between the wind-force magnitudes with the fixed and with the variable effective "
            "area, max over t of ||F_fixed(t)| − |F_variable(t)|| (pendulum runs, absolute wind toward +x). "
            "The paper's values are quoted from its Section 4.1 (read off its Figs 7, 12 and 17); ours are "
            "computed from the runs above."
        ),
        "",
        "| variant | wind (m/s) | paper's stated (N) | ours (N) | ours / paper | at t (s) | fixed-area force (N) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for d in diffs:
        md.append(
            f"| {d['variant']} | {d['wind_speed_m_s']:g} | {d['paper_N']:.0f} | {d['ours_N']:.1f} "
            f"| {d['ours_over_paper']:.2f} | {d['time_of_max_s']:.2f} | {d['fixed_force_N']:.1f} |"
        )
    return [*md, ""]


def _variations_table(variations: list[dict]) -> list[str]:
    md = [
        "## Percentage variation of C in the work cycle",
        "",
        (
            "Largest |100·(c_w − c_0)/max_t|c_0 − c_0(0)||: the wind-induced deviation of each coordinate of C as "
            "a percentage of that coordinate's own excursion in the no-wind run (range-normalised; the paper's "
            "ratio to c_0 is undefined where c_0 crosses 0, so the values are not comparable one to one with its "
            "55 % and 29 %)."
        ),
        "",
        "| wind direction | wind (m/s) | coordinate | max \\|variation\\| (%) | max \\|deviation\\| (m) |",
        "| --- | ---: | --- | ---: | ---: |",
    ]
    for v in variations:
        md.append(
            f"| {v['direction']} | {v['wind_speed_m_s']:g} | {v['coordinate']} | {v['max_abs_percent']:.2f} "
            f"| {v['max_abs_deviation_m']:.3f} |"
        )
    return [*md, ""]


# ----------------------------------------------------------------------------------------------------
# driver


def run_all(out_dir: Path, method: str = "accurate", progress: bool = True) -> dict:
    """Simulate every scenario once, write the figures and the summary tables.

    Args:
        out_dir: output directory (created if missing).
        method: ``"accurate"`` (DOP853, samples every 0.05 s) or ``"rk4"`` (fixed-step RK4, 0.1 s).
        progress: show a tqdm progress bar over the runs.

    Returns:
        a dict with ``"rows"`` (one summary row per run, keys :data:`SUMMARY_COLUMNS`; forces in N, angles
        in deg, areas in m²), ``"force_differences"`` (per pendulum variant and wind speed: ``paper_N``,
        ``ours_N`` = max_t ||F_fixed| − |F_variable|| in N, ``ours_over_paper``, ``time_of_max_s``,
        ``fixed_force_N``), ``"percent_variation"`` (largest |%| per cycle direction, speed and coordinate),
        ``"files"`` (the written paths) and ``"runtime_s"`` (wall time, s).
    """
    if method not in SAMPLE_DT:
        raise ValueError(f"method: expected one of {tuple(SAMPLE_DT)}, got {method!r}")
    from tqdm.auto import tqdm

    start = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = _all_specs()
    runs: dict[RunSpec, SimulationResult] = {}
    bar = tqdm(specs, desc="paper runs", unit="run", disable=not progress)
    for spec in bar:
        bar.set_postfix_str(spec.label)
        runs[spec] = _simulate(spec, method)
    bar.close()

    rows = [_summary_row(spec, runs[spec]) for spec in specs]
    diffs = _force_differences(runs)
    variations = _variation_extremes(runs)

    load, crane = LoadParams(), CraneParams()
    files: list[Path] = []
    for variant in PAPER_PENDULUMS:
        _plot_pendulum_trajectories(variant, runs, out_dir / f"pendulum_{variant}_trajectories.png", files)
        _plot_pendulum_forces(variant, runs, diffs, out_dir / f"pendulum_{variant}_wind_force.png", files)
    _plot_controls(runs[_cycle_spec(0.0, "none")], crane, out_dir / "cycle_controls.png", files)
    for direction in CYCLE_DIRECTIONS:
        _plot_cycle_trajectories(direction, runs, out_dir / f"cycle_wind_{direction}_trajectories.png", files)
        _plot_orientation(direction, runs, load, out_dir / f"cycle_wind_{direction}_orientation.png", files)
    for axis in _AXIS:
        _plot_variation(axis, runs, out_dir / f"cycle_variation_{axis}.png", files)
    figures = list(files)
    _write_csv(rows, out_dir / "summary.csv", files)
    _write_markdown(rows, diffs, variations, figures, method, out_dir / "summary.md", files)
    return {
        "rows": rows,
        "force_differences": diffs,
        "percent_variation": variations,
        "files": files,
        "runtime_s": time.perf_counter() - start,
    }


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m crane_env.paper``."""
    parser = argparse.ArgumentParser(
        prog="python -m crane_env.paper",
        description="Reproduce the figures of the paper (Sections 4.1-4.2) and a summary table.",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("figures"), help="output directory (default: figures)"
    )
    parser.add_argument(
        "--method",
        choices=tuple(SAMPLE_DT),
        default="accurate",
        help="integrator: accurate (DOP853, default) or rk4 (fixed step)",
    )
    parser.add_argument("--no-progress", action="store_true", help="do not show the progress bar")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    result = run_all(args.out, method=args.method, progress=not args.no_progress)
    print(f"wrote {len(result['files'])} files to {args.out} in {result['runtime_s']:.1f} s")
    for d in result["force_differences"]:
        print(
            f"  {d['variant']:>10} {d['wind_speed_m_s']:>4g} m/s: max ||F_fixed| - |F_var|| = "
            f"{d['ours_N']:7.1f} N (paper states {d['paper_N']:.0f} N)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
