"""Preview video (H.264 MP4) and key frames of the cine camera with composition overlays.

OpenCV's own writer cannot encode H.264 here, so raw RGB frames are piped into the ffmpeg
that the imageio-ffmpeg package bundles (yuv420p, even size, +faststart: browsers play it).
Overlays: rule-of-thirds grid, desired goal points (crosses), actual projected points
(circles, joined to their goal), target boxes in the class colour, and a caption.
"""

from __future__ import annotations

import math
import re
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from runtime import optics
from runtime.classes import CLASS_COLORS_RGB
from runtime.frame import CameraFrame
from runtime.report.errors import ReportError
from runtime.state import TargetState, VehicleState
from runtime.tick import Tick
from shotlang.expr import Env, evaluate
from shotlang.plan import Plan, Segment

Image = NDArray[np.uint8]

GOAL_RGB = (255, 220, 0)
ACTUAL_RGB = (0, 255, 120)
GRID_RGB = (255, 255, 255)


class FrameView(Protocol):
    """Anything that carries a frame and the truth at its time (ViewAt, runtime.loop.FrameEvent)."""

    @property
    def t_s(self) -> float: ...
    @property
    def segment(self) -> str: ...
    @property
    def frame(self) -> CameraFrame: ...
    @property
    def vehicle(self) -> VehicleState: ...
    @property
    def targets(self) -> tuple[TargetState, ...]: ...


@dataclass(frozen=True)
class ViewAt:
    """What one annotated frame shows: the image and the truth at its time."""

    t_s: float
    segment: str
    frame: CameraFrame
    vehicle: VehicleState
    targets: tuple[TargetState, ...]


def _box_corners(state: TargetState, height_m: float, width_m: float) -> NDArray[np.float64]:
    """The 8 corners (world, m) of a target's box (width along x and y of its frame)."""
    hx, hz = 0.5 * width_m, 0.5 * height_m
    local = np.array([[sx * hx, sy * hx, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return np.asarray(state.p_world, dtype=float) + local @ np.asarray(state.R_wt, dtype=float).T


def _draw_thirds(img: Image) -> None:
    h, w = img.shape[:2]
    overlay = img.copy()
    for k in (1, 2):
        cv2.line(overlay, (w * k // 3, 0), (w * k // 3, h - 1), GRID_RGB, 1, cv2.LINE_AA)
        cv2.line(overlay, (0, h * k // 3), (w - 1, h * k // 3), GRID_RGB, 1, cv2.LINE_AA)
    cv2.addWeighted(overlay, 0.45, img, 0.55, 0.0, dst=img)


def _pt(u: float, v: float) -> tuple[int, int] | None:
    if not (math.isfinite(u) and math.isfinite(v)) or abs(u) > 1e5 or abs(v) > 1e5:
        return None
    return int(round(u)), int(round(v))


def _caption(img: Image, text: str) -> None:
    h, w = img.shape[:2]
    scale = max(0.4, w / 1600.0)
    bar = int(28 * scale / 0.6)
    img[h - bar:, :] = (img[h - bar:, :].astype(np.uint16) * 2 // 7).astype(np.uint8)
    cv2.putText(img, text, (8, h - bar // 3), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA)


def annotate(plan: Plan, view: FrameView) -> Image:
    """The cine frame with thirds, goal points, projected points, target boxes and a caption (RGB)."""
    img = np.ascontiguousarray(view.frame.rgb.copy())
    h, w = img.shape[:2]
    seg: Segment = plan.segment_at(view.t_s)
    for candidate in plan.segments:
        if candidate.name == view.segment:
            seg = candidate
    sx, sy = w / plan.camera.image_width_px, h / plan.camera.image_height_px
    fr = view.frame
    targets = {s.name: s for s in view.targets}
    p_cam = np.asarray(fr.p_world, dtype=float)
    dist = {n: float(np.linalg.norm(np.asarray(s.p_world) - p_cam)) for n, s in targets.items()}
    env = Env(variables=seg.variables(view.t_s), distance=lambda n: dist.get(n, math.nan))
    _draw_thirds(img)
    for spec in plan.targets:
        if spec.name not in targets:
            continue
        u, v, z = optics.project(_box_corners(targets[spec.name], spec.height_m, spec.width_m), p_cam, fr.R_wc, fr.K)
        if np.all(z > 0):
            a, b = _pt(float(np.min(u)), float(np.min(v))), _pt(float(np.max(u)), float(np.max(v)))
            if a and b:
                color = CLASS_COLORS_RGB.get(spec.cls, (255, 255, 255))
                cv2.rectangle(img, a, b, color, max(1, w // 480), cv2.LINE_AA)
                cv2.putText(img, spec.name, (a[0], max(12, a[1] - 4)), cv2.FONT_HERSHEY_SIMPLEX, 0.45, color, 1,
                            cv2.LINE_AA)
    marker = max(10, w // 48)
    for ft in seg.frame:
        goal = _pt(float(evaluate(ft.u_px, env)) * sx, float(evaluate(ft.v_px, env)) * sy)
        if goal:
            cv2.drawMarker(img, goal, GOAL_RGB, cv2.MARKER_CROSS, marker, 2, cv2.LINE_AA)
        if ft.target not in targets:
            continue
        s = targets[ft.target]
        p_pt = np.asarray(s.p_world) + np.asarray(s.R_wt) @ np.asarray(plan.target(ft.target).points[ft.point])
        u, v, z = optics.project(p_pt, p_cam, fr.R_wc, fr.K)
        act = _pt(float(u), float(v)) if float(z) > 0 else None
        if act:
            cv2.circle(img, act, max(3, marker // 3), ACTUAL_RGB, 2, cv2.LINE_AA)
            if goal:
                cv2.line(img, act, goal, ACTUAL_RGB, 1, cv2.LINE_AA)
    veh = view.vehicle
    _caption(img, f'{view.segment}   t {view.t_s:5.1f} s   f {veh.focal_length_m * 1e3:5.1f} mm   '
                  f'F {veh.focus_distance_m:6.1f} m   f/{veh.aperture_fnum:.1f}')
    return img


def _even(n: int) -> int:
    return n - (n % 2)


class VideoWriter:
    """Streams RGB frames into an H.264 MP4 through the bundled ffmpeg."""

    def __init__(self, path: Path, width_px: int, height_px: int, fps: float) -> None:
        import imageio_ffmpeg

        self.path = Path(path)
        self.size = (_even(width_px), _even(height_px))
        self.frames = 0
        cmd = [imageio_ffmpeg.get_ffmpeg_exe(), '-y', '-loglevel', 'error',
               '-f', 'rawvideo', '-pix_fmt', 'rgb24', '-s', f'{self.size[0]}x{self.size[1]}', '-r', f'{fps:g}',
               '-i', '-', '-an', '-c:v', 'libx264', '-preset', 'veryfast', '-crf', '23',
               '-pix_fmt', 'yuv420p', '-movflags', '+faststart', str(self.path)]
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def write(self, rgb: Image) -> None:
        """Append one RGB frame (resized to the video size when it differs)."""
        if (rgb.shape[1], rgb.shape[0]) != self.size:
            rgb = np.asarray(cv2.resize(rgb, self.size, interpolation=cv2.INTER_AREA), dtype=np.uint8)
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(np.ascontiguousarray(rgb, dtype=np.uint8).tobytes())
        except BrokenPipeError:
            self.close()
        self.frames += 1

    def close(self) -> Path:
        """Finish the file; raises ReportError when ffmpeg failed."""
        if self._proc.stdin is not None and not self._proc.stdin.closed:
            self._proc.stdin.close()
        rc = self._proc.wait()
        err = self._proc.stderr.read().decode(errors='replace') if self._proc.stderr else ''
        if rc != 0:
            last = err.strip().splitlines()[-1] if err.strip() else 'no message'
            msg = f'ffmpeg could not write {self.path.name}: {last}'
            raise ReportError(msg)
        return self.path

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def _slug(text: str) -> str:
    return re.sub(r'[^A-Za-z0-9_-]+', '-', text).strip('-') or 'sequence'


class KeyFrames:
    """Keeps a few annotated frames per sequence (at 5 %, 50 % and 95 % of it) as PNG files."""

    FRACTIONS = (0.05, 0.5, 0.95)

    def __init__(self, plan: Plan, out_dir: Path) -> None:
        self.out_dir = Path(out_dir)
        self._due = sorted((s.t0_s + f * s.duration_s, i, s.name) for i, s in enumerate(plan.segments)
                           for f in self.FRACTIONS)
        self.paths: list[tuple[str, float, Path]] = []

    def offer(self, t_s: float, img: Image) -> None:
        """Save ``img`` when a key-frame time has been reached (the first frame at or after it)."""
        saved = False
        while self._due and t_s + 1e-9 >= self._due[0][0]:
            _, i, name = self._due.pop(0)
            if saved:
                continue
            path = self.out_dir / f'keyframe_{i + 1:02d}_{_slug(name)}_{t_s:06.1f}s.png'
            cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
            self.paths.append((name, t_s, path))
            saved = True


class PreviewRecorder:
    """An ``on_frame`` callback of the loop: annotates each cine frame into the video and key frames."""

    def __init__(self, plan: Plan, out_dir: Path, fps: float, video: bool = True) -> None:
        self.plan = plan
        self.fps = fps
        self.out_dir = Path(out_dir)
        self.video_path = self.out_dir / 'preview.mp4'
        self.keyframes = KeyFrames(plan, self.out_dir)
        self._video = video
        self._writer: VideoWriter | None = None
        self._closed = False

    def __call__(self, event: FrameView) -> None:
        """Annotate and record one frame (anything with the fields of :class:`ViewAt`)."""
        img = annotate(self.plan, event)
        if self._video:
            if self._writer is None:
                self._writer = VideoWriter(self.video_path, img.shape[1], img.shape[0], self.fps)
            self._writer.write(img)
        self.keyframes.offer(event.t_s, img)

    def close(self) -> Path | None:
        """Finish the video; returns its path, or None when no frame was written."""
        if self._writer is None:
            return self.video_path if self._closed else None
        writer, self._writer = self._writer, None
        self._closed = True
        writer.close()
        return self.video_path


def write_video_from_ticks(plan: Plan, ticks: Sequence[Tick], out_dir: Path,
                           video: bool = True) -> PreviewRecorder:
    """Preview video and key frames from ticks that carry cine frames (replay of a bag)."""
    rec = PreviewRecorder(plan, out_dir, fps=1.0 / plan.controller.dt_s, video=video)
    for tk in ticks:
        if tk.cine_frame is None:
            continue
        targets = tk.targets_true or tk.targets_est
        rec(ViewAt(tk.t_s, tk.segment, tk.cine_frame, tk.vehicle, targets))
    rec.close()
    return rec
