"""Compiling scripts into Plans: SI units, inheritance, named positions and angles."""

import math
from pathlib import Path

import pytest

import shotlang
from shotlang.compile import u_positions, v_positions
from shotlang.expr import Binary, Call, Distance, Num
from shotlang.plan import Plan
from tests.shotlang.paths import E3_PATH, EXAMPLES_DIR

EXAMPLES = sorted(EXAMPLES_DIR.glob('*.yaml'))


@pytest.fixture(scope='module')
def e3() -> Plan:
    return shotlang.compile(shotlang.load(E3_PATH))


def test_e3_focal_length_ramps_from_35_to_450_mm_in_metres(e3: Plan) -> None:
    zoom = e3.segments[1]
    assert zoom.focal_length.value_m == Call('ramp', (Num(0.035), Num(0.45)))
    assert zoom.focal_length.weight == 0.75


def test_e3_near_limit_is_actor_distance_minus_three_metres(e3: Plan) -> None:
    assert e3.segments[1].focus.near_m == Binary('-', Distance('actor'), Num(3.0))
    assert e3.segments[1].focus.far_m == Binary('+', Distance('actor'), Call('ramp', (Num(5.0), Num(55.0))))


def test_e3_dolly_zoom_keeps_the_cowboy_framing_and_viewpoint(e3: Plan) -> None:
    cowboy, zoom = e3.segments
    assert [(t.point, t.u_px, t.v_px) for t in zoom.frame] == [(t.point, t.u_px, t.v_px) for t in cowboy.frame]
    assert zoom.view == cowboy.view
    assert (zoom.t0_s, zoom.t1_s) == (12.0, 72.0)


def test_same_previous_copies_every_entry_not_given() -> None:
    text = E3_PATH.read_text()
    script = shotlang.loads(text + '  - name: hold\n    duration: 60s\n    same: dolly-zoom\n')
    plan = shotlang.compile(script)
    hold, zoom = plan.segments[2], plan.segments[1]
    assert (hold.frame, hold.focus, hold.focal_length, hold.view) == (zoom.frame, zoom.focus, zoom.focal_length,
                                                                      zoom.view)


def test_thirds_of_a_960_by_540_image_in_pixels() -> None:
    assert v_positions(540)['upper-third'] == 180.0
    assert v_positions(540)['lower-third'] == 360.0
    assert u_positions(960)['left-third'] == 320.0
    assert u_positions(960)['right-third'] == 640.0


def test_e3_nose_on_the_upper_third_is_v_180_px(e3: Plan) -> None:
    nose = e3.segments[0].frame[0]
    assert (nose.point, nose.u_px, nose.v_px, nose.weight_u, nose.weight_v) == ('nose', Num(480.0), Num(180.0), 0.5, 1.0)


def test_fractions_and_ramps_of_named_positions_become_pixels() -> None:
    text = E3_PATH.read_text().replace(
        'actor.nose: {at: [center, upper-third], weight: [0.5, 1]}',
        'actor.nose: {at: [ramp(left-third, right-third), 0.25], weight: [0.5, 1]}', 1)
    nose = shotlang.compile(shotlang.loads(text)).segments[0].frame[0]
    assert nose.u_px == Call('ramp', (Num(320.0), Num(640.0)))
    assert nose.v_px == Num(135.0)


def test_camera_and_drone_are_in_si(e3: Plan) -> None:
    cam, drone = e3.camera, e3.drone
    assert cam.focal_length_m.min == pytest.approx(0.015) and cam.focal_length_m.rate_max == pytest.approx(0.007)
    assert cam.circle_of_confusion_m == pytest.approx(3e-5)
    assert cam.sensor_width_m == pytest.approx(0.02376)
    assert drone.start_yaw_rad == pytest.approx(math.radians(100))
    assert drone.gimbal_pitch_min_rad == pytest.approx(math.radians(-45))


def test_default_person_points_come_from_the_class_table(e3: Plan) -> None:
    actor = e3.target('actor')
    assert actor.points['nose'] == pytest.approx((0.0, 0.0, 0.72))
    assert actor.points['hips'] == (0.0, 0.0, 0.0)
    assert actor.heading_rad == pytest.approx(-math.pi / 2)


def test_named_angles_become_azimuth_and_elevation() -> None:
    text = E3_PATH.read_text().replace('angle: front', 'angle: three-quarter-left', 1)
    view = shotlang.compile(shotlang.loads(text)).segments[0].view[0]
    assert view.azimuth_rad == Num(math.pi / 4)
    assert view.elevation_rad == Num(0.0)


def test_plan_carries_its_source(e3: Plan) -> None:
    assert e3.source_path.endswith('e3_dolly_zoom.yaml')
    assert e3.source_text.startswith('# yaml-language-server')


def test_compiled_plan_survives_json(e3: Plan) -> None:
    assert Plan.from_json(e3.to_json()) == e3


def test_every_known_class_has_a_simulator_colour() -> None:
    from runtime import classes as rt

    from shotlang import classes

    assert set(classes.KNOWN_CLASSES) == set(rt.CLASS_COLORS_RGB)


def test_compile_refuses_a_script_with_errors() -> None:
    text = E3_PATH.read_text().replace('target: actor', 'target: acter', 1)
    with pytest.raises(shotlang.ScriptError, match='acter'):
        shotlang.compile(shotlang.loads(text))


@pytest.mark.parametrize('path', EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_example_lints_clean_and_compiles(path: Path) -> None:
    script, diags = shotlang.load_and_check(path)
    assert [d for d in diags if d.severity != 'note'] == []
    plan = shotlang.compile(script)
    assert plan.segments


def test_bare_number_above_one_in_a_frame_position_asks_for_pixels() -> None:
    from shotlang.rules import splice

    text = splice('sequences:\n  - name: a\n    duration: 10s\n    frame:\n      actor: {at: [320, 0.5]}\n')
    (diag,) = shotlang.check(shotlang.loads(text))
    assert (diag.code, diag.help) == ('E101', 'write 320px for pixels, or a fraction such as 0.33')
