"""The simulated cameras: thin-lens projection and defocus, depth images, exposure and class colours."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from runtime import optics
from runtime.classes import CLASS_COLORS_RGB
from runtime.sim import Simulator
from runtime.sim.renderer import disk_kernel
from shotlang.plan import Static
from tests.runtime.sim.helpers import look, scene_plan, target

# The camera looks north (+y) from 20 m south of the origin, 2 m up.
EYE = (0.0, -20.0, 2.0)


NEAR, FAR = (-1.0, -5.0, 2.0), (4.0, 40.0, 2.0)


@pytest.fixture(scope='module')
def two_actors():
    """A person 15 m away and one four times as big at 60 m: the same size and backdrop in the image.

    Returns the simulator and the pixel masks of the two (from a render at f/22, all sharp).
    """
    near = target('near', 'person', 1.8, 0.5)
    far = target('far', 'person', 7.2, 2.0)
    sim = Simulator(scene_plan([(near, Static(NEAR)), (far, Static(FAR))]))
    look(sim, EYE, f_m=0.085, F_m=15.0, A=22.0)
    hsv = cv2.cvtColor(sim.render_cine().rgb, cv2.COLOR_RGB2HSV)
    red = ((hsv[..., 0] < 6) | (hsv[..., 0] > 174)) & (hsv[..., 1] > 100)
    around = cv2.dilate(red.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    left = np.zeros_like(around)
    left[:, :480] = True
    return sim, around & left, around & ~left


def gradient_energy(rgb: np.ndarray, mask: np.ndarray) -> float:
    """Mean squared Sobel gradient of the grey image over ``mask``."""
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
    gx = cv2.Sobel(grey, cv2.CV_32F, 1, 0)
    gy = cv2.Sobel(grey, cv2.CV_32F, 0, 1)
    return float((gx ** 2 + gy ** 2)[mask].mean())


def test_target_at_the_focus_distance_is_sharper_than_one_far_behind_it(two_actors):
    sim, near, far = two_actors
    # Far target's circle of confusion: (85 mm/1.4)·(45/60)·85 mm/14.9 m = 0.26 mm = 10.5 px.
    look(sim, EYE, f_m=0.085, F_m=15.0, A=1.4)
    frame = sim.render_cine()
    assert gradient_energy(frame.rgb, near) > 3.0 * gradient_energy(frame.rgb, far)


def test_focusing_far_blurs_the_near_target_instead(two_actors):
    sim, near, far = two_actors
    look(sim, EYE, f_m=0.085, F_m=60.0, A=1.4)
    frame = sim.render_cine()
    assert gradient_energy(frame.rgb, far) > 2.0 * gradient_energy(frame.rgb, near)


def test_closing_the_aperture_brings_the_background_into_focus(two_actors):
    sim, _, far = two_actors
    energies = []
    for A in (1.4, 22.0):
        look(sim, EYE, f_m=0.085, F_m=15.0, A=A)
        energies.append(gradient_energy(sim.render_cine().rgb, far))
    assert energies[1] > 3.0 * energies[0]


@pytest.fixture(scope='module')
def cube_scene():
    """A 1 m cube facing the camera 20 m away, off the optical axis (right of it and above)."""
    cube = target('cube', 'box', 1.0, 1.0, heading_rad=-math.pi / 2)
    plan = scene_plan([(cube, Static(CUBE))])
    return Simulator(plan)


CUBE = (1.0, 0.0, 2.5)


def cube_mask(frame) -> np.ndarray:
    """Pixels painted the cube's class hue (the ground is green, the sky blue)."""
    hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
    want = cv2.cvtColor(np.uint8([[CLASS_COLORS_RGB['box']]]), cv2.COLOR_RGB2HSV)[0, 0]
    return (np.abs(hsv[..., 0].astype(int) - int(want[0])) <= 2) & (hsv[..., 1] > 60)


@pytest.mark.parametrize('f_m', [0.035, 0.1])
def test_target_silhouette_spans_its_corners_as_optics_projects_them(cube_scene, f_m):
    look(cube_scene, EYE, f_m=f_m, F_m=20.0, A=22.0)
    frame = cube_scene.render_cine()
    assert np.allclose(frame.K, optics.calibration_matrix(cube_scene.plan.camera, f_m))
    c = np.asarray(CUBE)
    corners = np.array([c + [sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
    u, v, _ = optics.project(corners, frame.p_world, frame.R_wc, frame.K)
    vv, uu = np.nonzero(cube_mask(frame))
    got = (uu.min(), uu.max(), vv.min(), vv.max())
    want = (u.min(), u.max(), v.min(), v.max())
    assert got == pytest.approx(want, abs=1.0)


def test_cine_depth_is_the_range_of_the_surface_at_the_targets_pixel(cube_scene):
    look(cube_scene, EYE, f_m=0.05, F_m=20.0, A=4.0)
    frame = cube_scene.render_cine()
    u, v, z = optics.project(np.asarray(CUBE), frame.p_world, frame.R_wc, frame.K)
    assert z == pytest.approx(20.0)
    assert frame.depth_m[int(v), int(u)] == pytest.approx(19.5, abs=1e-3)  # the front face, 0.5 m nearer


def test_cine_depth_of_the_ground_is_its_range_along_the_optical_axis(cube_scene):
    look(cube_scene, EYE, pitch_rad=0.3)
    frame = cube_scene.render_cine()
    # The principal ray hits the ground at 2 m / sin(0.3) along it, i.e. depth 2 / sin(0.3).
    assert frame.depth_m[270, 480] == pytest.approx(2.0 / math.sin(0.3), rel=2e-3)


def test_sky_has_no_depth(cube_scene):
    look(cube_scene, EYE)
    assert (cube_scene.render_cine().depth_m[:100] == 0.0).all()


def test_perception_depth_is_the_true_range_within_the_noise(cube_scene):
    look(cube_scene, EYE)
    frame = cube_scene.render_perception()
    dc = cube_scene.plan.depth_camera
    assert np.allclose(frame.K, optics.pinhole_matrix(dc.image_width_px, dc.image_height_px, dc.horizontal_fov_rad))
    u, v, _ = optics.project(np.asarray(CUBE), frame.p_world, frame.R_wc, frame.K)
    patch = frame.depth_m[int(v) - 3:int(v) + 4, int(u) - 3:int(u) + 4]
    assert np.abs(patch - 19.5).max() < 5 * dc.depth_noise_m
    assert patch.mean() == pytest.approx(19.5, abs=3 * dc.depth_noise_m / 7)
    assert patch.std() == pytest.approx(dc.depth_noise_m, rel=0.35)


def test_perception_depth_is_invalid_beyond_its_range(cube_scene):
    look(cube_scene, EYE)
    frame = cube_scene.render_perception()
    dc = cube_scene.plan.depth_camera
    valid = frame.depth_m > 0.0
    assert frame.depth_m[valid].max() <= dc.depth_max_m + 5 * dc.depth_noise_m
    horizon_row = int(round(frame.K[1, 2])) + 1  # the ground just below the horizon is > 60 m away
    assert (frame.depth_m[horizon_row] == 0.0).all()
    assert valid[-1].all()  # the ground near the drone is measured


def test_perception_camera_is_sharp_whatever_the_cine_lens(two_actors):
    sim, _, far = two_actors
    energies = []
    for F in (15.0, 60.0):
        look(sim, EYE, f_m=0.085, F_m=F, A=1.4)
        energies.append(gradient_energy(sim.render_perception().rgb, np.ones((360, 640), bool)))
    assert energies[0] == pytest.approx(energies[1])
    assert energies[0] > 0.0


def test_dark_exposure_lowers_mean_brightness():
    cube = target('cube', 'box', 1.0, 1.0)
    normal = Simulator(scene_plan([(cube, Static(CUBE))]))
    dark = Simulator(scene_plan([(cube, Static(CUBE))], exposure=0.35))
    look(normal, EYE)
    look(dark, EYE)
    ratio = dark.render_cine().rgb.mean() / normal.render_cine().rgb.mean()
    assert ratio == pytest.approx(0.35, abs=0.01)


def test_targets_are_painted_in_their_class_hue(two_actors):
    sim, _, _ = two_actors
    look(sim, EYE, f_m=0.085, F_m=15.0, A=22.0)
    frame = sim.render_cine()
    on_target = (frame.depth_m > 0.0) & (frame.depth_m < 15.5)  # the near person; the ground below is farther
    hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
    hue = hsv[..., 0][on_target].astype(int)
    assert on_target.sum() > 5000
    want = int(cv2.cvtColor(np.uint8([[CLASS_COLORS_RGB['person']]]), cv2.COLOR_RGB2HSV)[0, 0, 0])
    circular = np.minimum(np.abs(hue - want), 180 - np.abs(hue - want))
    assert (circular <= 3).mean() > 0.95


def test_a_nearer_target_hides_a_farther_one():
    near = target('near', 'box', 1.0, 1.0)
    far = target('far', 'car', 1.5, 4.5)
    sim = Simulator(scene_plan([(near, Static((0.0, -10.0, 2.0))), (far, Static((0.0, 0.0, 2.0)))]))
    look(sim, EYE, F_m=10.0, A=22.0)
    frame = sim.render_cine()
    assert frame.depth_m[270, 480] == pytest.approx(9.5, abs=1e-3)
    assert tuple(frame.rgb[270, 480]) != tuple(CLASS_COLORS_RGB['car'])


def test_every_class_of_the_examples_is_drawn():
    classes = ['person', 'plane', 'cactus', 'car', 'bottle', 'chair']
    sizes = {'person': (1.8, 0.5), 'plane': (3.0, 10.0), 'cactus': (2.5, 0.8), 'car': (1.5, 4.5),
             'bottle': (0.3, 0.08), 'chair': (0.9, 0.5)}
    for cls in classes:
        h, w = sizes[cls]
        sim = Simulator(scene_plan([(target('t', cls, h, w), Static((0.0, 0.0, 2.0)))]))
        # Frame each object to about half the image height.
        f = 0.5 * 13.365e-3 * 20.0 / h
        look(sim, EYE, f_m=f, F_m=20.0, A=22.0)
        frame = sim.render_cine()
        near = (frame.depth_m > 0) & (frame.depth_m < 20.0 + w)
        assert near.mean() > 0.02, cls


def test_disk_kernel_is_a_normalised_disk_of_its_diameter():
    k = disk_kernel(9.0)
    assert k.shape == (11, 11)
    assert k.sum() == pytest.approx(1.0)
    assert k[5, 5] == k.max() and k[0, 0] == 0.0


def test_a_standing_target_casts_a_contact_shadow_and_a_flying_one_does_not():
    def ground_patch(z_centre: float) -> float:
        sim = Simulator(scene_plan([(target('box', 'box', 1.0, 1.0), Static((0.0, 0.0, z_centre)))], ground='floor'))
        look(sim, (0.0, -10.0, 3.0), pitch_rad=0.3, A=22.0)
        frame = sim.render_cine()
        # A patch of floor 0.15 m left of the box's base, inside the shadow's reach.
        u, v, _ = optics.project(np.array([-0.65, 0.0, 0.0]), frame.p_world, frame.R_wc, frame.K)
        return float(frame.rgb[int(v) - 3:int(v) + 3, int(u) - 3:int(u) + 3].mean())

    standing, flying, far_above = ground_patch(0.5), ground_patch(20.0), ground_patch(40.0)
    assert standing < 0.9 * flying
    assert flying == pytest.approx(far_above)
