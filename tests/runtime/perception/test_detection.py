"""Detectors: the simulator's colour detector on synthetic RGB-D frames, OpenCV's HOG people detector."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from runtime.frame import CameraFrame
from runtime.optics import project
from runtime.perception import (
    DetectorUnavailableError,
    HogPersonDetector,
    PerceptionError,
    SimColorDetector,
    canonical_class,
    make_detector,
)
from tests.plans import cowboy_shot_plan, person
from tests.runtime.perception.synthetic import Body, look_at, render

CAM = np.array([0.0, -10.0, 2.0])

#: OpenCV 5 moved HOG out of the main wheel: it needs opencv-contrib-python-headless.
requires_hog = pytest.mark.skipif(not hasattr(cv2, 'HOGDescriptor'),
                                  reason='this OpenCV build has no HOGDescriptor (opencv-contrib-python-headless has)')
ACTOR = Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)


def _expected_box(frame):
    """Pixel box of the rendered person (1.8 × 0.5 m at its centre's depth)."""
    u, v, z = project(np.array(ACTOR.center_world), CAM, frame.R_wc, frame.K)
    hw, hh = 0.5 * frame.K[0, 0] * 0.5 / z, 0.5 * frame.K[1, 1] * 1.8 / z
    return u - hw, v - hh, u + hw, v + hh


def _frame(**kw):
    return render([ACTOR], CAM, look_at(CAM, ACTOR.center_world), **kw)


@pytest.mark.parametrize('exposure, blur_px', [(1.0, 0.0), (0.3, 0.0), (2.5, 0.0), (1.0, 4.0), (0.3, 4.0), (2.5, 4.0)])
def test_sim_detector_finds_the_person_in_normal_dark_bright_and_blurred_frames(exposure, blur_px):
    frame = _frame(exposure=exposure, blur_sigma_px=blur_px)
    (det,) = SimColorDetector([person()]).detect(frame)
    assert det.cls == 'person'
    box = np.array([det.u_min_px, det.v_min_px, det.u_max_px, det.v_max_px])
    # Within 4 px of the true box (a 0.5 × 1.8 m person is 17 × 61 px at 10 m).
    np.testing.assert_allclose(box, _expected_box(frame), atol=4.0)


def test_sim_detector_reports_only_the_scripted_classes():
    frame = render([ACTOR, Body('car', (3.0, 2.0, 0.75), 1.5, 1.8)], CAM, look_at(CAM, ACTOR.center_world))
    assert [d.cls for d in SimColorDetector([person()]).detect(frame)] == ['person']
    car = replace(person('car'), cls='car', height_m=1.5, width_m=4.0)
    assert sorted(d.cls for d in SimColorDetector([person(), car]).detect(frame)) == ['car', 'person']


def test_sim_detector_rejects_a_patch_of_the_class_colour_far_larger_than_the_target():
    # Ground painted in the person's red: a blob of the right colour, hundreds of metres wide.
    frame = render([], CAM, look_at(CAM, ACTOR.center_world), ground_rgb=(220, 40, 40))
    assert SimColorDetector([person()]).detect(frame) == []


def test_sim_detector_rejects_a_class_the_simulator_does_not_paint():
    with pytest.raises(PerceptionError, match="paints no class 'dragon'"):
        SimColorDetector([replace(person(), cls='dragon')])


def _silhouette(scale=1.0, size=(360, 640)):
    """A dark pedestrian figure (head, torso, arms, legs) 230·scale px tall on a light background."""
    img = np.full(size + (3,), 200, np.uint8)
    c = (60, 50, 50)

    def p(x, y):
        return int(300 + scale * x), int(70 + scale * y)

    cv2.circle(img, p(0, 0), int(14 * scale), c, -1)
    cv2.ellipse(img, p(0, 60), (int(24 * scale), int(45 * scale)), 0, 0, 360, c, -1)
    for sx in (-1, 1):
        cv2.line(img, p(10 * sx, 100), p(18 * sx, 200), c, max(1, int(14 * scale)))
        cv2.line(img, p(22 * sx, 25), p(32 * sx, 105), c, max(1, int(10 * scale)))
    return CameraFrame(0.0, 'perception', img, None, np.eye(3), np.eye(3), np.zeros(3))


@requires_hog
def test_hog_finds_a_pedestrian_figure_around_its_body():
    (det,) = HogPersonDetector().detect(_silhouette())
    assert det.cls == 'person' and det.score > 0.5
    # The figure spans u 268..332, v 56..270 px.
    assert det.u_min_px < 268 and det.u_max_px > 332 and det.v_min_px < 56 and det.v_max_px > 270


@requires_hog
def test_hog_finds_nothing_in_a_blank_image():
    blank = CameraFrame(0.0, 'perception', np.full((360, 640, 3), 200, np.uint8), None, np.eye(3), np.eye(3),
                        np.zeros(3))
    assert HogPersonDetector().detect(blank) == []


@requires_hog
def test_hog_upscale_finds_a_small_figure_and_reports_image_pixels():
    small = _silhouette(scale=0.35)  # 80 px tall: too small for HOG's 64 × 128 px window
    assert HogPersonDetector().detect(small) == []
    (det,) = HogPersonDetector(upscale=2.5).detect(small)
    # The figure spans u 287..313, v 65..142 px of the original image (720..790 upscaled).
    assert det.u_min_px < 287 and det.u_max_px > 313 and det.v_min_px < 65 and det.v_max_px > 142
    assert det.u_max_px < 400


def test_hog_without_the_opencv_module_says_what_to_install(monkeypatch):
    monkeypatch.delattr(cv2, 'HOGDescriptor', raising=False)
    with pytest.raises(DetectorUnavailableError, match='install opencv-contrib-python-headless'):
        HogPersonDetector()


def test_make_detector_refuses_hog_for_a_script_without_persons():
    plan = replace(cowboy_shot_plan(), targets=(replace(person(), cls='car'),))
    with pytest.raises(PerceptionError, match='finds persons only'):
        make_detector('hog', plan)


def test_make_detector_rejects_an_unknown_kind():
    with pytest.raises(PerceptionError, match="unknown detector 'lidar'"):
        make_detector('lidar', cowboy_shot_plan())


def test_make_detector_builds_the_sim_detector_for_the_plan_classes():
    det = make_detector('sim', cowboy_shot_plan())
    assert isinstance(det, SimColorDetector) and det.classes == ('person',)


def test_coco_names_map_to_the_project_classes():
    assert canonical_class('Airplane') == 'plane' and canonical_class('person') == 'person'


def test_sim_detector_tells_a_cactus_from_a_forest_floor_of_nearly_the_same_hue():
    # Cactus hue 125°, forest floor 112°: both inside the hue tolerance; the floor is one of
    # the image's dominant colours, and its pixels are nearer to it than to the cactus colour.
    cactus = replace(person('cactus'), cls='cactus', height_m=1.5, width_m=1.0)
    frame = render([Body('cactus', (0.0, 0.0, 0.75), 1.5, 1.0)], CAM, look_at(CAM, (0.0, 0.0, 0.75)),
                   ground_rgb=(44, 82, 38))
    (det,) = SimColorDetector([cactus]).detect(frame)
    u, v, z = project(np.array([0.0, 0.0, 0.75]), CAM, frame.R_wc, frame.K)
    assert abs(0.5 * (det.u_min_px + det.u_max_px) - u) < 3.0
    assert det.v_max_px - det.v_min_px == pytest.approx(frame.K[1, 1] * 1.5 / z, abs=6.0)
