"""Body models: the box and ρ a target would show, used to correct measurements to its centre."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from runtime.optics import pinhole_matrix
from runtime.perception import SimColorDetector, body_points, expected_view, measure
from runtime.state import camera_rotation, yaw_rotation
from tests.plans import person
from tests.runtime.perception.synthetic import Body, render

K = pinhole_matrix(640, 360, 1.5184)


def _crate():
    """A 1 m cube of a class without a body model: its body is its whole box."""
    return replace(person('crate'), cls='box', height_m=1.0, width_m=1.0, heading_rad=0.0)


def _looking_north(cam):
    return camera_rotation(math.pi / 2, 0.0)


def test_body_of_an_unmodelled_class_is_its_box():
    pts = body_points(_crate())
    np.testing.assert_allclose(pts.min(axis=0), [-0.5, -0.5, -0.5])
    np.testing.assert_allclose(pts.max(axis=0), [0.5, 0.5, 0.5])


def test_box_seen_face_on_shows_its_face_half_a_width_in_front_of_the_centre():
    cam = np.array([0.0, -10.0, 0.0])
    ev = expected_view(_crate(), np.zeros(3), yaw_rotation(-math.pi / 2), K, cam, _looking_north(cam), 640, 360)
    assert ev is not None
    assert ev.centre_depth_m == pytest.approx(10.0)
    assert ev.rho_m == pytest.approx(9.5)
    assert (ev.box_u_px, ev.box_v_px) == pytest.approx((ev.centre_u_px, ev.centre_v_px), abs=1e-6)


def test_person_seen_from_the_front_shows_a_surface_six_to_eight_centimetres_in_front():
    # Legs 0.12 W and torso 0.14 W deep from the centre plane, W = 0.5 m.
    cam = np.array([0.0, -10.0, 0.9])
    ev = expected_view(person(), np.array([0.0, 0.0, 0.9]), yaw_rotation(-math.pi / 2), K, cam,
                       _looking_north(cam), 640, 360)
    assert ev is not None
    assert 0.06 <= ev.centre_depth_m - ev.rho_m <= 0.08


def test_body_behind_the_camera_shows_nothing():
    cam = np.array([0.0, 10.0, 0.0])
    assert expected_view(_crate(), np.zeros(3), np.eye(3), K, cam, _looking_north(cam), 640, 360) is None


def test_measurement_of_a_person_cut_by_the_top_border_finds_the_hidden_centre():
    # 1.5 m away, the camera 0.5 m above the ground sees heights -0.3..1.3 m: the head and
    # shoulders are cut, the box centre is at 0.65 m instead of the centre's 0.9 m.
    cam = np.array([0.0, -1.5, 0.5])
    R = _looking_north(cam)
    frame = render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, R, depth_noise_m=0.0)
    (det,) = SimColorDetector([person()]).detect(frame)
    assert det.v_min_px == 0.0
    m = measure(frame, det, person(), R_wt=yaw_rotation(-math.pi / 2))
    assert m is not None
    assert np.linalg.norm(m.p_world - [0.0, 0.0, 0.9]) < 0.08
