"""Pygame renderer of the crane scene, in the style of Gymnasium's classic_control environments.

:class:`CraneRenderer` draws one :class:`RenderFrame` (a snapshot of the crane, the load, the target
and the wind) onto a plain :class:`pygame.Surface` through a fixed perspective camera:

- ``render_mode="rgb_array"``: :meth:`CraneRenderer.render` returns the picture as a ``uint8`` array
  of shape ``(height, width, 3)``; no window is opened, only :mod:`pygame.font` is initialised, so
  it works headless.
- ``render_mode="human"``: the picture is shown in a window (opened lazily on the first frame with
  :func:`pygame.display.set_mode`), the clock is ticked at ``fps`` and ``render`` returns ``None``.

The camera is set once per renderer (never re-framed per frame): it looks at the scene from an
elevated oblique angle and is auto-framed on the working envelope of the crane it is given
(:class:`~crane_env.physics.params.CraneParams`, see :func:`working_envelope`): the boom tip
anywhere within the longest boom of its foot, a load hanging from it on the longest rope down to the
ground, all the way round the slewing axis. For the default crane that is about 23 m around the
axis and 0–23 m high. The camera distance scales with the envelope, so a larger crane is seen from
proportionally further away in the same perspective, and an episode plays in a steady view.

Geometry (world frame, z up, metres): the carrier (truck) is fixed along +x around the slewing axis
at the origin; the superstructure turns with the slew angle φ and carries the boom foot
``(−R0·cos φ, −R0·sin φ, H0)``; the telescopic boom runs from the foot to the tip Ω (the base
section as long as the crane's shortest boom, :data:`BASE_SECTION_LENGTH` m by default, the extended
part thinner); the rope runs from Ω to the attachment point P on the load; the load is drawn in its true orientation from its 8 vertices
``C + R·(±a/2, ±b/2, ±c/2)``. Filled faces of every solid are back-face culled and painted back to
front (painter's algorithm) with flat Lambert shading and dark edges.

Run ``python -m crane_env.rendering [out.png]`` to save a demonstration frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .physics.params import CraneParams

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pygame

__all__ = [
    "BASE_SECTION_LENGTH",
    "LOAD_COLOR",
    "CraneRenderer",
    "RenderFrame",
    "WorkingEnvelope",
    "demo_frame",
    "working_envelope",
]

#: Length of the default crane's fixed base section (m), its shortest boom; the rest of the boom is the
#: thinner extension. A renderer draws the base section as long as its crane's shortest boom.
BASE_SECTION_LENGTH = 8.0

#: Boom head beyond the tip (m), and room around the hanging load for the box and a little sway (m),
#: both added to the working envelope the camera is framed on.
_HEAD_ALLOWANCE = 0.5
_LOAD_ALLOWANCE = 2.0
#: Radius (m) around the slewing axis always in view: the carrier (truck) is drawn at a fixed size.
_CARRIER_RADIUS = 6.0
#: The default crane's envelope size (m) and the camera distance (m) tuned for it; the distance and
#: the ground grid scale with the envelope from there.
_TUNED_SIZE = 23.0
_TUNED_DISTANCE = 95.0
#: Coordinates (m) and speeds (m/s) at or beyond this size are not drawn: a state that has diverged
#: (or gone NaN) has no picture, and projecting it would overflow pygame's pixel coordinates.
_MAX_DRAWN = 1e4

# --------------------------------------------------------------------------------------------------
# palette (RGB)
SKY_TOP = (128, 172, 222)
SKY_HORIZON = (221, 233, 245)
GROUND_FAR = (212, 214, 200)
GROUND_NEAR = (176, 184, 160)
GRID_MINOR = (166, 174, 152)
GRID_MAJOR = (136, 145, 124)
CARRIER_COLOR = (84, 90, 102)
CARRIER_DECK_COLOR = (118, 124, 134)
TRUCK_CAB_COLOR = (196, 44, 40)
WHEEL_COLOR = (36, 36, 40)
OUTRIGGER_COLOR = (226, 170, 22)
PAD_COLOR = (70, 70, 74)
SUPERSTRUCTURE_COLOR = (240, 180, 28)
COUNTERWEIGHT_COLOR = (72, 74, 80)
OPERATOR_CAB_COLOR = (232, 234, 236)
BOOM_BASE_COLOR = (244, 178, 20)
BOOM_EXTENSION_COLOR = (252, 216, 96)
BOOM_HEAD_COLOR = (60, 60, 66)
CYLINDER_COLOR = (176, 178, 184)
ROPE_COLOR = (28, 28, 30)
HOOK_COLOR = (52, 52, 58)
#: Base colour of the load's long sides (its ends are a darker shade); faces are shaded from it.
LOAD_COLOR = (36, 112, 196)
LOAD_END_COLOR = (24, 82, 150)
TARGET_COLOR = (16, 168, 76)
TARGET_LINE_COLOR = (24, 150, 70)
WIND_COLOR = (30, 76, 200)
TEXT_COLOR = (24, 26, 32)
SUBTEXT_COLOR = (70, 74, 84)
FAILURE_COLOR = (214, 22, 22)

#: Direction towards the light (unit vector, world frame) for flat Lambert shading.
_LIGHT = np.array([0.25, -0.5, 1.0]) / np.linalg.norm([0.25, -0.5, 1.0])
_AMBIENT = 0.45

# corner n of a box has signs (bit2, bit1, bit0) -> (x, y, z), 0 -> -1, 1 -> +1
_CORNER_SIGNS = np.array([[(n >> 2) & 1, (n >> 1) & 1, n & 1] for n in range(8)], dtype=np.float64) * 2 - 1


def _box_faces() -> np.ndarray:
    """Corner indices (6, 4) of the faces of a box; face ``2k + (s > 0)`` has body axis k at sign s.

    The 4 corners of a face go round it as ``(−,−), (+,−), (+,+), (−,+)`` over its two other axes
    (in increasing order), so for the side faces of a prism along axis 0 the polygon edges 0 and 2
    are its long edges.
    """
    faces = []
    for k in range(3):
        i, j = [a for a in range(3) if a != k]
        for s in (-1, 1):
            quad = []
            for si, sj in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                want = {k: s, i: si, j: sj}
                matches = (n for n in range(8) if all(_CORNER_SIGNS[n, a] == want[a] for a in range(3)))
                quad.append(next(matches))
            faces.append(quad)
    return np.array(faces, dtype=np.intp)


_FACES = _box_faces()
_FACE_AXIS = np.repeat(np.arange(3), 2)  # body axis of the normal of each face
_FACE_SIGN = np.tile([-1.0, 1.0], 3)  # sign of that normal


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else v * 0.0


def _rot_z(angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) about world z by ``angle`` (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _frame_along(u: np.ndarray, side_hint: np.ndarray) -> np.ndarray:
    """Orthonormal frame (columns u, v, w) with u along ``u``, v horizontal-ish (perpendicular to u)."""
    u = _unit(u)
    v = np.array([-u[1], u[0], 0.0])  # z × u
    if abs(v[0]) + abs(v[1]) < 1e-6:
        v = side_hint - np.dot(side_hint, u) * u
    v = _unit(v)
    w = np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
    return np.column_stack([u, v, w])


def _drawable(*values: Any) -> bool:
    """Whether every value (a number or an array) is finite and smaller than :data:`_MAX_DRAWN`."""
    for v in values:
        a = np.asarray(v, dtype=np.float64)
        if not (np.all(np.isfinite(a)) and np.all(np.abs(a) < _MAX_DRAWN)):
            return False
    return True


def _lerp_color(a: tuple[int, int, int], b: tuple[int, int, int], t: float) -> tuple[int, int, int]:
    t = min(max(t, 0.0), 1.0)
    return (round(a[0] + (b[0] - a[0]) * t), round(a[1] + (b[1] - a[1]) * t), round(a[2] + (b[2] - a[2]) * t))


def _nice_step(x: float) -> float:
    """The smallest of 1, 2, 5 times a power of ten that is at least ``x`` (> 0)."""
    p = 10.0 ** math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * p >= x * (1 - 1e-12):
            return m * p
    return 10.0 * p  # pragma: no cover - unreachable


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (monotone chain) of 2-D points (N, 2), counter-clockwise, as an (M, 2) array."""
    pts = sorted(map(tuple, points))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RenderFrame:
    """One snapshot of the scene to draw (world frame, z up, origin on the slewing axis at ground level).

    Arrays are converted to float64 numpy arrays on construction. Equality is identity (the fields
    hold arrays). Values may be NaN or infinite (a failed episode's state): :class:`CraneRenderer`
    then leaves out the parts that depend on them and the readouts say ``nan``.

    Attributes:
        slew: slew angle φ (rad), the superstructure's heading from +x towards +y.
        boom_foot: boom foot position (3,) (m), ``(−R0·cos φ, −R0·sin φ, H0)``.
        tip: boom tip Ω (3,) (m).
        boom_length: telescopic boom length r (m); the first ``CraneRenderer.base_section`` m (the
            crane's shortest boom) are drawn as the base section, the rest as the thinner extension.
        attachment: rope attachment point P on the load (3,) (m).
        com: load centre C (3,) (m).
        rotation: body-to-world rotation matrix (3, 3) of the load box.
        box_size: box edges (a, b, c) along body x, y, z (m).
        target: where the load's C should go (3,) (m).
        wind: wind velocity at the load (3,) (m/s, world frame); the arrow shows its horizontal part.
        sway_deg: rope sway angle from the vertical (deg).
        time: simulation time (s).
        failure: failure name shown in red, or None.
    """

    slew: float
    boom_foot: np.ndarray
    tip: np.ndarray
    boom_length: float
    attachment: np.ndarray
    com: np.ndarray
    rotation: np.ndarray
    box_size: tuple[float, float, float]
    target: np.ndarray
    wind: np.ndarray
    sway_deg: float
    time: float
    failure: str | None = None

    def __post_init__(self) -> None:
        for name, shape in (
            ("boom_foot", (3,)),
            ("tip", (3,)),
            ("attachment", (3,)),
            ("com", (3,)),
            ("rotation", (3, 3)),
            ("target", (3,)),
            ("wind", (3,)),
        ):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != shape:
                raise ValueError(f"RenderFrame.{name}: expected shape {shape}, got {value.shape}")
            object.__setattr__(self, name, value)
        size = tuple(float(x) for x in self.box_size)
        if len(size) != 3:
            raise ValueError(f"RenderFrame.box_size: expected 3 edges (a, b, c), got {self.box_size!r}")
        object.__setattr__(self, "box_size", size)
        for name in ("slew", "boom_length", "sway_deg", "time"):
            object.__setattr__(self, name, float(getattr(self, name)))


# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WorkingEnvelope:
    """The space a crane's boom and load can take, bounded as a solid of revolution about the slewing axis.

    The camera of :class:`CraneRenderer` is framed on it (:meth:`points`). Build it from a crane's
    parameters with :func:`working_envelope`.

    Attributes:
        foot_offset: R0, boom foot behind the slewing axis (m).
        foot_height: H0, boom foot height (m); the boom never points below the horizontal, so every tip
            is at least this high.
        reach: longest boom plus the boom head (m): every tip lies within this distance of the foot.
        hang: longest rope plus room for the box (m): how far below its tip the load can be.
        radius: largest horizontal distance from the slewing axis kept in view (m).
        height: height kept in view (m).
        tip_radius: ``R0 + r_max``, no boom tip is further from the slewing axis (m); drawn as a ring
            on the ground.
    """

    foot_offset: float
    foot_height: float
    reach: float
    hang: float
    radius: float
    height: float
    tip_radius: float

    @property
    def size(self) -> float:
        """The larger of :attr:`radius` and :attr:`height` (m): the scale of the scene."""
        return max(self.radius, self.height)

    def radius_at(self, z: float) -> float:
        """Horizontal radius (m) around the slewing axis that a tip or a load can reach at height ``z`` (m).

        A load at height z hangs from a tip between ``max(z, H0)`` and ``z + hang`` high; the tips
        lie within :attr:`reach` of the foot, which is counted on the far side of the axis (a bound
        for every slew angle). Never less than the carrier's radius, never more than :attr:`radius`.
        """
        r = _CARRIER_RADIUS
        if z + self.hang >= self.foot_height:  # some tip is high enough above z for its load to be here
            dz = max(z, self.foot_height) - self.foot_height
            tip = self.foot_offset + math.sqrt(max(0.0, self.reach**2 - dz**2))
            r = max(r, min(self.radius, tip + _LOAD_ALLOWANCE))
        return r

    def points(self, levels: int = 12, azimuths: int = 48) -> np.ndarray:
        """Points (levels · azimuths, 3) (m) on circles of :meth:`radius_at` at heights 0…:attr:`height`."""
        out = []
        for z in np.linspace(0.0, self.height, levels):
            rho = self.radius_at(float(z))
            for a in np.linspace(0.0, 2 * math.pi, azimuths, endpoint=False):
                out.append((rho * math.cos(a), rho * math.sin(a), z))
        return np.array(out)


def working_envelope(
    crane: CraneParams | None = None,
    *,
    radius: float | None = None,
    height: float | None = None,
) -> WorkingEnvelope:
    """The :class:`WorkingEnvelope` of a crane, from its boom foot, telescope, luff and winch limits.

    Args:
        crane: the crane's parameters (default: ``CraneParams()``).
        radius: override of the horizontal radius kept in view (m); default ``R0 + r_max`` (no tip is
            further from the axis, whatever the luff) plus room for the load.
        height: override of the height kept in view (m); default ``H0 + r_max`` plus the boom head.

    The default crane (R0 = 1 m, H0 = 2.5 m, r ≤ 20 m, ρ ≤ 25 m) gives a 23 m radius and height.
    """
    if crane is None:
        crane = CraneParams()
    r0, h0 = crane.boom_foot_offset, crane.boom_foot_height
    r_max = crane.telescope_limits[1]
    env = WorkingEnvelope(
        foot_offset=r0,
        foot_height=h0,
        reach=r_max + _HEAD_ALLOWANCE,
        hang=crane.winch_limits[1] + _LOAD_ALLOWANCE,
        radius=r0 + r_max + _LOAD_ALLOWANCE if radius is None else float(radius),
        height=h0 + r_max + _HEAD_ALLOWANCE if height is None else float(height),
        tip_radius=r0 + r_max,
    )
    for name in ("radius", "height"):
        value = getattr(env, name)
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"scene_{name}: must be a positive finite length (m), got {value!r}")
    return env


# --------------------------------------------------------------------------------------------------
class _Camera:
    """Fixed pinhole camera: world points (m) -> screen pixels, auto-framed on an envelope of points.

    Args:
        width, height: screen size (px).
        azimuth: direction of the camera from the scene centre, from +x towards +y (rad).
        elevation: angle of the line of sight below the horizontal (rad).
        distance: camera distance from the scene centre (m); larger is a flatter perspective.
        look_at: scene centre (3,) (m).
        envelope: points (N, 3) (m) that must be in view.
        margins: (left, top, right, bottom) free margins (px).
    """

    def __init__(
        self,
        width: int,
        height: int,
        azimuth: float,
        elevation: float,
        distance: float,
        look_at: np.ndarray,
        envelope: np.ndarray,
        margins: tuple[float, float, float, float],
    ) -> None:
        ce, se = math.cos(elevation), math.sin(elevation)
        toward_camera = np.array([ce * math.cos(azimuth), ce * math.sin(azimuth), se])
        self.eye = np.asarray(look_at, dtype=np.float64) + distance * toward_camera
        self.forward = -toward_camera
        self.right = _unit(np.cross(self.forward, np.array([0.0, 0.0, 1.0])))
        self.up = np.cross(self.right, self.forward)
        self._basis = np.stack([self.right, self.up, self.forward])  # rows
        # fit the normalised image of the envelope into the screen minus the margins
        cam = (np.asarray(envelope, dtype=np.float64) - self.eye) @ self._basis.T
        xi, yi = cam[:, 0] / cam[:, 2], cam[:, 1] / cam[:, 2]
        left, top, right, bottom = margins
        avail_w, avail_h = width - left - right, height - top - bottom
        span_x, span_y = float(xi.max() - xi.min()), float(yi.max() - yi.min())
        self.scale = min(avail_w / span_x, avail_h / span_y)  # px per unit of normalised image
        self.cx = left + avail_w / 2 - self.scale * (xi.max() + xi.min()) / 2
        self.cy = top + avail_h / 2 + self.scale * (yi.max() + yi.min()) / 2
        h = np.array([self.forward[0], self.forward[1], 0.0])
        h = _unit(h)
        # screen row of the horizon (ground points at infinity straight ahead)
        self.horizon_y = self.cy - self.scale * float(h @ self.up) / max(float(h @ self.forward), 1e-9)

    def ground_point(self, sx: float, sy: float) -> np.ndarray | None:
        """World point (3,) (m) on the ground z = 0 seen at screen pixel (sx, sy), None above the horizon."""
        xi, yi = (sx - self.cx) / self.scale, -(sy - self.cy) / self.scale
        ray = self.right * xi + self.up * yi + self.forward
        if ray[2] >= -1e-9:
            return None
        return self.eye + ray * (-self.eye[2] / ray[2])

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Screen coordinates (N, 2) (px, x right, y down) and camera depths (N,) (m) of points (N, 3) (m)."""
        cam = (np.asarray(points, dtype=np.float64).reshape(-1, 3) - self.eye) @ self._basis.T
        depth = cam[:, 2]
        z = np.maximum(depth, 1e-6)
        xy = np.empty((cam.shape[0], 2))
        xy[:, 0] = self.cx + self.scale * cam[:, 0] / z
        xy[:, 1] = self.cy - self.scale * cam[:, 1] / z
        return xy, depth


# a solid box: centre (3,), rotation (3, 3) body->world, half sizes (3,), colours (6, 3) per face,
# faces drawn (6,) bool, edge stroke mode ("all" or "long": only the edges along body x)
_Box = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]


def _box(
    center: np.ndarray | tuple[float, float, float],
    rotation: np.ndarray,
    half: np.ndarray | tuple[float, float, float],
    color: Any,
    faces: np.ndarray | None = None,
    stroke: str = "all",
) -> _Box:
    colors = np.asarray(color, dtype=np.float64)
    if colors.ndim == 1:
        colors = np.tile(colors, (6, 1))
    drawn = np.ones(6, dtype=bool) if faces is None else np.asarray(faces, dtype=bool)
    center_a, half_a = np.asarray(center, dtype=np.float64), np.asarray(half, dtype=np.float64)
    return (center_a, rotation, half_a, colors, drawn, stroke)


def _aabb(lo: tuple[float, float, float], hi: tuple[float, float, float], color: Any) -> _Box:
    """Axis-aligned world box between corners ``lo`` and ``hi`` (m)."""
    lo_a, hi_a = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return _box((lo_a + hi_a) / 2, np.eye(3), (hi_a - lo_a) / 2, color)


def _prism(
    start: np.ndarray,
    end: np.ndarray,
    half_v: float,
    half_w: float,
    color: Any,
    side_hint: np.ndarray,
    max_segment: float = 2.0,
    cap_start: bool = True,
    cap_end: bool = True,
) -> list[_Box]:
    """A long box from ``start`` to ``end`` (m), cut into segments of at most ``max_segment`` m.

    Cutting keeps the painter's algorithm right around long members; only the long edges are
    stroked so the cuts do not show.
    """
    axis = end - start
    length = float(np.linalg.norm(axis))
    if length < 1e-6:
        return []
    rot = _frame_along(axis, side_hint)
    n = max(1, math.ceil(length / max_segment))
    boxes = []
    for k in range(n):
        s0, s1 = length * k / n, length * (k + 1) / n
        faces = np.ones(6, dtype=bool)
        faces[0] = cap_start and k == 0
        faces[1] = cap_end and k == n - 1
        center = start + rot[:, 0] * (s0 + s1) / 2
        boxes.append(_box(center, rot, ((s1 - s0) / 2, half_v, half_w), color, faces, "long"))
    return boxes


# --------------------------------------------------------------------------------------------------
class CraneRenderer:
    """Draws :class:`RenderFrame` snapshots of the crane scene with pygame.

    Args:
        width, height: picture size (px).
        render_mode: ``"rgb_array"`` (return ``uint8`` arrays, no window) or ``"human"`` (show a window).
        fps: frame rate the ``"human"`` mode is paced at (frames/s).
        crane: the crane whose working envelope the camera is framed on (:func:`working_envelope`),
            and whose shortest boom is drawn as the base section; default ``CraneParams()``.
        azimuth_deg: camera direction seen from the scene, from +x towards +y (deg).
        elevation_deg: camera elevation above the horizontal (deg).
        camera_distance: camera distance from the scene centre (m); default proportional to the
            envelope's size (95 m for the default crane's 23 m).
        scene_radius: horizontal radius around the slewing axis that is kept in view (m); default
            from the crane (23 m for the default crane).
        scene_height: height that is kept in view (m); default from the crane (23 m for the default).
    """

    metadata: ClassVar[dict[str, list[str]]] = {"render_modes": ["human", "rgb_array"]}

    def __init__(
        self,
        width: int = 600,
        height: int = 400,
        render_mode: str = "rgb_array",
        fps: int = 10,
        *,
        crane: CraneParams | None = None,
        azimuth_deg: float = -52.0,
        elevation_deg: float = 20.0,
        camera_distance: float | None = None,
        scene_radius: float | None = None,
        scene_height: float | None = None,
    ) -> None:
        if render_mode not in self.metadata["render_modes"]:
            modes = self.metadata["render_modes"]
            raise ValueError(f"render_mode must be one of {modes}, got {render_mode!r}")
        if width < 32 or height < 32:
            raise ValueError(f"picture too small: {width}x{height} px")
        try:
            import pygame
        except ImportError as exc:  # pragma: no cover - depends on the installation
            from gymnasium.error import DependencyNotInstalled

            raise DependencyNotInstalled(
                'pygame is not installed, run `pip install "crane-wind[render]"` (pygame-ce)'
            ) from exc

        self.width, self.height = int(width), int(height)
        self.render_mode = render_mode
        self.fps = int(fps)
        pygame.font.init()
        ui = self.height / 400.0
        self._font = pygame.font.Font(None, max(12, round(24 * ui)))
        self._font_small = pygame.font.Font(None, max(10, round(19 * ui)))
        self._font_fail = pygame.font.Font(None, max(12, round(28 * ui)))
        self._font_fail.set_bold(True)

        # camera: fixed for the renderer's life, framed on the crane's working envelope
        self._frame_camera(
            crane or CraneParams(), azimuth_deg, elevation_deg, camera_distance, scene_radius, scene_height
        )
        self._ground_jacobian = self._ground_plane_jacobian()

        self.surface = pygame.Surface((self.width, self.height))
        self._background = self._make_background()
        self._carrier = self._carrier_boxes()
        hud_w, hud_h = round(0.33 * self.width), round(0.205 * self.height)
        self._hud_panel = self._panel(hud_w, hud_h)
        #: Screen rectangle (x, y, w, h) (px) of the text readouts in the top-left corner.
        self.hud_rect = (round(0.015 * self.width), round(0.02 * self.height), hud_w, hud_h)
        inset = round(min(0.3 * self.height, 0.26 * self.width))
        #: Screen rectangle (x, y, w, h) (px) of the wind inset in the top-right corner.
        self.wind_inset_rect = (
            self.width - inset - round(0.015 * self.width),
            round(0.02 * self.height),
            inset,
            inset,
        )
        self._wind_panel = self._panel(inset, inset)
        self.window: pygame.Surface | None = None
        self.clock: pygame.time.Clock | None = None

    def _frame_camera(
        self,
        crane: CraneParams,
        azimuth_deg: float,
        elevation_deg: float,
        camera_distance: float | None,
        scene_radius: float | None,
        scene_height: float | None,
    ) -> None:
        """The fixed camera, framed on ``crane``'s working envelope (angles in degrees, lengths in m)."""
        #: The envelope the camera is framed on (:func:`working_envelope`).
        self.envelope = working_envelope(crane, radius=scene_radius, height=scene_height)
        #: Length of the boom's base section as drawn (m): the crane's shortest boom.
        self.base_section = float(crane.telescope_limits[0])
        self._scale = self.envelope.size / _TUNED_SIZE
        if camera_distance is None:
            camera_distance = _TUNED_DISTANCE * self._scale
        if not (math.isfinite(camera_distance) and camera_distance > 0):
            raise ValueError(
                f"camera_distance: must be a positive finite length (m), got {camera_distance!r}"
            )
        top_margin = 0.04 * self.height
        self._camera = _Camera(
            self.width,
            self.height,
            math.radians(azimuth_deg),
            math.radians(elevation_deg),
            camera_distance,
            np.array([0.0, 0.0, 0.35 * self.envelope.height]),
            self.envelope.points(),
            (0.03 * self.width, top_margin, 0.03 * self.width, 0.03 * self.height),
        )

    # ---------------------------------------------------------------------------------------------
    # public API
    def project(self, points: np.ndarray) -> np.ndarray:
        """Screen pixel coordinates (N, 2) (x right, y down) of world points (N, 3) or (3,) (m)."""
        return self._camera.project(points)[0]

    def render(self, frame: RenderFrame) -> np.ndarray | None:
        """Draw ``frame``.

        Returns:
            In ``"rgb_array"`` mode the picture as a ``uint8`` array (height, width, 3); in ``"human"``
            mode ``None`` (the picture goes to the window, paced at ``fps``).
        """
        import pygame

        self._draw(frame)
        if self.render_mode == "human":
            if self.window is None:
                pygame.display.init()
                pygame.display.set_caption("crane-wind")
                self.window = pygame.display.set_mode((self.width, self.height))
            if self.clock is None:
                self.clock = pygame.time.Clock()
            self.window.blit(self.surface, (0, 0))
            pygame.event.pump()
            self.clock.tick(self.fps)
            pygame.display.flip()
            return None
        view = pygame.surfarray.pixels3d(self.surface)
        try:
            return np.ascontiguousarray(view.transpose(1, 0, 2), dtype=np.uint8)
        finally:
            del view  # unlock the surface

    def close(self) -> None:
        """Close the window (``"human"`` mode); safe to call more than once."""
        if self.window is not None:
            import pygame

            pygame.display.quit()
            self.window = None
        self.clock = None

    # ---------------------------------------------------------------------------------------------
    # static parts
    def _ground_plane_jacobian(self) -> np.ndarray:
        """2x2 map of a horizontal world direction (per m) to its screen direction at the origin (px)."""
        p = self._camera.project(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))[0]
        return np.column_stack([p[1] - p[0], p[2] - p[0]])

    def _panel(self, w: int, h: int) -> pygame.Surface:
        import pygame

        panel = pygame.Surface((w, h), pygame.SRCALPHA)
        pygame.draw.rect(panel, (255, 255, 255, 165), panel.get_rect(), border_radius=max(3, h // 12))
        pygame.draw.rect(panel, (90, 96, 110, 120), panel.get_rect(), width=1, border_radius=max(3, h // 12))
        return panel

    def _make_background(self) -> pygame.Surface:
        """Sky and ground gradients, the ground grid and the carrier's shadow, drawn once."""
        import pygame

        bg = pygame.Surface((self.width, self.height))
        cam = self._camera
        horizon = round(cam.horizon_y)
        for y in range(self.height):
            if y < horizon:
                t = y / max(horizon, 1)
                color = _lerp_color(SKY_TOP, SKY_HORIZON, t**0.8)
            else:
                t = (y - horizon) / max(self.height - horizon, 1)
                color = _lerp_color(GROUND_FAR, GROUND_NEAR, t**0.7)
            pygame.draw.line(bg, color, (0, y), (self.width, y))
        # grid over the visible ground: minor lines near the crane, major lines (every fifth) out to
        # the frame's edge; 2 m and 10 m, out to 30 m and at most 150 m for the default crane, scaled
        # with the envelope by 1-2-5 steps
        scale = self._scale
        step = _nice_step(2.0 * scale)
        major = 5 * step
        far = math.ceil(150.0 * scale / major) * major
        reach = 40.0 * scale
        for sx, sy in ((0, 0), (self.width, 0), (0, self.height), (self.width, self.height)):
            g = cam.ground_point(sx, sy)
            reach = max(reach, float(np.abs(g[:2]).max()) if g is not None else far)
        extent = min(far, math.ceil(reach / major) * major)
        near = math.ceil(30.0 * scale / major) * major
        n_lines = round(extent / step)
        for i in range(-n_lines, n_lines + 1):
            k = i * step
            if i % 5 == 0:
                color, lim = GRID_MAJOR, extent
            elif abs(k) <= near:
                color, lim = GRID_MINOR, near
            else:
                continue
            for a, b in (((k, -lim, 0), (k, lim, 0)), ((-lim, k, 0), (lim, k, 0))):
                xy, depth = cam.project(np.array([a, b], dtype=np.float64))
                if depth.min() > 1.0:
                    pygame.draw.aaline(bg, color, xy[0], xy[1])
        # reach of the boom from the slewing axis, faint
        ts = np.linspace(0, 2 * math.pi, 97)
        ring_r = self.envelope.tip_radius
        ring = np.column_stack([ring_r * np.cos(ts), ring_r * np.sin(ts), np.zeros_like(ts)])
        pygame.draw.aalines(bg, GRID_MAJOR, True, cam.project(ring)[0].tolist())
        # the carrier's shadow (outriggers included)
        self._shadow_polygon(bg, np.array([[-5.2, -1.4], [5.3, -1.4], [5.3, 1.4], [-5.2, 1.4]]))
        for x0 in (-4.2, 3.2):
            beam = np.array([[x0 - 0.3, -3.2], [x0 + 0.3, -3.2], [x0 + 0.3, 3.2], [x0 - 0.3, 3.2]])
            self._shadow_polygon(bg, beam)
        return bg

    def _carrier_boxes(self) -> list[_Box]:
        """The truck: chassis, deck, cab, wheels and outriggers (world-fixed, along +x)."""
        boxes: list[_Box] = []
        # chassis and deck, cut along x for the painter's algorithm
        for x0, x1 in ((-5.0, -1.7), (-1.7, 1.6), (1.6, 3.3)):
            boxes.append(_aabb((x0, -1.1, 0.55), (x1, 1.1, 1.0), CARRIER_COLOR))
            boxes.append(_aabb((x0, -1.25, 1.0), (x1, 1.25, 1.5), CARRIER_DECK_COLOR))
        boxes.append(_aabb((3.3, -1.1, 0.55), (5.2, 1.1, 1.0), CARRIER_COLOR))
        boxes.append(_aabb((3.45, -1.25, 1.0), (5.2, 1.25, 2.6), TRUCK_CAB_COLOR))
        boxes.append(_aabb((4.6, -1.2, 1.85), (5.24, 1.2, 2.45), (70, 96, 120)))  # windscreen
        for x in (-3.9, -2.6, 1.1, 2.4, 4.3):
            for side in (-1, 1):
                y0, y1 = (0.55, 1.2) if side > 0 else (-1.2, -0.55)
                boxes.append(_aabb((x - 0.52, y0, 0.0), (x + 0.52, y1, 1.04), WHEEL_COLOR))
        for x0 in (-4.2, 3.2):
            boxes.append(_aabb((x0 - 0.2, -3.0, 0.75), (x0 + 0.2, 3.0, 1.0), OUTRIGGER_COLOR))
            for side in (-1, 1):
                y = side * 2.9
                boxes.append(_aabb((x0 - 0.14, y - 0.14, 0.1), (x0 + 0.14, y + 0.14, 0.9), PAD_COLOR))  # jack
                boxes.append(_aabb((x0 - 0.4, y - 0.4, 0.0), (x0 + 0.4, y + 0.4, 0.1), PAD_COLOR))  # pad
        return boxes

    # ---------------------------------------------------------------------------------------------
    # dynamic parts
    def _crane_boxes(self, f: RenderFrame, boom: bool = True, load: bool = True) -> list[_Box]:
        """Superstructure (turning with φ), boom, luffing cylinder, boom head and hook block (with
        ``boom``), and the load (with ``load``)."""
        rot = _rot_z(f.slew)
        heading, side = rot[:, 0], rot[:, 1]
        foot = f.boom_foot
        r0 = float(np.hypot(foot[0], foot[1]))
        h0 = float(foot[2])
        z0 = 1.55  # top of the carrier deck + slewing ring
        z1 = max(z0 + 0.3, h0 - 0.45)  # top of the superstructure deck

        def local(sx: float, sy: float, sz: float) -> np.ndarray:
            return sx * heading + sy * side + np.array([0.0, 0.0, sz])

        def slewing_box(x0: float, x1: float, y0: float, y1: float, za: float, zb: float, color: Any) -> _Box:
            center = local((x0 + x1) / 2, (y0 + y1) / 2, (za + zb) / 2)
            return _box(center, rot, ((x1 - x0) / 2, (y1 - y0) / 2, (zb - za) / 2), color)

        rear = -r0 - 1.9
        boxes = [
            slewing_box(-1.0, 1.0, -1.0, 1.0, 1.5, z0 + 0.05, (60, 62, 68)),  # slewing ring
            slewing_box(rear + 0.8, 0.3, -1.2, 1.2, z0, z1, SUPERSTRUCTURE_COLOR),
            slewing_box(0.3, 1.3, -1.2, 1.2, z0, z1, SUPERSTRUCTURE_COLOR),
            slewing_box(rear, rear + 0.8, -1.3, 1.3, z0, z1 + 0.75, COUNTERWEIGHT_COLOR),
            # boom foot brackets
            slewing_box(-r0 - 0.45, -r0 + 0.45, -0.55, -0.38, z1, h0 + 0.2, SUPERSTRUCTURE_COLOR),
            slewing_box(-r0 - 0.45, -r0 + 0.45, 0.38, 0.55, z1, h0 + 0.2, SUPERSTRUCTURE_COLOR),
            slewing_box(-0.5, 1.3, 0.62, 1.3, z1, z1 + 1.25, OPERATOR_CAB_COLOR),  # operator's cab
        ]

        tip = f.tip
        axis = tip - foot
        length = float(np.linalg.norm(axis))
        if boom and length > 1e-6:
            u = axis / length
            base = min(self.base_section, length)
            frame = _frame_along(u, side)
            w = frame[:, 2]
            boxes += _prism(foot - 0.3 * u, foot + base * u, 0.36, 0.42, BOOM_BASE_COLOR, side)
            if length - base > 1e-3:
                start = foot + (base - 0.2) * u  # slides out of the base section
                boxes += _prism(start, tip, 0.25, 0.29, BOOM_EXTENSION_COLOR, side, cap_start=False)
            boxes.append(_box(tip - 0.1 * u, frame, (0.35, 0.3, 0.38), BOOM_HEAD_COLOR))  # boom head
            # luffing cylinder from the superstructure's front to the underside of the base section
            c0 = local(1.0, 0.0, z1)
            c1 = foot + min(3.6, 0.45 * base) * u - 0.42 * w
            boxes += _prism(c0, c1, 0.16, 0.16, CYLINDER_COLOR, side, max_segment=1.5)

        # hook block just above the attachment point, along the rope
        rope = tip - f.attachment
        if boom and load and np.linalg.norm(rope) > 0.8:
            up = _unit(rope)
            hook_frame = _frame_along(up, side)
            boxes.append(_box(f.attachment + 0.35 * up, hook_frame, (0.25, 0.22, 0.16), HOOK_COLOR))

        # the load, in its true orientation; the ends (±x body faces) a darker shade
        if load:
            a, b, c = f.box_size
            load_colors = np.array([LOAD_END_COLOR] * 2 + [LOAD_COLOR] * 4, dtype=float)
            boxes.append(_box(f.com, f.rotation, (a / 2, b / 2, c / 2), load_colors))
        return boxes

    def _shadow_polygon(self, surface: pygame.Surface, ground_xy: np.ndarray, darkness: float = 0.8) -> None:
        """Darken the ground under the convex polygon of ground points (M, 2) (m) (a vertical sun)."""
        import pygame

        pts3 = np.column_stack([ground_xy, np.zeros(len(ground_xy))])
        xy, depth = self._camera.project(pts3)
        if depth.min() <= 1.0 or len(xy) < 3:
            return
        x0, y0 = np.floor(xy.min(axis=0)).astype(int)
        x1, y1 = np.ceil(xy.max(axis=0)).astype(int)
        x0, y0 = max(x0, 0), max(y0, 0)
        x1, y1 = min(x1, self.width), min(y1, self.height)
        if x1 <= x0 or y1 <= y0:
            return
        mask = pygame.Surface((x1 - x0, y1 - y0))
        mask.fill((255, 255, 255))
        g = int(255 * darkness)
        pygame.draw.polygon(mask, (g, g, g), (xy - (x0, y0)).tolist())
        surface.blit(mask, (x0, y0), special_flags=pygame.BLEND_RGB_MULT)

    def _draw_shadows(self, f: RenderFrame, boom: bool = True, load: bool = True) -> None:
        if load:
            a, b, c = f.box_size
            corners = f.com + (_CORNER_SIGNS * (a / 2, b / 2, c / 2)) @ f.rotation.T
            self._shadow_polygon(self.surface, _convex_hull(corners[:, :2]), 0.72)
        axis = f.tip - f.boom_foot
        horiz = np.array([axis[0], axis[1]])
        n = float(np.linalg.norm(horiz))
        if boom and n > 0.5:
            perp = np.array([-horiz[1], horiz[0]]) / n * 0.4
            p0, p1 = f.boom_foot[:2], f.tip[:2]
            self._shadow_polygon(self.surface, np.array([p0 - perp, p1 - perp, p1 + perp, p0 + perp]), 0.82)

    def _draw_target_ground(self, f: RenderFrame) -> None:
        """Cross on the ground under the target."""
        import pygame

        t = f.target
        g = np.array([t[0], t[1], 0.0])
        arm = 1.2
        cross = np.array([g + (-arm, 0, 0), g + (arm, 0, 0), g + (0, -arm, 0), g + (0, arm, 0)])
        xy, depth = self._camera.project(cross)
        if depth.min() <= 0.5:  # behind the camera
            return
        pygame.draw.line(self.surface, TARGET_COLOR, xy[0], xy[1], 2)
        pygame.draw.line(self.surface, TARGET_COLOR, xy[2], xy[3], 2)

    @staticmethod
    def _target_lines(f: RenderFrame) -> list[tuple[np.ndarray, np.ndarray, tuple[int, int, int], int]]:
        """Dashes (0.5 m) of the vertical line from the ground up to the target."""
        t = f.target
        height = max(float(t[2]), 0.0)
        n = max(1, int(height / 0.5))
        zs = np.linspace(0.0, height, 2 * n + 1)
        return (
            [
                (np.array([t[0], t[1], zs[k]]), np.array([t[0], t[1], zs[k + 1]]), TARGET_LINE_COLOR, 1)
                for k in range(0, len(zs) - 1, 2)
            ]
            if height > 0.05
            else []
        )

    def _draw_target_marker(self, x: float, y: float) -> None:
        """Crosshair ring on the target point at screen (x, y) (px)."""
        import pygame

        r = max(4, round(self.height / 55))
        center = (round(x), round(y))
        pygame.draw.circle(self.surface, (255, 255, 255), center, r + 2, 2)
        pygame.draw.circle(self.surface, TARGET_COLOR, center, r, 2)
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            start, end = (x + dx * (r - 1), y + dy * (r - 1)), (x + dx * (r + 5), y + dy * (r + 5))
            pygame.draw.line(self.surface, TARGET_COLOR, start, end, 2)

    def _draw_solids(
        self,
        boxes: list[_Box],
        lines: list[tuple[np.ndarray, np.ndarray, tuple[int, int, int], int]],
        marker: np.ndarray | None = None,
    ) -> None:
        """Back-face culled, flat-shaded faces of all boxes, the line segments and the target marker
        (at world point ``marker``, m), far to near."""

        cam = self._camera
        nb = len(boxes)
        centers = np.array([bx[0] for bx in boxes])
        rots = np.array([bx[1] for bx in boxes])
        halves = np.array([bx[2] for bx in boxes])
        # vertices (nb, 8, 3) = c + R (s * h)
        local = _CORNER_SIGNS[None, :, :] * halves[:, None, :]
        verts = centers[:, None, :] + np.einsum("bij,bkj->bki", rots, local)
        xy, depth = cam.project(verts.reshape(-1, 3))
        xy = xy.reshape(nb, 8, 2)
        depth = depth.reshape(nb, 8)
        # face normals (nb, 6, 3) and centres
        normals = rots[:, :, _FACE_AXIS].transpose(0, 2, 1) * _FACE_SIGN[None, :, None]
        face_verts = verts[:, _FACES, :]  # (nb, 6, 4, 3)
        face_centers = face_verts.mean(axis=2)
        visible = np.einsum("bfi,bfi->bf", face_centers - cam.eye, normals) < 0
        visible &= np.array([bx[4] for bx in boxes])
        face_depth = depth[:, _FACES].mean(axis=2)
        min_depth = depth[:, _FACES].min(axis=2)
        visible &= min_depth > 0.5
        light = _AMBIENT + (1 - _AMBIENT) * np.clip(normals @ _LIGHT, 0.0, None)  # (nb, 6)

        colors = np.array([bx[3] for bx in boxes])  # (nb, 6, 3)
        fills = np.clip(colors * light[:, :, None], 0, 255).astype(np.int64)
        edges = (colors * 0.42).astype(np.int64)
        long_only = np.array([bx[5] == "long" for bx in boxes])
        bi, fi = np.nonzero(visible)
        polys = xy[bi[:, None], _FACES[fi]].tolist()  # (m, 4, 2)
        items: list[tuple[float, int, Any]] = [
            (d, 0, face)
            for d, face in zip(
                face_depth[bi, fi].tolist(),
                zip(polys, fills[bi, fi].tolist(), edges[bi, fi].tolist(), long_only[bi].tolist()),
            )
        ]
        items += self._line_items(lines)
        if marker is not None:
            mxy, md = cam.project(marker)
            if md[0] > 0.5:
                # a little nearer than its point, so the load reaching the target still shows it
                items.append((float(md[0]) - 1.0, 2, (float(mxy[0, 0]), float(mxy[0, 1]))))
        items.sort(key=lambda it: -it[0])

        self._draw_items(items)

    def _line_items(
        self, lines: list[tuple[np.ndarray, np.ndarray, tuple[int, int, int], int]]
    ) -> list[tuple[float, int, Any]]:
        """The line segments (world end points, m) cut into pieces of at most 2.5 m, each with its
        depth, so that they sort among the faces."""
        cam = self._camera
        items: list[tuple[float, int, Any]] = []
        for p0, p1, color, width in lines:
            length = float(np.linalg.norm(p1 - p0))
            n = max(1, math.ceil(length / 2.5))
            ts = np.linspace(0.0, 1.0, n + 1)
            pts = p0 + (p1 - p0) * ts[:, None]
            sxy, sd = cam.project(pts)
            for k in range(n):
                if min(sd[k], sd[k + 1]) > 0.5:
                    items.append((float((sd[k] + sd[k + 1]) / 2), 1, (sxy[k], sxy[k + 1], color, width)))
        return items

    def _draw_items(self, items: list[tuple[float, int, Any]]) -> None:
        """Draw the sorted items: faces (kind 0), line pieces (1) and the target marker (2)."""
        import pygame  # optional: the render extra

        surf = self.surface
        for _, kind, data in items:
            if kind == 2:
                self._draw_target_marker(*data)
                continue
            if kind == 1:
                a, b, color, width = data
                pygame.draw.aaline(surf, color, a, b)
                if width > 1:  # parallel anti-aliased strokes: smoother than a thick pygame line
                    d = b - a
                    norm = float(np.hypot(d[0], d[1]))
                    if norm > 1e-9:
                        off = np.array([-d[1], d[0]]) / norm
                        for k in range(1, width):
                            pygame.draw.aaline(surf, color, a + k * off, b + k * off)
                continue
            pts, fill, edge, long_edges = data
            pygame.draw.polygon(surf, fill, pts)
            if long_edges:
                pygame.draw.aaline(surf, edge, pts[0], pts[1])
                pygame.draw.aaline(surf, edge, pts[2], pts[3])
            else:
                pygame.draw.aalines(surf, edge, True, pts)

    def _draw_hud(self, f: RenderFrame) -> None:
        """Text readouts (top left), the wind inset (top right) and the failure (red)."""
        import pygame

        surf = self.surface
        pad = round(0.02 * self.height)
        x0, y0 = self.hud_rect[:2]
        surf.blit(self._hud_panel, (x0, y0))
        y = y0 + pad // 2 + 2
        line_h = self._font.get_linesize()
        for text in (f"t = {f.time:.1f} s", f"sway {f.sway_deg:.1f}°"):
            surf.blit(self._font.render(text, True, TEXT_COLOR), (x0 + pad, y))
            y += line_h
        rope = float(np.linalg.norm(f.tip - f.attachment))
        miss = float(np.linalg.norm(f.com - f.target))
        for text in (
            f"slew {math.degrees(f.slew):.0f}°  boom {f.boom_length:.1f} m",
            f"rope {rope:.1f} m  to target {miss:.1f} m",
        ):
            surf.blit(self._font_small.render(text, True, SUBTEXT_COLOR), (x0 + pad, y))
            y += self._font_small.get_linesize()

        # wind inset: the ground plane seen by the camera, an arrow along the horizontal wind
        ix, iy, iw, ih = self.wind_inset_rect
        surf.blit(self._wind_panel, (ix, iy))
        label_h = self._font_small.get_linesize()
        cx, cy = ix + iw / 2, iy + (ih - label_h) / 2 + 2
        jac = self._ground_jacobian
        radius = 0.4 * iw
        unit_scale = radius / float(np.linalg.svd(jac, compute_uv=False)[0])  # px per unit ring
        ring_ref = 20.0  # wind speed (m/s) at the outer ring
        ts = np.linspace(0, 2 * math.pi, 41)
        circle = (jac @ np.vstack([np.cos(ts), np.sin(ts)])).T * unit_scale
        for frac in (0.5, 1.0):
            pygame.draw.aalines(surf, (150, 156, 170), True, (circle * frac + (cx, cy)).tolist())
        for axis_vec, name in (((1.0, 0.0), "x"), ((0.0, 1.0), "y")):
            end = jac @ np.array(axis_vec) * unit_scale
            pygame.draw.aaline(surf, (175, 180, 192), (cx - end[0], cy - end[1]), (cx + end[0], cy + end[1]))
            lbl = self._font_small.render(name, True, (120, 126, 140))
            lx, ly = cx + 1.12 * end[0], cy + 1.12 * end[1]
            surf.blit(lbl, (lx - lbl.get_width() / 2, ly - lbl.get_height() / 2))
        wh = np.array([f.wind[0], f.wind[1]])
        speed_h = float(np.linalg.norm(wh))
        if _drawable(wh) and speed_h > 1e-3:
            vec = jac @ (wh / ring_ref) * unit_scale
            vec *= min(1.0, 1.25 * radius / max(float(np.linalg.norm(vec)), 1e-9))  # cap the length
            tip = np.array([cx, cy]) + vec
            d = _unit(vec)
            nrm = np.array([-d[1], d[0]])
            head = min(0.32 * float(np.linalg.norm(vec)) + 3.0, 0.14 * iw)
            base = tip - d * head
            pygame.draw.line(
                surf, WIND_COLOR, (cx, cy), (float(base[0]), float(base[1])), max(2, round(iw / 40))
            )
            wings = [(base + nrm * head * 0.5).tolist(), (base - nrm * head * 0.5).tolist()]
            pygame.draw.polygon(surf, WIND_COLOR, [tip.tolist(), *wings])
        pygame.draw.circle(surf, WIND_COLOR, (round(cx), round(cy)), 3)
        speed = float(np.linalg.norm(f.wind))
        lbl = self._font_small.render(f"wind {speed:.1f} m/s", True, TEXT_COLOR)
        surf.blit(lbl, (ix + (iw - lbl.get_width()) / 2, iy + ih - label_h - 1))

        if f.failure:
            msg = self._font_fail.render(f"FAILURE: {f.failure}", True, FAILURE_COLOR)
            bx = (self.width - msg.get_width()) // 2
            by = self.height - msg.get_height() - round(0.03 * self.height)
            backing = pygame.Rect(bx - 8, by - 4, msg.get_width() + 16, msg.get_height() + 8)
            pygame.draw.rect(surf, (255, 255, 255), backing, border_radius=4)
            pygame.draw.rect(surf, FAILURE_COLOR, backing, width=2, border_radius=4)
            surf.blit(msg, (bx, by))
            pygame.draw.rect(surf, FAILURE_COLOR, surf.get_rect(), width=3)

    def _draw(self, frame: RenderFrame) -> None:
        """Draw the scene; the parts whose values are not :func:`_drawable` (NaN, infinite, far
        beyond the scene) are left out, so a failed episode's last frame still draws."""
        f = frame
        if not _drawable(f.slew):
            f = replace(f, slew=0.0)
        if not _drawable(f.boom_foot):  # the superstructure stays drawn, from the crane's own foot
            env = self.envelope
            c, s = math.cos(f.slew), math.sin(f.slew)
            f = replace(f, boom_foot=np.array([-env.foot_offset * c, -env.foot_offset * s, env.foot_height]))
        boom = _drawable(f.tip, f.boom_length)
        load = _drawable(f.attachment, f.com, f.rotation, f.box_size)
        target = _drawable(f.target)
        self.surface.blit(self._background, (0, 0))
        self._draw_shadows(f, boom, load)
        if target:
            self._draw_target_ground(f)
        boxes = self._carrier + self._crane_boxes(f, boom, load)
        lines = []
        if boom and load:
            lines.append((f.tip, f.attachment + 0.35 * _unit(f.tip - f.attachment), ROPE_COLOR, 2))
        if target:
            lines += self._target_lines(f)
        self._draw_solids(boxes, lines, f.target if target else None)
        self._draw_hud(frame)  # the readouts of the frame as given: "nan" where a value is not finite


# --------------------------------------------------------------------------------------------------
def demo_frame(
    slew: float = 0.55,
    luff: float = 0.95,
    boom_length: float = 15.0,
    rope_length: float = 8.0,
    yaw: float = 0.35,
    wind: tuple[float, float, float] = (9.0, 6.0, 0.0),
    failure: str | None = None,
) -> RenderFrame:
    """A plausible scene for demonstrations and tests (angles in rad, lengths in m, wind in m/s).

    The boom (luffing angle ``luff`` from the vertical) holds the standard 3.5×1.5×2.0 m load on a
    slightly swaying rope; the attachment P is 1 m above C on the box's top face.
    """
    r0, h0 = 1.0, 2.5
    foot = np.array([-r0 * math.cos(slew), -r0 * math.sin(slew), h0])
    tip = foot + boom_length * np.array(
        [math.sin(luff) * math.cos(slew), math.sin(luff) * math.sin(slew), math.cos(luff)]
    )
    sway = math.radians(4.0)
    rope_dir = np.array([math.sin(sway) * 0.8, math.sin(sway) * 0.6, -math.cos(sway)])
    attachment = tip + rope_length * rope_dir
    rotation = _rot_z(yaw)
    com = attachment - rotation @ np.array([0.0, 0.0, 1.0])
    return RenderFrame(
        slew=slew,
        boom_foot=foot,
        tip=tip,
        boom_length=boom_length,
        attachment=attachment,
        com=com,
        rotation=rotation,
        box_size=(3.5, 1.5, 2.0),
        target=np.array([13.0, -5.0, 1.0]),
        wind=np.array(wind, dtype=float),
        sway_deg=math.degrees(sway),
        time=12.3,
        failure=failure,
    )


if __name__ == "__main__":  # pragma: no cover - manual demonstration
    import sys

    import pygame

    out = sys.argv[1] if len(sys.argv) > 1 else "crane_frame.png"
    renderer = CraneRenderer()
    renderer.render(demo_frame())
    pygame.image.save(renderer.surface, out)
    renderer.close()
    print(f"saved {out}")
