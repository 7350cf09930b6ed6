"""Headless tests of the pygame renderer (:mod:`crane_env.rendering`)."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # before pygame is imported anywhere

import dataclasses
import math
import time

import numpy as np
import pytest

pygame = pytest.importorskip("pygame")

from crane_env import CraneParams
from crane_env.rendering import LOAD_COLOR, CraneRenderer, RenderFrame, demo_frame

W, H = 600, 400


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def moved(frame: RenderFrame, offset) -> RenderFrame:
    """The same scene with the load and its attachment shifted by ``offset`` (m); the boom stays."""
    d = np.asarray(offset, dtype=float)
    return dataclasses.replace(frame, com=frame.com + d, attachment=frame.attachment + d)


@pytest.fixture(scope="module")
def renderer():
    r = CraneRenderer(W, H, render_mode="rgb_array")
    yield r
    r.close()


def changed(a: np.ndarray, b: np.ndarray, tol: int = 12) -> np.ndarray:
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > tol


def load_pixels(img: np.ndarray, tol: float = 8.0) -> np.ndarray:
    """Mask (H, W) of the pixels that are a flat-shaded shade of the load's colour."""
    px = img.reshape(-1, 3).astype(float)
    base = np.array(LOAD_COLOR, dtype=float)
    k = px @ base / (base @ base)
    ok = (np.abs(px - k[:, None] * base).max(axis=1) < tol) & (k > 0.3)
    return ok.reshape(img.shape[:2])


def centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    assert len(xs) > 50
    return np.array([xs.mean(), ys.mean()])


def test_rgb_array_shape_and_dtype(renderer):
    img = renderer.render(demo_frame())
    assert isinstance(img, np.ndarray)
    assert img.dtype == np.uint8
    assert img.shape == (H, W, 3)
    assert img.flags.c_contiguous
    other = CraneRenderer(320, 240)
    try:
        assert other.render(demo_frame()).shape == (240, 320, 3)
    finally:
        other.close()


def test_rgb_array_opens_no_window(renderer):
    renderer.render(demo_frame())
    assert renderer.window is None
    assert not pygame.display.get_init() or pygame.display.get_surface() is None


def test_image_not_blank(renderer):
    img = renderer.render(demo_frame())
    flat = img.reshape(-1, 3)
    assert flat.std(axis=0).max() > 10.0
    colours = np.unique(flat[::7], axis=0)
    assert len(colours) > 50
    assert not (img == 0).all() and not (img == 255).all()


def test_load_drawn_at_its_projection(renderer):
    base = demo_frame()
    shifted = moved(base, (-6.0, 4.0, 0.0))
    img_a, img_b = renderer.render(base), renderer.render(shifted)
    diff = changed(img_a, img_b)
    assert diff.any()
    for img_with, com in ((img_a, base.com), (img_b, shifted.com)):
        x, y = np.round(renderer.project(com)[0]).astype(int)
        assert 0 <= x < W and 0 <= y < H
        # the load covers its projected centre: the pixel changed when the load left
        patch = diff[y - 2 : y + 3, x - 2 : x + 3]
        assert patch.mean() > 0.8
        # and it has the load's colour there (a flat-shaded multiple of LOAD_COLOR)
        assert load_pixels(img_with)[y - 2 : y + 3, x - 2 : x + 3].mean() > 0.6
    # what changed in the scene (the text readouts aside) is local: around the two projections of C
    # (the load, its rope and shadow), not the whole picture
    x0, y0, w, h = renderer.hud_rect
    diff[y0 : y0 + h, x0 : x0 + w] = False
    _, xs = np.nonzero(diff)
    assert diff.mean() < 0.1
    p_a, p_b = renderer.project(np.array([base.com, shifted.com]))
    x_lo, x_hi = min(p_a[0], p_b[0]) - 60, max(p_a[0], p_b[0]) + 60
    assert np.mean((xs > x_lo) & (xs < x_hi)) > 0.95
    # the load-coloured region moves the way the projection of C does
    shift = centroid(load_pixels(img_b)) - centroid(load_pixels(img_a))
    np.testing.assert_allclose(shift, p_b - p_a, atol=12.0)


def test_projection_is_a_fixed_camera(renderer):
    # the origin and the scene limits are in view, and the projection does not change between frames
    pts = np.array(
        [
            [0.0, 0.0, 0.0],
            [22.0, 0.0, 0.0],
            [-22.0, 0.0, 0.0],
            [0.0, 22.0, 0.0],
            [0.0, -22.0, 0.0],
            [0.0, 0.0, 20.0],
            [15.0, 0.0, 15.0],
        ]
    )
    before = renderer.project(pts)
    assert ((before[:, 0] >= 0) & (before[:, 0] < W) & (before[:, 1] >= 0) & (before[:, 1] < H)).all()
    renderer.render(demo_frame(slew=2.0))
    np.testing.assert_array_equal(renderer.project(pts), before)
    # up is up on the screen
    assert renderer.project(np.array([0.0, 0.0, 10.0]))[0, 1] < renderer.project(np.zeros(3))[0, 1]


def test_box_orientation_matters(renderer):
    base = demo_frame(yaw=0.0)
    turned = dataclasses.replace(base, rotation=rot_z(math.pi / 2) @ base.rotation)
    img_a, img_b = renderer.render(base), renderer.render(turned)
    diff = changed(img_a, img_b)
    assert diff.sum() > 200
    ys, xs = np.nonzero(diff)
    cx, cy = renderer.project(base.com)[0]
    # the change is around the load (its silhouette and its shadow), not elsewhere
    assert np.median(np.hypot(xs - cx, ys - cy)) < 40
    # the box is symmetric: a half turn about z looks the same (up to rounding)
    half_turn = dataclasses.replace(base, rotation=rot_z(math.pi) @ base.rotation)
    assert changed(img_a, renderer.render(half_turn)).sum() < 0.2 * diff.sum()


def test_wind_arrow_follows_wind(renderer):
    x0, y0, w, h = renderer.wind_inset_rect
    inset = np.s_[y0 : y0 + h, x0 : x0 + w]
    east = renderer.render(demo_frame(wind=(12.0, 0.0, 0.0)))
    north = renderer.render(demo_frame(wind=(0.0, 12.0, 0.0)))
    west = renderer.render(demo_frame(wind=(-12.0, 0.0, 0.0)))
    strong = renderer.render(demo_frame(wind=(20.0, 0.0, 0.0)))
    d_en = changed(east, north)
    assert d_en[inset].sum() > 30
    assert changed(east, west)[inset].sum() > 30
    assert changed(east, strong)[inset].sum() > 10
    # nothing outside the inset depends on the wind
    outside = d_en.copy()
    outside[inset] = False
    assert not outside.any()

    # the arrow points the way the wind blows, as seen through the camera
    def arrow_centroid(img: np.ndarray) -> np.ndarray:
        sub = img[inset].astype(int)
        blue = (sub[:, :, 2] > 150) & (sub[:, :, 0] < 90) & (sub[:, :, 1] < 120)
        ys, xs = np.nonzero(blue)
        assert len(xs) > 10
        return np.array([xs.mean(), ys.mean()])

    cen = np.array([w / 2, (h - renderer._font_small.get_linesize()) / 2 + 2])
    for img, wind_dir in ((east, (1.0, 0.0, 0.0)), (north, (0.0, 1.0, 0.0)), (west, (-1.0, 0.0, 0.0))):
        screen_dir = renderer.project(np.array([wind_dir])) - renderer.project(np.zeros(3))
        got = arrow_centroid(img) - cen
        assert got @ screen_dir[0] > 0


def test_text_readouts_change(renderer):
    base = demo_frame()
    img = renderer.render(base)
    later = renderer.render(dataclasses.replace(base, time=99.9))
    swayed = renderer.render(dataclasses.replace(base, sway_deg=17.5))
    failed = renderer.render(dataclasses.replace(base, failure="slack_rope"))
    assert changed(img, later).any() and changed(img, swayed).any()
    # the failure is written in red
    red = (failed[:, :, 0] > 180) & (failed[:, :, 1] < 60) & (failed[:, :, 2] < 60)
    red_before = (img[:, :, 0] > 180) & (img[:, :, 1] < 60) & (img[:, :, 2] < 60)
    assert red.sum() > red_before.sum() + 200


def test_frame_validation():
    f = demo_frame()
    with pytest.raises(ValueError, match="rotation"):
        dataclasses.replace(f, rotation=np.eye(2))
    g = dataclasses.replace(f, com=[1.0, 2.0, 3.0])
    assert isinstance(g.com, np.ndarray) and g.com.dtype == np.float64


def test_short_boom_and_extreme_poses(renderer):
    # retracted boom (base section only), a vertical-ish boom, the load on the ground, no wind
    for f in (
        demo_frame(boom_length=6.0, rope_length=2.0),
        demo_frame(luff=0.05, boom_length=20.0, rope_length=1.0, wind=(0.0, 0.0, 0.0)),
        demo_frame(luff=1.5, boom_length=20.0, rope_length=3.0, slew=-2.0),
    ):
        img = renderer.render(f)
        assert img.shape == (H, W, 3)


def test_invalid_render_mode():
    with pytest.raises(ValueError):
        CraneRenderer(render_mode="ansi")


def test_human_mode_dummy_driver():
    r = CraneRenderer(W, H, render_mode="human", fps=1000)
    try:
        assert r.window is None  # created lazily
        assert r.render(demo_frame()) is None
        assert r.window is not None
        assert r.render(demo_frame(slew=1.0)) is None
        assert pygame.display.get_surface().get_size() == (W, H)
    finally:
        r.close()
    assert r.window is None
    r.close()  # idempotent


def test_render_speed(renderer):
    frames = [demo_frame(slew=0.03 * k, yaw=0.05 * k, wind=(8.0, 0.1 * k, 0.0)) for k in range(100)]
    renderer.render(frames[0])
    t0 = time.perf_counter()
    for f in frames:
        renderer.render(f)
    per_frame = (time.perf_counter() - t0) / len(frames)
    print(f"\nrender: {per_frame * 1e3:.2f} ms per {W}x{H} frame")


# a crane three times the default's size: 60 m boom on a 10 m high foot, 60 m of rope
BIG_CRANE = CraneParams(boom_foot_height=10.0, telescope_limits=(8.0, 60.0), winch_limits=(1.0, 60.0))
LOAD_BOX = (3.5, 1.5, 2.0)


def hanging_frame(crane: CraneParams, slew: float, boom: float, luff: float, rope: float) -> RenderFrame:
    """The crane at pose (slew, boom, luff from the vertical, rope), its load hanging straight down
    (P 1 m above C on the box's top face)."""
    foot = np.array(
        [
            -crane.boom_foot_offset * math.cos(slew),
            -crane.boom_foot_offset * math.sin(slew),
            crane.boom_foot_height,
        ]
    )
    tip = foot + boom * np.array(
        [math.sin(luff) * math.cos(slew), math.sin(luff) * math.sin(slew), math.cos(luff)]
    )
    attachment = tip - np.array([0.0, 0.0, rope])
    return RenderFrame(
        slew=slew,
        boom_foot=foot,
        tip=tip,
        boom_length=boom,
        attachment=attachment,
        com=attachment - np.array([0.0, 0.0, 1.0]),
        rotation=rot_z(0.3),
        box_size=LOAD_BOX,
        target=np.array([20.0, -10.0, 1.0]),
        wind=np.array([8.0, 3.0, 0.0]),
        sway_deg=0.0,
        time=1.0,
    )


def extreme_frames(crane: CraneParams) -> list[RenderFrame]:
    """Boom fully extended at its luff limits and between, all the way round, each with the load on the
    longest rope that keeps the box off the ground."""
    frames = []
    lo, hi = crane.luff_limits
    for slew in np.linspace(0.0, 2 * math.pi, 16, endpoint=False):
        for luff in (lo, 0.5 * (lo + hi), hi):
            boom = crane.telescope_limits[1]
            tip_z = crane.boom_foot_height + boom * math.cos(luff)
            rope = min(crane.winch_limits[1], tip_z - 1.0 - LOAD_BOX[2] / 2 - 0.05)
            frames.append(hanging_frame(crane, float(slew), boom, luff, rope))
    return frames


def extreme_points(frames: list[RenderFrame]) -> np.ndarray:
    """The boom tips and the 8 corners of every load."""
    half = np.asarray(LOAD_BOX) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    pts = [f.tip for f in frames]
    for f in frames:
        pts.extend(f.com + corners @ f.rotation.T)
    return np.array(pts)


def in_picture(renderer: CraneRenderer, points: np.ndarray) -> np.ndarray:
    xy = renderer.project(points)
    return (xy[:, 0] >= 0) & (xy[:, 0] < renderer.width) & (xy[:, 1] >= 0) & (xy[:, 1] < renderer.height)


def test_camera_is_framed_from_the_crane_parameters() -> None:
    """A 60 m boom on a 10 m foot: the tip at full extension and the load on the longest rope stay in
    the picture at every slew and luff; the default crane's fixed framing loses them."""
    frames = extreme_frames(BIG_CRANE)
    pts = extreme_points(frames)
    big = CraneRenderer(W, H, crane=BIG_CRANE)
    default = CraneRenderer(W, H)
    try:
        assert in_picture(big, pts).all()
        assert not in_picture(default, pts).all()  # not vacuous: the default framing is too tight
        # the load is drawn where it projects, in the picture
        for f in (frames[1], frames[26]):
            img = big.render(f)
            x, y = np.round(big.project(f.com)[0]).astype(int)
            assert load_pixels(img)[y - 1 : y + 2, x - 1 : x + 2].mean() > 0.5
        # and the crane fills the picture about as the default crane fills it: framed, not just shrunk
        span_big = np.ptp(big.project(pts), axis=0)
        span_default = np.ptp(default.project(extreme_points(extreme_frames(CraneParams()))), axis=0)
        np.testing.assert_allclose(span_big, span_default, rtol=0.15)
    finally:
        big.close()
        default.close()


def test_default_crane_framing_is_unchanged() -> None:
    """The default crane, given or not, is framed exactly as the fixed camera framed it before it was
    derived from the parameters (pixel coordinates of that camera)."""
    pts = np.array([[0, 0, 0], [22, 0, 0], [0, -22, 0], [0, 0, 20], [15, 0, 15], [-10, 10, 5]], dtype=float)
    before = np.array(
        [
            [300.078, 262.457],
            [504.408, 328.666],
            [133.455, 350.907],
            [300.078, 61.126],
            [441.187, 144.649],
            [284.266, 167.158],
        ]
    )
    for r in (CraneRenderer(W, H), CraneRenderer(W, H, crane=CraneParams())):
        np.testing.assert_allclose(r.project(pts), before, atol=1e-3)
        assert r.base_section == 8.0
        r.close()
    assert in_picture(CraneRenderer(W, H), extreme_points(extreme_frames(CraneParams()))).all()


def test_working_envelope_bounds_every_reachable_tip_and_load() -> None:
    from crane_env.rendering import working_envelope

    for crane in (
        CraneParams(),
        BIG_CRANE,
        CraneParams(boom_foot_offset=3.0, winch_limits=(1.0, 4.0), start_pose=(0.0, 10.0, 1.0, 3.0)),
    ):
        env = working_envelope(crane)
        for f in extreme_frames(crane):
            for p in extreme_points([f]):
                assert 0.0 <= p[2] <= env.height
                assert math.hypot(p[0], p[1]) <= env.radius_at(float(p[2])) + 1e-9
    assert working_envelope(CraneParams()).size == 23.0
    assert working_envelope(BIG_CRANE, radius=40.0, height=50.0).size == 50.0
    with pytest.raises(ValueError, match="scene_radius"):
        CraneRenderer(W, H, scene_radius=-1.0)
    with pytest.raises(ValueError, match="camera_distance"):
        CraneRenderer(W, H, camera_distance=0.0)
