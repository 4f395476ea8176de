"""The tracker on rendered RGB-D frames: accuracy, identities, missed frames and LOST."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from runtime.frame import Detection
from runtime.perception import (
    GATE_CHI2_3D,
    PerceptionError,
    SimColorDetector,
    Tracker,
    TrackerSettings,
    TrackStatus,
    motion_start_world,
    yaw_of,
)
from shotlang.plan import Circle, ConstantVelocity, SceneSpec, Static, Waypoints
from tests.plans import cowboy_shot_plan, person
from tests.runtime.perception.synthetic import Body, look_at, render

DT = 0.3


def _plan(targets, motions):
    return replace(cowboy_shot_plan(), targets=tuple(targets), scene=SceneSpec(motions=motions))


def _walker(name='actor'):
    return replace(person(name), moving=True)


def _run(plan, positions, steps, cam=(0.0, -12.0, 2.0), visible=lambda k: True, settings=TrackerSettings()):
    """Render ``steps`` frames of the targets at ``positions(t)`` and track them."""
    det = SimColorDetector(plan.targets)
    tracker = Tracker(plan, settings)
    out = []
    for k in range(steps):
        t = k * DT
        pos = positions(t)
        bodies = [Body('person', tuple(p), 1.8, 0.5) for p in pos.values()] if visible(k) else []
        aim = np.mean(list(pos.values()), axis=0)
        frame = render(bodies, cam, look_at(cam, aim), seed=k, stamp_s=t)
        out.append((t, pos, tracker.update(t, frame, det.detect(frame))))
    return out


def _walk(t):
    return {'actor': np.array([-4.5 + 1.0 * t, 0.0, 0.9])}


@pytest.fixture(scope='module')
def walking():
    plan = _plan([_walker()], {'actor': ConstantVelocity((-4.5, 0.0, 0.9), (1.0, 0.0, 0.0))})
    return _run(plan, _walk, 30)


def test_walking_person_position_rmse_is_below_fifteen_centimetres(walking):
    err = [np.linalg.norm(u.estimates[0].p_world - pos['actor']) for _, pos, u in walking[5:]]
    assert math.sqrt(np.mean(np.square(err))) < 0.15


def test_walking_person_velocity_rmse_is_below_a_quarter_metre_per_second(walking):
    err = [np.linalg.norm(u.estimates[0].v_world - [1.0, 0.0, 0.0]) for _, _, u in walking[10:]]
    assert math.sqrt(np.mean(np.square(err))) < 0.25


def test_walking_person_yaw_turns_from_the_script_heading_to_the_walking_direction(walking):
    assert yaw_of(walking[0][2].estimates[0].R_wt) == pytest.approx(-math.pi / 2)
    yaw_err = [abs(yaw_of(u.estimates[0].R_wt)) for _, _, u in walking[10:]]
    assert max(yaw_err) < math.radians(15)


def test_walking_person_is_tracking_every_frame(walking):
    assert all(u.status['actor'] is TrackStatus.TRACKING for _, _, u in walking)


def test_predictions_span_the_horizon_at_the_plan_step(walking):
    _, _, u = walking[-1]
    pred = u.predictions['actor']
    assert pred.p_world.shape == (6, 3)
    np.testing.assert_allclose(pred.p_world[5] - pred.p_world[0], 5 * DT * u.estimates[0].v_world)


def test_two_persons_crossing_keep_their_identities():
    a, b = _walker('a'), _walker('b')
    plan = _plan([a, b], {'a': ConstantVelocity((-4.0, 0.0, 0.9), (1.0, 0.0, 0.0)),
                          'b': ConstantVelocity((4.0, 1.5, 0.9), (-1.0, 0.0, 0.0))})

    def pos(t):
        return {'a': np.array([-4.0 + t, 0.0, 0.9]), 'b': np.array([4.0 - t, 1.5, 0.9])}

    out = _run(plan, pos, 30)
    for _, truth, u in out[-5:]:
        est = {e.name: e.p_world for e in u.estimates}
        assert np.linalg.norm(est['a'] - truth['a']) < 0.5
        assert np.linalg.norm(est['b'] - truth['b']) < 0.5


def test_a_target_that_disappears_coasts_without_a_jump_then_is_lost():
    plan = _plan([_walker()], {'actor': ConstantVelocity((-4.5, 0.0, 0.9), (1.0, 0.0, 0.0))})
    out = _run(plan, _walk, 24, visible=lambda k: k < 10)
    status = [u.status['actor'] for _, _, u in out]
    # Last seen at t = 2.7 s; coasting while t − 2.7 ≤ 2 s, i.e. up to k = 15; LOST from k = 16.
    assert status[10:16] == [TrackStatus.COASTING] * 6
    assert status[16:] == [TrackStatus.LOST] * 8
    p = np.array([u.estimates[0].p_world for _, _, u in out])
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert steps.max() < 0.5  # 1 m/s × 0.3 s per frame, never a jump
    assert np.allclose(p[16:], p[16])  # frozen once lost
    assert not out[-1][2].all_usable and out[-1][2].unusable == ('actor',)


def test_a_lost_target_is_picked_up_again_near_where_it_was_lost():
    plan = _plan([person()], {'actor': Static((0.0, 0.0, 0.9))})
    out = _run(plan, lambda t: {'actor': np.array([0.0, 0.0, 0.9])}, 14, visible=lambda k: k < 2 or k >= 12)
    assert out[10][2].status['actor'] is TrackStatus.LOST
    assert out[12][2].status['actor'] is TrackStatus.TRACKING


def test_tracks_start_at_the_scene_start_positions():
    plan = _plan([person()], {'actor': Static((1.0, 2.0, 0.9))})
    u = Tracker(plan).update(0.0, None, [])
    assert u.status['actor'] is TrackStatus.COASTING
    np.testing.assert_allclose(u.estimates[0].p_world, [1.0, 2.0, 0.9])


def test_without_a_start_position_a_track_waits_for_its_first_detection():
    plan = _plan([person()], {'actor': Static((0.0, 0.0, 0.9))})
    tracker = Tracker(plan, TrackerSettings(use_scene_prior=False))
    cam = np.array([0.0, -10.0, 2.0])
    frame = render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, look_at(cam, [0, 0, 0.9]))
    first = tracker.update(0.0, frame, [])
    assert first.status['actor'] is TrackStatus.WAITING and first.estimates == ()
    second = tracker.update(0.3, frame, SimColorDetector(plan.targets).detect(frame))
    assert second.status['actor'] is TrackStatus.TRACKING
    assert np.linalg.norm(second.estimates[0].p_world - [0.0, 0.0, 0.9]) < 0.2


def test_detections_of_classes_no_target_has_are_ignored():
    plan = _plan([person()], {'actor': Static((0.0, 0.0, 0.9))})
    cam = np.array([0.0, -10.0, 2.0])
    frame = render([Body('car', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, look_at(cam, [0, 0, 0.9]))
    car = Detection('car', 0.9, 300.0, 150.0, 340.0, 210.0)
    u = Tracker(plan).update(0.0, frame, [car])
    assert u.detections == () and u.status['actor'] is TrackStatus.COASTING


def test_update_unpacks_as_estimates_predictions_status():
    plan = _plan([person()], {'actor': Static((0.0, 0.0, 0.9))})
    estimates, predictions, status = Tracker(plan).update(0.0, None, [])
    assert [e.name for e in estimates] == ['actor'] and set(predictions) == {'actor'}
    assert status == {'actor': TrackStatus.COASTING}


def test_tracker_settings_out_of_range_are_rejected_by_name():
    plan = _plan([person()], {'actor': Static((0.0, 0.0, 0.9))})
    with pytest.raises(PerceptionError, match='lost_timeout_s = 0.0 must be > 0'):
        Tracker(plan, TrackerSettings(lost_timeout_s=0.0))
    with pytest.raises(PerceptionError, match='manoeuvre_gate_chi2 = 5.0 must be >= gate_chi2'):
        Tracker(plan, TrackerSettings(manoeuvre_gate_chi2=5.0))


def test_detections_from_another_camera_than_the_frame_are_an_error():
    plan = _plan([person()], {'actor': Static((0.0, 0.0, 0.9))})
    cam = np.array([0.0, -10.0, 2.0])
    frame = render([Body('person', (0.0, 0.0, 0.9), 1.8, 0.5)], cam, look_at(cam, [0, 0, 0.9]))
    cine_box = Detection('person', 0.9, 300.0, 150.0, 340.0, 210.0, camera='cine')
    with pytest.raises(PerceptionError, match="from the 'cine' camera was given with a 'perception' frame"):
        Tracker(plan).update(0.0, frame, [cine_box])


def _turning(t):
    """2 m/s east for 3 s, then 2 m/s north: a sudden 90° turn."""
    if t <= 3.0:
        return {'actor': np.array([-3.0 + 2.0 * t, 0.0, 0.9])}
    return {'actor': np.array([3.0, 2.0 * (t - 3.0), 0.9])}


def test_a_sudden_turn_is_followed_through_the_manoeuvre_gate():
    # A filter tuned for smooth motion (0.2 m/s²) cannot explain the turn; the manoeuvre gate
    # takes the detection anyway and reopens the velocity.
    plan = _plan([_walker()], {'actor': ConstantVelocity((-3.0, 0.0, 0.9), (2.0, 0.0, 0.0))})
    smooth = TrackerSettings(acceleration_std_moving_m_s2=0.2)
    out = _run(plan, _turning, 20, cam=(0.0, -14.0, 2.0), settings=smooth)
    assert all(u.status['actor'] is TrackStatus.TRACKING for _, _, u in out)
    _, truth, last = out[-1]
    assert np.linalg.norm(last.estimates[0].p_world - truth['actor']) < 0.3
    np.testing.assert_allclose(last.estimates[0].v_world, [0.0, 2.0, 0.0], atol=0.3)


def test_without_the_manoeuvre_gate_the_same_turn_loses_measurements():
    plan = _plan([_walker()], {'actor': ConstantVelocity((-3.0, 0.0, 0.9), (2.0, 0.0, 0.0))})
    strict = TrackerSettings(manoeuvre_gate_chi2=GATE_CHI2_3D, acceleration_std_moving_m_s2=0.2)
    out = _run(plan, _turning, 20, cam=(0.0, -14.0, 2.0), settings=strict)
    assert any(u.status['actor'] is not TrackStatus.TRACKING for _, _, u in out)


def test_two_targets_of_one_class_without_start_positions_take_the_detections_left_to_right():
    a, b = person('a'), person('b')
    plan = _plan([a, b], {})
    cam = np.array([0.0, -10.0, 2.0])
    frame = render([Body('person', (-2.0, 0.0, 0.9), 1.8, 0.5), Body('person', (2.0, 0.0, 0.9), 1.8, 0.5)], cam,
                   look_at(cam, [0, 0, 0.9]))
    u = Tracker(plan).update(0.0, frame, SimColorDetector(plan.targets).detect(frame))
    est = {e.name: e.p_world for e in u.estimates}
    assert est['a'][0] == pytest.approx(-2.0, abs=0.2) and est['b'][0] == pytest.approx(2.0, abs=0.2)


def test_start_positions_of_the_scene_motions():
    assert motion_start_world(Circle((1.0, 2.0, 3.0), 4.0, 1.0, math.pi / 2)) == pytest.approx([1.0, 6.0, 3.0])
    assert motion_start_world(Waypoints(((5.0, 0.0, 1.0), (9.0, 0.0, 1.0)), (2.0,))) == pytest.approx([5.0, 0.0, 1.0])
    assert motion_start_world(ConstantVelocity((0.0, 1.0, 2.0), (1.0, 0.0, 0.0))) == pytest.approx([0.0, 1.0, 2.0])
