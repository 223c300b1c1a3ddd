"""Off-screen rendering of recorded runs: the frames that `pd_mujoco.viz.video` writes as
stills (PNG) and videos (mp4).

Everything is drawn from a recorded `Trajectory`, never by re-simulating, so a run of
either engine (MuJoCo or the reference ODE) can be shown: for each frame time the record is
interpolated (theta, x), written into qpos with the base height of the model's `initial`
keyframe (the record carries no z), and only the kinematics are run.

The OpenGL backend is settled by `pd_mujoco.viz._gl` before `mujoco` is first imported:
`MUJOCO_GL=egl` by default (a value the user set is kept), `osmesa` when only libOSMesa is
installed. When no backend works, making a renderer raises one `RuntimeError` saying so.

Cameras (defined in models/): "track" follows the base at a fixed offset; "side" is fixed.
Overlays: time [s], the target's phase (when a `pd_mujoco.targets.target.Target` with phases is
given) and distance travelled [cm],
rasterised with matplotlib's FreeType binding (no new dependency), and an optional trace
of the base's path drawn on the floor.
"""

from __future__ import annotations

import math
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..engines.mujoco.model import Robot, build_model
from ..targets.eq8 import PHASES
from ..targets.target import Target, check_target
from ..trajectory import Trajectory
from . import _gl

__all__ = [
    "CAMERAS",
    "TrajectoryRenderer",
    "frame_times",
    "check_video_args",
    "render_frames",
]

#: Camera names in the scene.
CAMERAS = ("track", "side")
#: Base path trace: height above the floor [m], line width [px], colour (opaque).
#: (A line, not a capsule: capsules in the shadow pass tripled a CPU-Mesa frame's time.)
_TRACE_Y = -0.05  # in front of the base (cameras look along +y), so it shows
_TRACE_Z, _TRACE_WIDTH_PX, _TRACE_RGBA = 0.004, 3.0, (0.1, 0.6, 0.2, 1.0)
#: Shadow map size [px] for rendering: the scene's 4096 costs 2x a frame on CPU Mesa.
_SHADOW_SIZE = 2048
#: The aspect (width / height) the cameras are framed for; a narrower image is widened to it.
_FRAMED_ASPECT = 4 / 3


def _check_size(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0 or value % 2:
        raise ValueError(f"{name} must be a positive even number of pixels (h264 needs even sizes), got {value!r}")
    return int(value)


def _check_fps(fps) -> float:
    if isinstance(fps, bool) or not isinstance(fps, (int, float, np.number)) or not math.isfinite(fps) or fps <= 0:
        raise ValueError(f"fps must be a positive number of frames per second, got {fps!r}")
    return float(fps)


def _check_camera(camera) -> str:
    if camera not in CAMERAS:
        raise ValueError(f"camera must be one of {CAMERAS}, got {camera!r}")
    return camera


def _check_output(path, suffix: str) -> Path:
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise ValueError(f"output file must end in {suffix}, got {str(path)!r}")
    if path.is_symlink():  # os.replace would put a plain file in the link's place
        raise ValueError(f"output path {str(path)!r} is a symbolic link; give the file itself")
    if path.is_dir():
        raise ValueError(f"output path {str(path)!r} is a directory")
    parent = path.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write {str(path)!r}: folder {str(parent)!r} does not exist or is not writable")
    return path


def check_video_args(
    path: str | Path, *, fps: float = 30, width: int = 640, height: int = 480, camera: str = "track"
) -> None:
    """Raise one `ValueError` naming the first bad argument of a video request.

    Sizes must be positive and even (h264's 4:2:0 chroma), fps positive, the camera one of
    `CAMERAS`, and `path` an .mp4 in an existing, writable folder.
    """
    _check_size("width", width)
    _check_size("height", height)
    _check_fps(fps)
    _check_camera(camera)
    _check_output(path, ".mp4")


def frame_times(duration: float, fps: float, t0: float = 0.0) -> np.ndarray:
    """Frame instants t0 + i / fps for i = 0 .. floor(duration * fps) [s], shape (n,)."""
    fps = _check_fps(fps)
    if not (math.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be a non-negative number of seconds, got {duration!r}")
    n = int(math.floor(duration * fps + 1e-9)) + 1
    return t0 + np.arange(n) / fps


# --- text overlay -------------------------------------------------------------------------
@lru_cache(maxsize=8)
def _font(pixels: int):
    from matplotlib import font_manager
    from matplotlib.ft2font import FT2Font

    font = FT2Font(font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans Mono")))
    font.set_size(pixels, 72)  # at 72 dpi one point is one pixel
    return font


@lru_cache(maxsize=512)
def _line_bitmap(line: str, pixels: int) -> np.ndarray:
    """The antialiased coverage (0..1, float32) of one line of text at `pixels` px (cached:
    labels and phase names repeat from frame to frame). Read only."""
    font = _font(pixels)
    font.set_text(line, 0.0)
    font.draw_glyphs_to_bitmap(antialiased=True)
    bitmap = np.asarray(font.get_image(), dtype=np.float32) / 255.0
    bitmap.flags.writeable = False
    return bitmap


def _draw_text(image: np.ndarray, lines: list[str], *, right: bool = False, bottom: bool = False) -> None:
    """Draw `lines` in white on a translucent dark box in a corner of `image` (in place)."""
    if not lines:
        return
    h, w = image.shape[:2]
    px = max(8, h // 28)
    bitmaps = [_line_bitmap(line, px) for line in lines]
    pad, gap = max(2, px // 3), max(1, px // 4)
    box_w = min(w, max(b.shape[1] for b in bitmaps) + 2 * pad)
    box_h = min(h, sum(b.shape[0] for b in bitmaps) + gap * (len(bitmaps) - 1) + 2 * pad)
    x0 = w - box_w if right else 0
    y0 = h - box_h if bottom else 0
    region = image[y0 : y0 + box_h, x0 : x0 + box_w].astype(np.float32)
    region *= 0.45  # darken behind the text
    y = pad
    for alpha in bitmaps:
        bh, bw = min(alpha.shape[0], box_h - y), min(alpha.shape[1], box_w - pad)
        if bh <= 0 or bw <= 0:
            break
        a = alpha[:bh, :bw, None]
        patch = region[y : y + bh, pad : pad + bw]
        region[y : y + bh, pad : pad + bw] = patch * (1.0 - a) + 255.0 * a
        y += alpha.shape[0] + gap
    image[y0 : y0 + box_h, x0 : x0 + box_w] = region.astype(np.uint8)


def _phase_of(profile: Target | None, t: float):
    """`profile.phase(t)` (1..7), or None without a target, for one without phases (a spline
    gait, an excitation) or outside its range."""
    if profile is None:
        return None
    try:
        return int(profile.phase(t))
    except ValueError:
        return None


# --- one view of one trajectory ---------------------------------------------------------
class TrajectoryRenderer:
    """Draws a recorded `Trajectory` through one of the scene's cameras.

    Args:
        trajectory: the record to show (any engine); its params and system pick the model.
        width, height: image size [px], positive and even.
        camera: "track" (follows the base) or "side" (fixed). The cameras are framed for
            4:3; an image narrower than that (a panel of the side-by-side composite) gets a
            wider vertical field of view, so it still shows the whole swing across.
        trace: draw the base's path so far on the floor.
        overlay: draw time, phase (with `profile`) and distance travelled.
        profile: optional `pd_mujoco.targets.target.Target`; its `phase(t)` (1..7) is
            overlaid where it has phases.
        label: optional text for the bottom-right corner (e.g. the system's name).
        shadows: render shadow maps (the scene's light casts them; on a CPU-only Mesa
            they cost most of a frame's time).

    `frame(t)` returns an (height, width, 3) uint8 RGB image of the robot at time t [s]
    (interpolated linearly in the record; clamped to its ends). Use as a context manager,
    or call `close()`, to hand the OpenGL renderer back: it is kept (`pd_mujoco.viz._gl`,
    at most `KEEP_IDLE`) for the next one of the same parameters, system, size and camera,
    which then starts without the 0.3-0.4 s of making a renderer and compiling its shaders.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        *,
        width: int = 640,
        height: int = 480,
        camera: str = "track",
        trace: bool = True,
        overlay: bool = True,
        profile: Target | None = None,
        label: str | None = None,
        shadows: bool = True,
    ):
        if not isinstance(trajectory, Trajectory) or len(trajectory) == 0:
            raise ValueError("trajectory must be a non-empty pd_mujoco.trajectory.Trajectory")
        if profile is not None:
            check_target(profile, "profile")
        self.width, self.height = _check_size("width", width), _check_size("height", height)
        self.camera = _check_camera(camera)
        self.trajectory = trajectory
        self.trace, self.overlay, self.profile, self.label, self.shadows = trace, overlay, profile, label, shadows
        # the least and greatest x up to each record row [m] (the trace's ends)
        self._x_low, self._x_high = np.minimum.accumulate(trajectory.x), np.maximum.accumulate(trajectory.x)
        self._key = (trajectory.params, trajectory.system, self.width, self.height, camera)
        model, self._renderer = _gl.lend_renderer(self._key, self._make_renderer)
        self.model = model
        self.data = mujoco.MjData(model)
        self._z = float(model.key_qpos[model.key("initial").id][Robot.QPOS_Z])
        self._camera_id = model.camera(camera).id

    def _make_renderer(self) -> tuple[mujoco.MjModel, mujoco.Renderer]:
        """The scene's model, framed for this image, and an off-screen renderer of its size
        (its buffer exactly the image: the scene's 1920x1080 cost 5-10 % more per frame)."""
        model = build_model(self.trajectory.params, self.trajectory.system)
        model.vis.global_.offwidth, model.vis.global_.offheight = self.width, self.height
        model.vis.quality.shadowsize = min(int(model.vis.quality.shadowsize), _SHADOW_SIZE)
        cam = model.camera(self.camera).id
        aspect = self.width / self.height
        if aspect < _FRAMED_ASPECT:  # MuJoCo's fovy is vertical: keep the 4:3 horizontal field
            half = math.radians(float(model.cam_fovy[cam])) / 2
            model.cam_fovy[cam] = math.degrees(2 * math.atan(math.tan(half) * _FRAMED_ASPECT / aspect))
        return model, _gl.offscreen_renderer(model, self.height, self.width)

    def close(self) -> None:
        """Hand the renderer back: kept for the next `TrajectoryRenderer` of the same run
        parameters, system, size and camera (`pd_mujoco.viz._gl.lend_renderer`)."""
        if self._renderer is not None:
            _gl.keep_renderer(self._key, self.model, self._renderer)
            self._renderer = None

    def __enter__(self) -> TrajectoryRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _pose(self, t: float) -> None:
        tr = self.trajectory
        qpos = self.data.qpos
        qpos[Robot.QPOS_X] = np.interp(t, tr.t, tr.x)
        qpos[Robot.QPOS_Z] = self._z
        qpos[Robot.QPOS_THETA] = np.interp(t, tr.t, tr.theta)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def _scene(self, t: float, trace: bool) -> mujoco.MjvScene:
        self._pose(t)
        self._renderer.update_scene(self.data, self._camera_id)
        scene = self._renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(self.shadows)
        if trace:
            self._add_trace(scene, t)
        return scene

    def _add_trace(self, scene: mujoco.MjvScene, t: float) -> None:
        """The base's path up to t: it runs along one line (x), so the path is the one
        segment from the least to the greatest x reached so far (the record's samples up
        to t and the interpolated x at t, which `_pose` has set)."""
        tr = self.trajectory
        if t <= float(tr.t[0]) or scene.ngeom >= scene.maxgeom:
            return
        k = int(np.searchsorted(tr.t, t, side="right"))
        x_t = float(self.data.qpos[Robot.QPOS_X])  # posed at t by _pose
        a, b = min(float(self._x_low[k - 1]), x_t), max(float(self._x_high[k - 1]), x_t)
        if b == a:
            return  # a standing base: no segment (a zero-length connector has no axis)
        geom = scene.geoms[scene.ngeom]
        rgba = np.array(_TRACE_RGBA, dtype=np.float32)
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(
            geom,
            mujoco.mjtGeom.mjGEOM_LINE,
            _TRACE_WIDTH_PX,
            np.array([a, _TRACE_Y, _TRACE_Z]),
            np.array([b, _TRACE_Y, _TRACE_Z]),
        )
        scene.ngeom += 1

    def frame(self, t: float) -> np.ndarray:
        """(height, width, 3) uint8 RGB image at time t [s], overlays drawn."""
        self._scene(t, self.trace)
        image = self._renderer.render()  # a new array each call
        if self.overlay:
            tr = self.trajectory
            distance_cm = 100.0 * (float(self.data.qpos[Robot.QPOS_X]) - float(tr.x[0]))  # posed at t
            lines = [f"t = {t:6.2f} s"]
            phase = _phase_of(self.profile, t)
            if phase is not None:
                lines.append(f"phase {PHASES[phase - 1]}")
            lines.append(f"x = {distance_cm:+6.2f} cm")
            _draw_text(image, lines)
        if self.label:
            _draw_text(image, [self.label], right=True, bottom=True)  # clear of the overlay
        return image

    def segmentation(self, t: float) -> np.ndarray:
        """(height, width) int array: the model geom id seen at each pixel at time t, -1 for none.

        The path trace (a decoration, not a model geom) is left out.
        """
        self._scene(t, trace=False)
        self._renderer.enable_segmentation_rendering()
        try:
            seg = self._renderer.render()
        finally:
            self._renderer.disable_segmentation_rendering()
        ids = seg[..., 0].copy()
        ids[seg[..., 1] != int(mujoco.mjtObj.mjOBJ_GEOM)] = -1
        return ids


def render_frames(trajectory: Trajectory, *, fps: float = 30, **view: Any) -> np.ndarray:
    """All frames of a run, (n, height, width, 3) uint8, n = floor(duration * fps) + 1.

    `view` is passed to `TrajectoryRenderer` (width, height, camera, trace, overlay, ...).
    """
    times = frame_times(trajectory.duration, fps, float(trajectory.t[0]))
    with TrajectoryRenderer(trajectory, **view) as r:
        return np.stack([r.frame(t) for t in times])
