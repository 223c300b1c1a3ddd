"""Off-screen rendering from recorded trajectories (real MuJoCo, real EGL/OSMesa)."""

import math

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.trajectory import Trajectory
from pd_mujoco.viz.render import TrajectoryRenderer, frame_times, render_frames
from pd_mujoco.viz.video import write_stills

W, H = 160, 120


@pytest.fixture(scope="module")
def swing():
    """A free swing from theta = -pi/3 (no input): the ball crosses from -x to +x of the base."""
    from pd_mujoco.engines.mujoco.run import simulate_mujoco

    return simulate_mujoco(RunSetup(Params.paper(), duration=0.6), record_every=20)


@pytest.fixture(scope="module")
def crawl():
    """Two closed-loop cycles of the Eq. 8 profile: the base crawls forward."""
    from pd_mujoco.control import run_cycles
    from pd_mujoco.targets.eq8 import Profile

    return run_cycles(RunSetup(Params.paper(), cycles=2, system="viscoelastic"), Profile.designed_for(Params.paper()))


def _centroid_col(mask: np.ndarray) -> float:
    cols = np.nonzero(mask)[1]
    assert cols.size, "geom not visible"
    return float(cols.mean())


def _projected_col(r: TrajectoryRenderer, point: np.ndarray) -> float:
    """Pinhole column of a world point in the renderer's camera (MuJoCo's fovy is vertical)."""
    cam = r.model.camera(r.camera).id
    pos, mat = r.data.cam_xpos[cam], r.data.cam_xmat[cam].reshape(3, 3)
    rel = mat.T @ (point - pos)  # camera frame: x right, y up, -z forward
    f = (r.height / 2) / math.tan(math.radians(r.model.cam_fovy[cam]) / 2)
    return r.width / 2 + f * rel[0] / -rel[2] - 0.5


def test_frames_not_blank_and_show_the_robot(swing):
    with TrajectoryRenderer(swing, width=W, height=H, shadows=False) as r:
        image = r.frame(0.0)
        seg = r.segmentation(0.0)
        model = r.model
    assert image.shape == (H, W, 3) and image.dtype == np.uint8
    assert image.std() > 10  # not one flat colour
    for name in ("ball", "rod", "base_box", "floor"):
        assert np.any(seg == model.geom(name).id), name


def test_pendulum_pixels_move_with_theta(swing):
    """Ball column minus base column follows -l sin(theta): order and sign as theta swings."""
    times = np.linspace(0.0, 0.6, 7)
    offsets, expected = [], []
    with TrajectoryRenderer(swing, width=W, height=H, shadows=False, overlay=False) as r:
        ball, base = r.model.geom("ball").id, r.model.geom("base_box").id
        frames = [r.frame(t) for t in times[:2]]
        for t in times:
            seg = r.segmentation(t)
            offsets.append(_centroid_col(seg == ball) - _centroid_col(seg == base))
            expected.append(-math.sin(np.interp(t, swing.t, swing.theta)))
    assert np.abs(frames[0].astype(int) - frames[1]).max() > 50  # pixels changed between frames
    offsets, expected = np.array(offsets), np.array(expected)
    assert np.all(np.sign(offsets[np.abs(expected) > 0.1]) == np.sign(expected[np.abs(expected) > 0.1]))
    assert np.array_equal(np.argsort(offsets), np.argsort(expected))
    assert np.ptp(offsets) > 0.2 * W


@pytest.mark.slow
def test_tracking_camera_keeps_base_centred(crawl):
    assert abs(crawl.distance) > 0.01  # the run does travel
    times = frame_times(crawl.duration, 5.0)
    with (
        TrajectoryRenderer(crawl, width=W, height=H, camera="track", shadows=False) as track,
        TrajectoryRenderer(crawl, width=W, height=H, camera="side", shadows=False) as side,
    ):
        base = track.model.geom("base_box").id
        track_cols, side_cols, side_expected = [], [], []
        for t in times:
            track_cols.append(_centroid_col(track.segmentation(t) == base))
            side_cols.append(_centroid_col(side.segmentation(t) == base))
            side_expected.append(_projected_col(side, side.data.geom_xpos[base].copy()))
    track_cols = np.array(track_cols)
    # The base stays at the centre column under the tracking camera, whatever x does ...
    assert np.abs(track_cols - (W - 1) / 2).max() < 0.03 * W
    # ... while the fixed camera sees it where the pinhole projection of its x puts it.
    np.testing.assert_allclose(side_cols, side_expected, atol=1.5)
    assert np.ptp(side_expected) > 2 * np.ptp(track_cols)


def test_narrow_panel_shows_the_same_horizontal_field(crawl):
    """A composite panel (2:3) sees what a 4:3 view sees across: at the swing's extremes the
    ball stays in the picture, at the same fraction of the width (MuJoCo's fovy is vertical,
    so without widening it a narrow panel would crop the ball at theta = 1.2 rad)."""
    times = [float(crawl.t[np.argmax(crawl.theta)]), float(crawl.t[np.argmin(crawl.theta)])]
    with (
        TrajectoryRenderer(crawl, width=W, height=H, shadows=False) as wide,
        TrajectoryRenderer(crawl, width=H * 2 // 3, height=H, shadows=False) as narrow,
    ):
        ball = wide.model.geom("ball").id
        for t in times:
            fractions = [_centroid_col(r.segmentation(t) == ball) / r.width for r in (wide, narrow)]
            assert fractions[1] == pytest.approx(fractions[0], abs=0.02)
            assert 0.05 < fractions[1] < 0.95


def test_render_frames_count_follows_duration(swing):
    fps = 12.0
    frames = render_frames(swing, fps=fps, width=W, height=H, shadows=False)
    assert frames.shape == (math.floor(swing.duration * fps + 1e-9) + 1, H, W, 3)


def test_reference_engine_record_renders(swing):
    """Any Trajectory renders, whichever engine made it (no re-simulation)."""
    ref = Trajectory(
        **{
            name: getattr(swing, name)
            for name in (
                "t",
                "theta",
                "theta_dot",
                "x",
                "x_dot",
                "u",
                "theta_m",
                "theta_m_dot",
                "normal_force",
                "friction",
                "stick",
            )
        },
        params=swing.params,
        engine="exact",
    )
    ref.x = ref.x + 0.05  # a different record: the side camera must show the shift
    with (
        TrajectoryRenderer(swing, width=W, height=H, camera="side", shadows=False, overlay=False) as a,
        TrajectoryRenderer(ref, width=W, height=H, camera="side", shadows=False, overlay=False) as b,
    ):
        base = a.model.geom("base_box").id
        shift = _centroid_col(b.segmentation(0.3) == base) - _centroid_col(a.segmentation(0.3) == base)
    assert shift > 2


def test_stills_written(swing, tmp_path):
    paths = write_stills(swing, [0.0, 0.3], tmp_path, width=W, height=H, shadows=False)
    import mediapy

    assert [p.name for p in paths] == ["still_viscoelastic_t0.000s.png", "still_viscoelastic_t0.300s.png"]
    images = [mediapy.read_image(p) for p in paths]
    assert all(im.shape == (H, W, 3) for im in images)
    assert np.abs(images[0].astype(int) - images[1]).max() > 50
    assert not list(tmp_path.glob(".*tmp*"))
    with pytest.raises(ValueError, match="outside the run"):
        write_stills(swing, [5.0], tmp_path, width=W, height=H)


@pytest.mark.parametrize(
    "kw, match", [(dict(width=161), "width"), (dict(height=0), "height"), (dict(camera="top"), "camera")]
)
def test_bad_view_refused(swing, kw, match):
    with pytest.raises(ValueError, match=match):
        TrajectoryRenderer(swing, **{"width": W, "height": H, **kw})


@pytest.mark.slow
def test_phase_overlay_for_targets_with_phases(swing):
    """The overlay names the phase of a Target that has phases (the Eq. 8 profile, an eq8 gait
    of any design); one without (a spline gait, an excitation) draws as no target; a
    non-target is refused."""
    from pd_mujoco.targets.eq8 import Profile
    from pd_mujoco.targets.excitation import Excitation
    from pd_mujoco.targets.gait import Gait

    spline = Gait("spline", "series", {"period": 1.0, "knots": [0.1, 0.8, -0.3, -0.9]})
    frames = {}
    for name, target in (
        ("none", None),
        ("profile", Profile()),
        ("series eq8", Gait.default("series")),
        ("spline", spline),
        ("excitation", Excitation().target(Params.paper())),
    ):
        with TrajectoryRenderer(swing, width=W, height=H, trace=False, shadows=False, profile=target) as r:
            frames[name] = r.frame(0.3)
    assert np.abs(frames["profile"].astype(int) - frames["none"]).max() > 100  # the "phase I" line
    np.testing.assert_array_equal(frames["series eq8"], frames["profile"])  # the same phase at t = 0.3
    np.testing.assert_array_equal(frames["spline"], frames["none"])
    np.testing.assert_array_equal(frames["excitation"], frames["none"])
    with pytest.raises(ValueError, match="Target"):
        TrajectoryRenderer(swing, width=W, height=H, profile={"P1": 6.0})


def _python(code: str, **env) -> str:
    import os
    import subprocess
    import sys

    environ = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    environ.update(env)
    done = subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_backend_settled_at_package_import_and_user_choice_kept():
    code = "import os, pd_mujoco, mujoco; print(os.environ.get('MUJOCO_GL', ''))"
    assert _python(code) in ("egl", "osmesa")
    assert _python(code, MUJOCO_GL="glfw") == "glfw"  # the user's value is respected


@pytest.mark.slow
def test_renders_when_mujoco_was_imported_first():
    """mujoco imported before pd_mujoco reads no MUJOCO_GL; rendering still goes off-screen."""
    code = (
        "import mujoco, numpy as np\n"
        "from pd_mujoco import Params\n"
        "from pd_mujoco.engines.mujoco.run import simulate_mujoco\n"
        "from pd_mujoco.engines.setup import RunSetup\n"
        "from pd_mujoco.viz.render import TrajectoryRenderer\n"
        "tr = simulate_mujoco(RunSetup(Params.paper(), duration=0.01), record_every=20)\n"
        "with TrajectoryRenderer(tr, width=64, height=48, shadows=False) as r:\n"
        "    ours = float(r.frame(0.0).std())\n"
        "model = mujoco.MjModel.from_xml_path(str(__import__('pd_mujoco').model_path()))\n"
        "data = mujoco.MjData(model); mujoco.mj_forward(model, data)\n"
        "with mujoco.Renderer(model, 48, 64) as own:  # the user's own renderer, too\n"
        "    own.update_scene(data); print(ours, float(own.render().std()))"
    )
    ours, own = map(float, _python(code, DISPLAY="", WAYLAND_DISPLAY="").split())
    assert ours > 10 and own > 10


def test_an_early_pyopengl_on_another_platform_fails_in_one_line_naming_the_fix():
    """mujoco and PyOpenGL imported first, PyOpenGL on another platform: no silent GLFW crash."""
    code = (
        "import mujoco, OpenGL\n"
        "from pd_mujoco import Params\n"
        "from pd_mujoco.engines.mujoco.run import simulate_mujoco\n"
        "from pd_mujoco.engines.setup import RunSetup\n"
        "from pd_mujoco.viz.render import TrajectoryRenderer\n"
        "tr = simulate_mujoco(RunSetup(Params.paper(), duration=0.01), record_every=20)\n"
        "try:\n"
        "    TrajectoryRenderer(tr, width=64, height=48)\n"
        "except RuntimeError as err:\n"
        "    print(err)"
    )
    message = _python(code, DISPLAY="", WAYLAND_DISPLAY="", PYOPENGL_PLATFORM="glx")
    assert "\n" not in message and "set MUJOCO_GL=egl" in message and "before importing mujoco" in message
