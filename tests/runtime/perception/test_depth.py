"""Depth of a detection (paper eq. depth) and its back-projection to the target's centre."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from runtime.frame import CameraFrame, Detection
from runtime.optics import calibration_matrix, project
from runtime.state import yaw_rotation
from runtime.perception import DepthSettings, SimColorDetector, box_depth_m, measure, target_pixel
from tests.plans import person, sim_camera
from tests.runtime.perception.synthetic import Body, look_at, render


def _det(u0, v0, u1, v1, cls='person'):
    return Detection(cls, 0.9, u0, v0, u1, v1)


def test_box_depth_is_the_median_of_row_minima():
    depth = np.array([[5.0, 9.0, 9.0],
                      [9.0, 6.0, 9.0],
                      [9.0, 9.0, 7.0],
                      [8.0, 9.0, 9.0],
                      [20.0, 4.0, 30.0]], dtype=np.float32)
    # Row minima 5, 6, 7, 8, 4 → median 6.
    assert box_depth_m(depth, _det(0, 0, 3, 5), 0.3, 60.0) == pytest.approx(6.0)


def test_box_depth_ignores_zero_nan_and_out_of_range_readings():
    depth = np.array([[0.0, 5.0],
                      [np.nan, 6.0],
                      [0.1, 7.0],
                      [80.0, 8.0]], dtype=np.float32)
    # Valid minima per row: 5, 6, 7, 8 (0, NaN, 0.1 < 0.3 m and 80 > 60 m dropped) → 6.5.
    assert box_depth_m(depth, _det(0, 0, 2, 4), 0.3, 60.0) == pytest.approx(6.5)


def test_box_depth_without_enough_valid_rows_is_none():
    depth = np.zeros((6, 4), dtype=np.float32)
    depth[0, 0] = 5.0
    depth[1, 1] = 5.0
    assert box_depth_m(depth, _det(0, 0, 4, 6), 0.3, 60.0, min_valid_rows=3) is None


def test_box_depth_of_noisy_readings_is_biased_low_unless_corrected_for_the_noise():
    rng = np.random.default_rng(3)
    depth = (5.0 + rng.normal(0.0, 0.04, (40, 50))).astype(np.float32)
    det = _det(0, 0, 50, 40)
    # The minimum of 50 readings of σ = 0.04 m lies about 2.25 σ = 9 cm low.
    assert box_depth_m(depth, det, 0.3, 60.0) == pytest.approx(4.91, abs=0.02)
    assert box_depth_m(depth, det, 0.3, 60.0, noise_std_m=0.04) == pytest.approx(5.0, abs=0.02)


def test_box_depth_clips_the_box_to_the_image():
    depth = np.full((4, 4), 3.0, dtype=np.float32)
    assert box_depth_m(depth, _det(-10, -10, 50, 50), 0.3, 60.0) == pytest.approx(3.0)


def test_measured_centre_of_a_rendered_person_is_within_ten_centimetres():
    cam = np.array([1.0, -10.0, 2.0])
    R = look_at(cam, [0.0, 0.0, 0.9])
    frame = render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, R, depth_noise_m=0.04)
    u, v, z = project(np.array([0.0, 0.0, 0.9]), cam, R, frame.K)
    hw, hh = 0.5 * frame.K[0, 0] * 0.5 / z, 0.5 * frame.K[1, 1] * 1.8 / z
    m = measure(frame, _det(u - hw, v - hh, u + hw, v + hh), person())
    assert m is not None
    assert np.linalg.norm(m.p_world - [0.0, 0.0, 0.9]) < 0.10


def test_measurement_uses_the_k_of_the_camera_that_took_the_frame():
    # The same person seen by the cine camera at 35 mm and at 100 mm lands on different
    # pixels but at the same world position.
    cam = np.array([0.0, -12.0, 0.9])
    R = look_at(cam, [0.0, 0.0, 0.9])
    out = []
    for f in (0.035, 0.100):
        K = calibration_matrix(sim_camera(), f)
        frame = render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, R, width_px=960, height_px=540, K=K,
                       depth_noise_m=0.0, camera='cine')
        u, v, z = project(np.array([0.0, 0.0, 0.9]), cam, R, K)
        hw, hh = 0.5 * K[0, 0] * 0.5 / z, 0.5 * K[1, 1] * 1.8 / z
        m = measure(frame, Detection('person', 1.0, u - hw, v - hh, u + hw, v + hh, 'cine'), person())
        assert m is not None
        out.append(m.p_world)
    np.testing.assert_allclose(out[0], [0.0, 0.0, 0.9], atol=0.05)
    np.testing.assert_allclose(out[1], out[0], atol=0.05)


def test_target_pixel_of_a_box_cut_by_the_top_border_comes_from_its_bottom_edge():
    K = np.array([[400.0, 0.0, 320.0], [0.0, 400.0, 180.0], [0.0, 0.0, 1.0]])
    # At 4 m a 1.8 m person is 180 px tall; only its lower 100 px are in the image.
    u, v = target_pixel(_det(300.0, 0.0, 350.0, 100.0), person(), K, 4.0, 640, 360)
    assert u == pytest.approx(325.0)
    assert v == pytest.approx(10.0)


def test_target_pixel_of_a_whole_box_is_its_centre():
    K = np.array([[400.0, 0.0, 320.0], [0.0, 400.0, 180.0], [0.0, 0.0, 1.0]])
    assert target_pixel(_det(300.0, 90.0, 350.0, 270.0), person(), K, 4.0, 640, 360) == (325.0, 180.0)


def test_measurement_covariance_is_long_along_the_viewing_ray():
    cam = np.array([0.0, -10.0, 0.9])
    frame = render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, look_at(cam, [0, 0, 0.9]))
    u, v, z = project(np.array([0.0, 0.0, 0.9]), cam, frame.R_wc, frame.K)
    hw, hh = 0.5 * frame.K[0, 0] * 0.5 / z, 0.5 * frame.K[1, 1] * 1.8 / z
    m = measure(frame, _det(u - hw, v - hh, u + hw, v + hh), person(), DepthSettings())
    assert m is not None
    # The camera looks north: the most uncertain direction is the ray, world y.
    w, vecs = np.linalg.eigh(m.covariance_world)
    assert abs(vecs[1, np.argmax(w)]) > 0.99


def test_frame_without_depth_ranges_the_target_by_its_apparent_height():
    cam = np.array([0.0, -10.0, 2.0])
    frame = replace(render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, look_at(cam, [0, 0, 0.9])), depth_m=None)
    (det,) = SimColorDetector([person()]).detect(frame)
    m = measure(frame, det, person(), R_wt=yaw_rotation(-math.pi / 2))
    assert m is not None and math.isnan(m.depth_m)
    assert np.linalg.norm(m.p_world - [0.0, 0.0, 0.9]) < 0.3
    # 15 % of 10 m along the ray (the size is a weaker cue than depth).
    assert math.sqrt(m.covariance_world[1, 1]) > 1.0


def test_range_from_size_can_be_turned_off():
    cam = np.array([0.0, -10.0, 2.0])
    frame = replace(render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, look_at(cam, [0, 0, 0.9])), depth_m=None)
    (det,) = SimColorDetector([person()]).detect(frame)
    assert measure(frame, det, person(), DepthSettings(range_from_size=False)) is None


def test_a_box_cut_by_the_border_without_depth_gives_no_measurement():
    frame = CameraFrame(0.0, 'cine', np.zeros((10, 10, 3), np.uint8), None, np.eye(3), np.eye(3), np.zeros(3))
    assert measure(frame, _det(0, 0, 5, 5), person()) is None
