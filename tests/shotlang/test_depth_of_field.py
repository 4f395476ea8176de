"""Depth-of-field reachability, checked against thin-lens numbers worked out by hand.

50 mm at f/8 with c = 0.03 mm: H = 0.05²/(8 · 0.00003) + 0.05 = 10.4167 + 0.05 = 10.4667 m.
Focused at 5 m: D_n = 5 · 10.4167/(10.4667 + 5 − 0.1) = 3.3894 m, D_f = 5 · 10.4167/(10.4667 − 5) = 9.5274 m.
With focus 4-2000 m and the aperture fixed at f/8: D_n(4 m) = 41.667/14.3667 = 2.9002 m,
D_n(2000 m) = 20833/2010.37 = 10.363 m, D_f(4 m) = 41.667/6.4667 = 6.4433 m, D_f = ∞ from 10.4667 m.
"""

import math
from pathlib import Path

import pytest

import shotlang
from shotlang.thinlens import (
    LensLimits,
    far_limit,
    far_range,
    focus_and_aperture_for,
    hyperfocal,
    near_limit,
    near_range,
    reachable,
)
from tests.shotlang.paths import E3_PATH

C = 0.03e-3
F50 = 0.05
FIXED_F8 = LensLimits(4.0, 2000.0, 8.0, 8.0, C)


def test_hyperfocal_of_50mm_at_f8() -> None:
    assert hyperfocal(F50, 8.0, C) == pytest.approx(10.4667, abs=1e-4)


def test_near_and_far_limits_focused_at_5m() -> None:
    assert near_limit(F50, 8.0, C, 5.0) == pytest.approx(3.3894, abs=1e-4)
    assert far_limit(F50, 8.0, C, 5.0) == pytest.approx(9.5274, abs=1e-4)


def test_far_limit_is_infinite_beyond_the_hyperfocal_distance() -> None:
    assert far_limit(F50, 8.0, C, 10.5) == math.inf


def test_reachable_near_and_far_ranges_with_a_fixed_aperture() -> None:
    assert near_range(F50, FIXED_F8) == pytest.approx((2.9002, 10.363), abs=1e-3)
    lo, hi = far_range(F50, FIXED_F8)
    assert lo == pytest.approx(6.4433, abs=1e-4)
    assert hi == math.inf


def test_near_limit_below_the_reachable_range_is_rejected() -> None:
    assert reachable(F50, FIXED_F8, 3.0, None)
    assert not reachable(F50, FIXED_F8, 2.5, None)


def test_far_limit_closer_than_focus_minimum_allows_is_rejected() -> None:
    assert reachable(F50, FIXED_F8, None, 7.0)
    assert not reachable(F50, FIXED_F8, None, 6.0)


def test_both_limits_fix_focus_and_aperture() -> None:
    focus, aperture = focus_and_aperture_for(F50, 3.3894, 9.5274, C)
    assert focus == pytest.approx(5.0, abs=1e-3)
    assert aperture == pytest.approx(8.0, abs=1e-2)
    assert reachable(F50, FIXED_F8, 3.3894, 9.5274)
    assert not reachable(F50, FIXED_F8, 3.3894, 20.0)


def test_opening_the_aperture_range_widens_what_is_reachable() -> None:
    lens = LensLimits(4.0, 2000.0, 1.2, 22.0, C)
    # At f/22, focus 4 m: H = 0.0025/0.00066 + 0.05 = 3.8378 m, D_n = 4 · 3.7878/(3.8378 + 4 − 0.1) = 1.958 m
    assert near_range(F50, lens)[0] == pytest.approx(1.958, abs=1e-3)
    assert reachable(F50, lens, 2.5, None)


SCRIPT = """\
shot: dof
camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {fixed: 50mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 8m}
  aperture: {fixed: f/8}
drone:
  start: {position: [0m, -10m, 2m]}
targets:
  actor: {class: person, size: {height: 1.8m, width: 0.5m}}
sequences:
  - name: close
    duration: 10s
    view: {target: actor, angle: front, distance: 8m}
    focus: {<FOCUS>}
"""


def _codes(focus: str) -> list[str]:
    return [d.code for d in shotlang.check(shotlang.loads(SCRIPT.replace('<FOCUS>', focus)))]


def test_checker_accepts_a_near_limit_inside_the_hand_computed_range() -> None:
    assert _codes('near: distance(actor) - 5m') == []          # 3 m >= 2.90 m


def test_checker_rejects_a_near_limit_below_the_hand_computed_range() -> None:
    assert _codes('near: distance(actor) - 5.5m') == ['E303']  # 2.5 m < 2.90 m


def test_checker_rejects_a_far_limit_below_the_hand_computed_range() -> None:
    assert _codes('far: distance(actor) - 2m') == ['E303']     # 6 m < 6.44 m


def test_checker_message_states_the_reachable_range() -> None:
    script = shotlang.loads(SCRIPT.replace('<FOCUS>', 'near: 2.5m'))
    (diag,) = shotlang.check(script)
    assert 'between 2.9 m and 10.36 m, not 2.5 m' in diag.message


def test_goal_at_a_free_distance_is_skipped_with_a_note() -> None:
    text = SCRIPT.replace('<FOCUS>', 'near: distance(actor) - 5.5m').replace('distance: 8m', 'distance: free')
    diags = shotlang.check(shotlang.loads(text))
    assert [(d.code, d.severity) for d in diags] == [('N303', 'note')]


def test_ramped_goal_is_checked_over_the_whole_sequence() -> None:
    # far ramps 7 m -> 5 m: reachable at the start, not once it drops below 6.44 m (at 28 % of the sequence)
    script = shotlang.loads(SCRIPT.replace('<FOCUS>', 'far: "ramp(7m, 5m)"'))
    (diag,) = shotlang.check(script)
    assert diag.code == 'E303'
    assert 'at 30% of the sequence' in diag.message


def test_e3_focus_goals_are_not_flagged() -> None:
    _, diags = shotlang.load_and_check(E3_PATH)
    assert 'E303' not in [d.code for d in diags]


def test_free_distance_to_a_static_target_is_checked_over_the_geofence() -> None:
    # E3 with a lens fixed at f/2.8.  At 70 % of the dolly zoom f = 35 + 0.7 · 415 = 325.5 mm, near = d − 3 m,
    # far = d + 40 m.  The farthest the geofence allows is the corner (100, 100, 40) m: d = 146.7 m, so
    # near 143.7 m, far 186.7 m: F = 2 · 143.7 · 186.7/330.4 = 162.4 m, h = 2 (F − f)/(F (1/143.7 − 1/186.7))
    # = 1245 m, A = f²/(h c) = 0.10595/(1245 · 3e-5) = 2.84 > 2.8; closer, A must be larger still.
    text = E3_PATH.read_text().replace(
        'aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}', 'aperture: {fixed: f/2.8}')
    diags = shotlang.check(shotlang.loads(text))
    (diag,) = [d for d in diags if d.code == 'E303']
    assert 'distance(actor) 2 m-146.7 m' in diag.message
    assert 'at 325.5 mm near 143.7 m and far 186.7 m need focus 162.4 m and f/2.83' in diag.message


def test_no_fixed_aperture_can_film_the_e3_dolly_zoom() -> None:
    # At the start (f = 35 mm, near d − 3 m, far d + 5 m) focus >= 4 m needs d >= 5.5 m, where A = 6.28 at most;
    # at the end the geofence caps A at 6.77 from below (see above), so no single f-number serves both.
    text = E3_PATH.read_text()
    for fixed in ('f/2.8', 'f/4', 'f/5.6', 'f/8', 'f/11'):
        lens = text.replace('aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}', f'aperture: {{fixed: {fixed}}}')
        assert 'E303' in [d.code for d in shotlang.check(shotlang.loads(lens))], fixed


FREE = SCRIPT.replace('distance: 8m', 'distance: free').replace(
    'sequences:', 'scene:\n  motion:\n    actor: {static: [0m, 0m, 0.9m]}\nsequences:')


def test_both_limits_met_at_one_free_distance_are_not_reported() -> None:
    # 50 mm, f/8: near d − 3 m, far d + 5 m.  d = 6 m: F = 2·3·11/14 = 4.714 m, h = 9.328/(4.714 · 0.2424) = 8.16 m,
    # A = 0.0025/(8.16 · 3e-5) = 10.2;  d = 8 m: F = 7.222 m, h = 16.14 m, A = 5.16.  So f/8 is met between 6 and 8 m.
    text = FREE.replace('<FOCUS>', 'near: distance(actor) - 3m, far: distance(actor) + 5m')
    assert shotlang.check(shotlang.loads(text)) == []


def test_both_limits_beyond_a_large_safety_distance_are_reported() -> None:
    # With d_min = 9 m the drone cannot come close enough: A(9 m) < A(8 m) = 5.16 < 8.
    text = FREE.replace('<FOCUS>', 'near: distance(actor) - 3m, far: distance(actor) + 5m').replace(
        'start: {position: [0m, -10m, 2m]}', 'start: {position: [0m, -10m, 2m]}\n  safety_distance: 9m')
    (diag,) = shotlang.check(shotlang.loads(text))
    assert diag.code == 'E303'
    assert 'distance(actor) 9 m-' in diag.message
