"""Validated, frozen parameter sets of the crane–load model (docs/model.md §6).

The dataclasses are what users see; :func:`pack_model` turns them into the flat ``float64`` array
that the numba core reads, so the compiled code never touches a Python object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .layout import Field, Layout

__all__ = [
    "JOINT_NAMES",
    "MODEL",
    "MODEL_SIZE",
    "M_ATTACH",
    "M_CD",
    "M_FIXED_AREA",
    "M_G",
    "M_H0",
    "M_LEN_A",
    "M_LEN_B",
    "M_LEN_C",
    "M_MASS",
    "M_R0",
    "M_RELATIVE",
    "M_RHO_AIR",
    "CraneParams",
    "LoadParams",
    "pack_model",
]

#: Joint order used everywhere: slew φ (rad), telescope r (m), luff θ (rad, from vertical), winch ρ (m).
JOINT_NAMES: tuple[str, str, str, str] = ("slew", "telescope", "luff", "winch")

#: The packed model array the numba core reads (:func:`pack_model`).
MODEL = Layout(
    "model",
    [
        Field("mass", 1, "kg", "load mass m"),
        Field("length", 1, "m", "box length a along body x"),
        Field("width", 1, "m", "box width b along body y"),
        Field("height", 1, "m", "box height c along body z"),
        Field("attach_height", 1, "m", "attachment offset h of P above C along body z"),
        Field("drag_coefficient", 1, "-", "drag coefficient C_D"),
        Field("air_density", 1, "kg/m³", "air density"),
        Field("gravity", 1, "m/s²", "gravitational acceleration"),
        Field("boom_foot_offset", 1, "m", "R0, boom foot behind the slewing axis"),
        Field("boom_foot_height", 1, "m", "H0, boom foot height"),
        Field(
            "relative_wind",
            1,
            "-",
            "1: drag on the wind relative to the load; 0: on the absolute wind (paper)",
        ),
        Field("fixed_area", 1, "m²", "< 0: variable effective area; >= 0: this fixed area"),
    ],
)
M_MASS = MODEL.offset("mass")
M_LEN_A = MODEL.offset("length")
M_LEN_B = MODEL.offset("width")
M_LEN_C = MODEL.offset("height")
M_ATTACH = MODEL.offset("attach_height")
M_CD = MODEL.offset("drag_coefficient")
M_RHO_AIR = MODEL.offset("air_density")
M_G = MODEL.offset("gravity")
M_R0 = MODEL.offset("boom_foot_offset")
M_H0 = MODEL.offset("boom_foot_height")
M_RELATIVE = MODEL.offset("relative_wind")
M_FIXED_AREA = MODEL.offset("fixed_area")
MODEL_SIZE = MODEL.size


def _require(condition: bool, name: str, message: str) -> None:
    if not condition:
        raise ValueError(f"{name}: {message}")


def _finite(obj: object) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        values = value if isinstance(value, tuple) else (value,)
        for v in values:
            if not isinstance(v, (int, float, np.integer, np.floating)) or isinstance(v, bool):
                raise ValueError(f"{f.name}: expected a real number, got {v!r}")
            if f.name != "slew_limits" and not math.isfinite(float(v)):
                raise ValueError(f"{f.name}: must be finite, got {v!r}")


@dataclass(frozen=True)
class LoadParams:
    """The rigid box load (docs/model.md §1, §6).

    Args:
        mass: load mass m (kg), > 0.
        length: box edge a along body x (m), > 0.
        width: box edge b along body y (m), > 0.
        height: box edge c along body z (m), > 0.
        drag_coefficient: C_D (-), >= 0.
        attach_height: h, offset of the rope attachment P above the centre of mass C along body z (m),
            0 <= h <= height/2 (0: point-mass rope plus a freely rotating body).
    """

    mass: float = 7000.0
    length: float = 3.5
    width: float = 1.5
    height: float = 2.0
    drag_coefficient: float = 1.05
    attach_height: float = 1.0

    def __post_init__(self) -> None:
        _finite(self)
        for name in ("mass", "length", "width", "height"):
            _require(getattr(self, name) > 0, name, f"must be > 0, got {getattr(self, name)!r}")
        _require(self.drag_coefficient >= 0, "drag_coefficient", "must be >= 0")
        _require(
            0 <= self.attach_height <= self.height / 2,
            "attach_height",
            f"must lie in [0, height/2] = [0, {self.height / 2}], got {self.attach_height!r}",
        )

    @property
    def inertia(self) -> np.ndarray:
        """Principal moments of inertia about C in the body frame, ``(Jxx, Jyy, Jzz)`` (kg·m²)."""
        a, b, c = self.length, self.width, self.height
        return self.mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


@dataclass(frozen=True)
class CraneParams:
    """Boom geometry, start pose, joint limits and drives (docs/model.md §1, §5, §6).

    Joints are ordered (slew φ, telescope r, luff θ, winch ρ); angles in rad, lengths in m.

    Args:
        boom_foot_offset: R0, boom foot behind the slewing axis (m), >= 0.
        boom_foot_height: H0, boom foot height above ground (m), >= 0.
        start_pose: (φ, r, θ, ρ) at t = 0; θ is measured from the vertical.
        slew_limits: (low, high) bounds of φ (rad); unlimited by default (±inf).
        telescope_limits: (low, high) bounds of r (m).
        luff_limits: (low, high) bounds of θ (rad).
        winch_limits: (low, high) bounds of ρ (m).
        max_speeds: top speeds (rad/s, m/s, rad/s, m/s), > 0.
        ramp_time: time to reach top speed from rest at the acceleration limit (s), > 0.
        control_period: duration of one velocity command (s), > 0.
        air_density: ρ_air (kg/m³), >= 0.
        gravity: g (m/s², acting along −z), > 0.
    """

    boom_foot_offset: float = 1.0
    boom_foot_height: float = 2.5
    start_pose: tuple[float, float, float, float] = (0.0, 10.0, math.radians(60.0), 5.0)
    slew_limits: tuple[float, float] = (-math.inf, math.inf)
    telescope_limits: tuple[float, float] = (8.0, 20.0)
    luff_limits: tuple[float, float] = (math.radians(10.0), math.radians(80.0))
    winch_limits: tuple[float, float] = (1.0, 25.0)
    max_speeds: tuple[float, float, float, float] = (0.18, 0.18, 0.036, 0.27)
    ramp_time: float = 0.5
    control_period: float = 0.1
    air_density: float = 1.225
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for name, size in (
            ("start_pose", 4),
            ("slew_limits", 2),
            ("telescope_limits", 2),
            ("luff_limits", 2),
            ("winch_limits", 2),
            ("max_speeds", 4),
        ):
            value = getattr(self, name)
            _require(
                isinstance(value, (tuple, list, np.ndarray)) and len(value) == size,
                name,
                f"expected {size} numbers, got {value!r}",
            )
            object.__setattr__(self, name, tuple(float(v) for v in value))
        _finite(self)
        _require(self.boom_foot_offset >= 0, "boom_foot_offset", "must be >= 0")
        _require(self.boom_foot_height >= 0, "boom_foot_height", "must be >= 0")
        for name in ("ramp_time", "control_period", "gravity"):
            _require(getattr(self, name) > 0, name, f"must be > 0, got {getattr(self, name)!r}")
        _require(self.air_density >= 0, "air_density", "must be >= 0")
        for i, v in enumerate(self.max_speeds):
            _require(v > 0, "max_speeds", f"{JOINT_NAMES[i]} speed must be > 0, got {v!r}")
        lo, hi = self.slew_limits
        _require(lo < hi, "slew_limits", f"low must be < high, got {self.slew_limits}")
        for name, phys_lo, phys_hi in (
            ("telescope_limits", 0.0, math.inf),
            ("luff_limits", 0.0, math.pi / 2),
            ("winch_limits", 0.0, math.inf),
        ):
            lo, hi = getattr(self, name)
            _require(lo < hi, name, f"low must be < high, got {(lo, hi)}")
            _require(
                lo > phys_lo and hi <= phys_hi,
                name,
                f"must lie within ({phys_lo}, {phys_hi}], got {(lo, hi)}",
            )
        for i, (name, (lo, hi)) in enumerate(zip(JOINT_NAMES, self.limits)):
            x = self.start_pose[i]
            _require(lo <= x <= hi, "start_pose", f"{name} = {x!r} lies outside its limits {(lo, hi)}")

    @property
    def limits(self) -> np.ndarray:
        """Joint bounds as a (4, 2) array of (low, high)."""
        return np.array([self.slew_limits, self.telescope_limits, self.luff_limits, self.winch_limits])

    @property
    def max_accelerations(self) -> np.ndarray:
        """Acceleration limits, max speed / ramp time (rad/s², m/s²)."""
        return np.asarray(self.max_speeds) / self.ramp_time


def pack_model(
    load: LoadParams,
    crane: CraneParams,
    *,
    relative_wind: bool = True,
    fixed_area: float | None = None,
) -> np.ndarray:
    """Flatten the parameters into the ``float64`` array the numba core reads (layout ``M_*``).

    Args:
        load, crane: the parameter sets.
        relative_wind: drag on the wind relative to the load's centre of mass (True) or on the
            absolute wind (False, the paper's form).
        fixed_area: None for the variable effective area, else the constant area to use (m²).
    """
    if fixed_area is not None and not (math.isfinite(fixed_area) and fixed_area >= 0):
        raise ValueError(f"fixed_area: must be a finite area >= 0, got {fixed_area!r}")
    model = np.empty(MODEL_SIZE)
    model[M_MASS] = load.mass
    model[M_LEN_A] = load.length
    model[M_LEN_B] = load.width
    model[M_LEN_C] = load.height
    model[M_ATTACH] = load.attach_height
    model[M_CD] = load.drag_coefficient
    model[M_RHO_AIR] = crane.air_density
    model[M_G] = crane.gravity
    model[M_R0] = crane.boom_foot_offset
    model[M_H0] = crane.boom_foot_height
    model[M_RELATIVE] = 1.0 if relative_wind else 0.0
    model[M_FIXED_AREA] = -1.0 if fixed_area is None else float(fixed_area)
    return model
