"""Preview video: H.264 in MP4 that browsers play, and the composition overlays on the frames."""

from __future__ import annotations

import subprocess

import imageio_ffmpeg
import numpy as np
import pytest

from runtime import optics
from runtime.frame import CameraFrame
from runtime.report.video import GOAL_RGB, KeyFrames, ViewAt, VideoWriter, annotate
from tests.plans import cowboy_shot_plan
from tests.runtime.report.helpers import actor, vehicle


def _probe(path) -> str:
    proc = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), '-hide_banner', '-i', str(path)],
                          capture_output=True, text=True)
    return proc.stderr


def test_video_is_h264_yuv420p_with_the_frames_written(tmp_path):
    path = tmp_path / 'clip.mp4'
    with VideoWriter(path, 161, 91, fps=10.0) as vw:  # odd sizes are cropped to even
        for k in range(12):
            vw.write(np.full((91, 161, 3), 20 * k, np.uint8))
    info = _probe(path)
    assert 'Video: h264' in info
    assert 'yuv420p' in info
    assert '160x90' in info
    assert 'Duration: 00:00:01.20' in info


def test_video_moov_atom_is_at_the_front_for_streaming(tmp_path):
    path = tmp_path / 'clip.mp4'
    with VideoWriter(path, 64, 48, fps=5.0) as vw:
        for _ in range(5):
            vw.write(np.zeros((48, 64, 3), np.uint8))
    data = path.read_bytes()
    assert 0 < data.find(b'moov') < data.find(b'mdat')


def _view(veh=None) -> ViewAt:
    plan = cowboy_shot_plan()
    veh = veh or vehicle()
    K = optics.calibration_matrix(plan.camera, veh.focal_length_m)
    frame = CameraFrame(0.0, 'cine', np.zeros((540, 960, 3), np.uint8), None, K, veh.R_wc, veh.p_world)
    return ViewAt(0.0, 'cowboy-shot', frame, veh, (actor(),))


def test_goal_points_are_drawn_as_crosses_at_the_desired_pixels():
    img = annotate(cowboy_shot_plan(), _view())
    # The cowboy plan wants the nose at (480, 180) and the hips at (480, 360); a cross arm
    # 6 px to the side of each goal is painted in the goal colour.
    assert tuple(img[180, 486]) == GOAL_RGB
    assert tuple(img[360, 474]) == GOAL_RGB


def test_target_box_is_drawn_around_the_projected_target():
    img = annotate(cowboy_shot_plan(), _view())
    # The person's box is 0.5 m wide and 1.8 m high; its near face is 9.75 m away, so its
    # edges are at u = 480 ± 1414.14·0.25/9.75 = 480 ± 36.3 px and v = 270 ± 1414.14·0.9/9.75
    # = 270 ± 130.5 px, drawn 2 px thick in the person's red (220, 40, 40).
    row, col = img[270].astype(int), img[:, 480].astype(int)
    red_u = np.flatnonzero((row[:, 0] == 220) & (row[:, 1] == 40))
    red_v = np.flatnonzero((col[:, 0] == 220) & (col[:, 1] == 40))
    assert abs(red_u.mean() - 480.0) < 1.0
    assert abs(red_u.max() - (480.0 + 36.3)) <= 1.5
    assert abs(red_v.min() - (270.0 - 130.5)) <= 1.5
    assert abs(red_v.max() - (270.0 + 130.5)) <= 1.5


def test_caption_shows_focal_length_focus_and_aperture():
    # The caption bar darkens the bottom rows; text pixels are white.
    img = annotate(cowboy_shot_plan(), _view())
    assert (img[520:540, :, :] == 255).any()
    assert not (img[400:500, 10:20] == 255).any()


def test_key_frames_are_saved_once_per_fraction_of_each_sequence(tmp_path):
    plan = cowboy_shot_plan(duration_s=10.0)
    keys = KeyFrames(plan, tmp_path)
    for k in range(101):
        keys.offer(0.1 * k, np.zeros((8, 8, 3), np.uint8))
    times = [t for _, t, _ in keys.paths]
    assert times == pytest.approx([0.5, 5.0, 9.5])
    assert all(p.exists() for _, _, p in keys.paths)
