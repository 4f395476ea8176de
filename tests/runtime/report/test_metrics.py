"""summarize(): metrics computed from ticks whose geometry is checked by hand.

The camera is 10 m south of the actor at the actor's centre height, looking north, f = 35 mm:
fy = βy f = (540 px / 13.365 mm) · 35 mm = 1414.14 px, principal point (480, 270).  The nose
(0.72 m above the centre) projects to v = 270 − 1414.14 · 0.72 / 10 = 168.18 px; the hips (the
centre) to v = 270.  The cowboy plan wants the nose at v = 180 and the hips at v = 360.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from runtime.report.metrics import summarize
from runtime.state import VehicleState
from runtime.tick import SolveSummary
from shotlang.expr import Num
from shotlang.plan import FrameTerm
from tests.plans import cowboy_shot_plan, dolly_zoom_plan
from tests.runtime.report.helpers import solve, tick, vehicle

NOSE_V = 270.0 - 1414.1414141414 * 0.072


def _plan_with_nose_at(v_px: float):
    plan = cowboy_shot_plan()
    seg = plan.segments[0]
    frame = (FrameTerm('actor', 'nose', Num(480.0), Num(v_px), 0.5, 1.0),)
    return replace(plan, segments=(replace(seg, frame=frame),))


def test_composition_error_is_zero_at_the_projected_pixel():
    plan = _plan_with_nose_at(NOSE_V)
    out = summarize(plan, [tick(0.0, 'cowboy-shot')])
    assert out['sequences'][0]['composition']['actor.nose']['max_px'] == pytest.approx(0.0, abs=1e-6)


def test_composition_error_is_the_pixel_offset_for_each_framed_point():
    out = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot')])
    comp = out['sequences'][0]['composition']
    assert comp['actor.nose']['mean_px'] == pytest.approx(180.0 - NOSE_V, abs=1e-3)  # 11.82 px
    assert comp['actor.hips']['mean_px'] == pytest.approx(90.0, abs=1e-6)


def test_composition_error_mean_and_max_over_ticks():
    # Camera 0.1 m higher at t=0.3: the hips appear 1414.14 · 0.1 / 10 = 14.14 px lower (v = 284.14).
    ticks = [tick(0.0, 'cowboy-shot'), tick(0.3, 'cowboy-shot', vehicle(0.3, p=(0.0, -10.0, 1.0)))]
    comp = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['composition']['actor.hips']
    assert comp['max_px'] == pytest.approx(90.0, abs=1e-6)
    assert comp['mean_px'] == pytest.approx((90.0 + (90.0 - 14.1414)) / 2, abs=1e-3)


def test_composition_uses_estimates_when_no_ground_truth():
    out = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot', truth=False)])
    assert out['sequences'][0]['composition']['actor.hips']['mean_px'] == pytest.approx(90.0, abs=1e-6)


def test_point_behind_the_camera_is_not_in_frame():
    behind = vehicle(0.0, yaw_rad=-math.pi / 2)  # looking south, away from the actor
    out = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot'), tick(0.3, 'cowboy-shot', behind)])
    assert out['sequences'][0]['composition']['actor.hips']['in_frame_fraction'] == pytest.approx(0.5)


def test_near_limit_error_against_distance_expression():
    # H = f²/(A c) + f = 0.035²/(4·3e-5) + 0.035 = 10.2433 m; Dn = F(H−f)/(H+F−2f) = 4.4938 m at F = 8 m.
    # Desired near = distance(actor) − 3 m = 7 m, so |error| = 2.5062 m.
    dof = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot')])['sequences'][0]['dof']
    assert dof['near']['mean_abs_m'] == pytest.approx(7.0 - 4.493764, abs=1e-5)
    assert 'far' not in dof


def test_far_limit_error_uses_ramp_at_sequence_start():
    # Df = F(H−f)/(H−F) = 36.4042 m; desired far = d + ramp(5, 55) = 10 + 5 m at progress 0.
    plan = dolly_zoom_plan()
    far = summarize(plan, [tick(12.0, 'dolly-zoom')])['sequences'][1]['dof']['far']
    assert far['mean_abs_m'] == pytest.approx(36.404160 - 15.0, abs=1e-5)
    assert far['infinite_fraction'] == 0.0


def test_far_limit_beyond_hyperfocal_is_counted_as_infinite():
    plan = dolly_zoom_plan()
    far_focus = vehicle(12.0, F_m=20.0)  # F > H = 10.24 m: Df = ∞
    far = summarize(plan, [tick(12.0, 'dolly-zoom', far_focus)])['sequences'][1]['dof']['far']
    assert far['infinite_fraction'] == 1.0
    assert far['mean_abs_m'] is None


def test_focal_length_error_in_mm():
    out = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot', vehicle(0.0, f_m=0.040))])
    assert out['sequences'][0]['focal_length']['mean_abs_mm'] == pytest.approx(5.0)


def test_viewpoint_error_zero_in_front_and_ninety_degrees_from_the_side():
    front = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot')])['sequences'][0]['view']['actor']
    # The actor faces south, so east is its left side (azimuth 90 deg from the wanted front).
    side = vehicle(0.0, p=(10.0, 0.0, 0.9), yaw_rad=math.pi)
    side_out = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot', side)])['sequences'][0]['view']['actor']
    assert front['viewpoint_max_deg'] == pytest.approx(0.0, abs=1e-6)
    assert side_out['viewpoint_max_deg'] == pytest.approx(90.0, abs=1e-6)


def test_free_distance_has_no_distance_error():
    view = summarize(cowboy_shot_plan(), [tick(0.0, 'cowboy-shot')])['sequences'][0]['view']['actor']
    assert view['distance_mean_abs_m'] is None


def test_min_distance_to_obstacle_surface():
    # The dolly-zoom cactus is a cylinder at (−2, −9), radius 0.4 m: from (0, −10) the
    # horizontal distance is √5 = 2.2361 m, minus the radius.
    plan = dolly_zoom_plan()
    clearance = summarize(plan, [tick(0.0, 'cowboy-shot')])['sequences'][0]['clearance']
    assert clearance['min_obstacle_m'] == pytest.approx(math.sqrt(5.0) - 0.4)
    assert clearance['min_target_m'] == pytest.approx(10.0)


def test_solver_percentiles_failures_and_fallbacks():
    ticks = [tick(0.3 * k, 'cowboy-shot', sol=solve(0.01 * (k + 1), iterations=k)) for k in range(100)]
    ticks.append(tick(30.0, 'cowboy-shot', sol=solve(0.5, 3, 'fallback')))
    solver = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['solver']
    # Times 10, 20, …, 1000 ms and one 500 ms: the median of 101 values is the 51st, 500 ms.
    assert solver['p50_ms'] == pytest.approx(500.0)
    assert solver['max_ms'] == pytest.approx(1000.0)
    assert solver['failures'] == 1
    assert solver['fallbacks'] == 1
    assert solver['max_iterations'] == 99


def test_the_solver_block_counts_the_ticks_each_nlp_solver_answered():
    by = ['fatrop'] * 6 + ['ipopt']  # on the fast path: one tick Ipopt took over from fatrop
    ticks = [tick(0.3 * k, 'cowboy-shot', sol=solve(solved_by=s)) for k, s in enumerate(by)]
    ticks.append(tick(2.1, 'cowboy-shot', sol=solve(status='fallback')))
    solver = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['solver']
    assert solver['solved_by'] == {'fatrop': 6, 'ipopt': 1}


def test_holds_count_ticks_without_a_solve_apart_from_ticks_with_a_lost_target():
    ticks = [tick(0.3 * k, 'cowboy-shot') for k in range(4)]
    ticks[1] = replace(ticks[1], solve=None, lost_targets=('actor',))  # filmed target lost: hold
    ticks[2] = replace(ticks[2], lost_targets=('cactus',))  # not filmed: solved anyway
    solver = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['solver']
    assert solver['holds'] == 1
    assert solver['ticks_with_lost_target'] == 2
    assert solver['solves'] == 3


def test_metrics_are_split_by_sequence_and_totalled():
    plan = dolly_zoom_plan()
    ticks = [tick(0.0, 'cowboy-shot'), tick(12.0, 'dolly-zoom', vehicle(12.0, f_m=0.045))]
    out = summarize(plan, ticks)
    assert [s['ticks'] for s in out['sequences']] == [1, 1]
    assert out['sequences'][1]['focal_length']['mean_abs_mm'] == pytest.approx(10.0)
    assert out['total']['ticks'] == 2
    assert out['total']['focal_length']['mean_abs_mm'] == pytest.approx(5.0)


def test_summary_is_plain_json():
    plan = dolly_zoom_plan()
    text = json.dumps(summarize(plan, [tick(12.0, 'dolly-zoom', vehicle(12.0, F_m=20.0))]), allow_nan=False)
    assert '"shot": "dolly-zoom"' in text


def test_target_image_height_follows_focal_length_over_distance():
    # The 1.8 m person 10 m away at f = 35 mm is fy·1.8/10 = 1414.14 · 0.18 = 254.5 px high;
    # at 20 m and 70 mm it has the same height (the dolly zoom).
    ticks = [tick(0.0, 'cowboy-shot'), tick(0.3, 'cowboy-shot', vehicle(0.3, p=(0.0, -20.0, 0.9), f_m=0.070))]
    tg = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['targets']['actor']
    assert tg['image_height_min_px'] == pytest.approx(254.545, abs=1e-2)
    assert tg['image_height_max_px'] == pytest.approx(254.545, abs=1e-2)


def test_target_in_frame_fraction_counts_the_centre_inside_the_image():
    aside = vehicle(0.0, yaw_rad=math.pi / 2 + 0.5)  # 28.6 deg left: the centre leaves the 37.5 deg-wide view
    ticks = [tick(0.0, 'cowboy-shot'), tick(0.3, 'cowboy-shot', aside)]
    tg = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['targets']['actor']
    assert tg['in_frame_fraction'] == pytest.approx(0.5)


def test_plan_following_error_compares_the_next_position_with_the_plan():
    plan_p = np.array([[0.0, -10.0, 0.9], [0.0, -9.7, 0.9]] + [[0.0, -9.4, 0.9]] * 4)
    sol = SolveSummary('success', 5, 0.01, {'total': 1.0}, plan_p)
    moving = vehicle(0.3, p=(0.0, -9.5, 0.9))
    moving = VehicleState(0.3, moving.p_world, np.array([0.0, 1.0, 0.0]), moving.R_wc, 0.035, 8.0, 4.0)
    ticks = [tick(0.0, 'cowboy-shot', sol=sol), tick(0.3, 'cowboy-shot', moving)]
    motion = summarize(cowboy_shot_plan(), ticks)['sequences'][0]['motion']
    # Planned y = −9.7 m one ΔT ahead, reached −9.5 m: 0.2 m; the last tick has no successor.
    assert motion['plan_following_max_m'] == pytest.approx(0.2)
    assert motion['max_speed_m_s'] == pytest.approx(1.0)
