"""Rules of the drone's constraints: safety distance, geofence, positive durations and sizes."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from shotlang.compile import Compiled
from shotlang.diagnostics import Diagnostic
from shotlang.rules._common import make, samples
from shotlang.rules.registry import rule


@rule('E501', 'below-safety-distance')
def below_safety_distance(compiled: Compiled) -> Iterable[Diagnostic]:
    """A requested viewing distance below the drone's safety distance d_min.

    The MPC keeps at least d_min from every target, so a closer viewpoint can never be met.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 1m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
    """
    plan = compiled.plan
    assert plan is not None
    dmin = plan.drone.safety_distance_m
    for i, seg in enumerate(plan.segments):
        for j, v in enumerate(seg.view):
            if v.distance_m is None:
                continue
            vals = samples(v.distance_m, seg)
            if not vals:
                continue
            p, d = min(vals, key=lambda pv: pv[1])
            if d < dmin:
                when = f' at {p:.0%} of the sequence' if len(vals) > 1 else ''
                yield make(compiled, compiled.source_map.span('seq', i, 'view', j, 'distance'), 'E501',
                           f'sequence `{seg.name}` asks to view {v.target} from {d:.3g} m{when}, closer than the safety '
                           f'distance {dmin:.3g} m', f'use a distance of at least {dmin:g}m (or lower drone.safety_distance)')


@rule('E502', 'start-outside-geofence')
def start_outside_geofence(compiled: Compiled) -> Iterable[Diagnostic]:
    """The drone's start position is outside its geofence.

    Failing::

        drone:
          start: {position: [3m, -12m, 50m]}
          geofence: {min: [-100m, -100m, 0.5m], max: [100m, 100m, 40m]}

    Fixed::

        drone:
          start: {position: [3m, -12m, 2m]}
          geofence: {min: [-100m, -100m, 0.5m], max: [100m, 100m, 40m]}
    """
    plan = compiled.plan
    assert plan is not None
    d = plan.drone
    for axis, x, lo, hi in zip('xyz', d.start_position_world, d.geofence.min_world, d.geofence.max_world, strict=True):
        if lo <= hi and not (lo <= x <= hi):
            yield make(compiled, compiled.source_map.span('drone', 'start', 'position', 'xyz'.index(axis)), 'E502',
                       f'the drone starts at {axis} = {x:g} m, outside the geofence ({lo:g} m to {hi:g} m)',
                       'move the start into the geofence or enlarge the geofence')


@rule('E503', 'non-positive')
def non_positive(compiled: Compiled) -> Iterable[Diagnostic]:
    """A duration, time step or size that must be positive is zero or negative.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 0s
            view: {target: actor, angle: front, distance: 8m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: front, distance: 8m}
    """
    plan = compiled.plan
    assert plan is not None
    smap = compiled.source_map
    checks: list[tuple[float, tuple[Any, ...], str, str]] = [(seg.duration_s, ('seq', i, 'duration'), f'duration of sequence `{seg.name}`', 's')
              for i, seg in enumerate(plan.segments)]
    checks.append((plan.controller.dt_s, ('controller', 'dt'), 'controller dt', 's'))
    cam = plan.camera
    checks += [(cam.sensor_width_m, ('camera', 'sensor', 'width'), 'sensor width', 'm'),
               (cam.sensor_height_m, ('camera', 'sensor', 'height'), 'sensor height', 'm'),
               (cam.circle_of_confusion_m, ('camera', 'circle_of_confusion'), 'circle of confusion', 'm'),
               (float(cam.image_width_px), ('camera', 'image', 'width'), 'image width', 'px'),
               (float(cam.image_height_px), ('camera', 'image', 'height'), 'image height', 'px'),
               (cam.focal_length_m.min, ('camera', 'focal_length', 'range', 0), 'smallest focal length', 'm'),
               (cam.focus_distance_m.min, ('camera', 'focus_distance', 'range', 0), 'smallest focus distance', 'm'),
               (cam.aperture_fnum.min, ('camera', 'aperture', 'range', 0), 'smallest f-number', '')]
    for t in plan.targets:
        checks += [(t.height_m, ('target', t.name, 'height'), f'height of {t.name}', 'm'),
                   (t.width_m, ('target', t.name, 'width'), f'width of {t.name}', 'm')]
    for o in plan.obstacles:
        checks += [(o.height_m, ('obstacle', o.name, 'height'), f'height of {o.name}', 'm'),
                   (o.radius_m, ('obstacle', o.name, 'radius'), f'radius of {o.name}', 'm')]
    for value, key, words, unit in checks:
        if not value > 0:
            span = smap.find(key, key[:-1], (*key[:2], 'fixed'), key[:2])
            yield make(compiled, span, 'E503', f'{words} is {value:g} {unit}'.rstrip() + '; it must be positive',
                       'give a value above zero')


@rule('E305', 'view-beyond-gimbal')
def view_beyond_gimbal(compiled: Compiled) -> Iterable[Diagnostic]:
    """A viewpoint elevation the gimbal cannot pitch to (e.g. ``overhead`` with a gimbal that stops at 60°).

    To see a target from elevation e the camera pitches down by about e; composition can
    shift the target by at most half the vertical field of view at the widest focal length,
    atan(sensor height / (2 f_min)).  Beyond that slack the target leaves the frame.

    Failing::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: overhead, distance: 8m}

    Fixed::

        sequences:
          - name: cowboy-shot
            duration: 12s
            view: {target: actor, angle: high-angle, distance: 8m}
    """
    import math

    plan = compiled.plan
    assert plan is not None
    d, cam = plan.drone, plan.camera
    if cam.focal_length_m.min <= 0:
        return
    slack = math.atan(cam.sensor_height_m / (2 * cam.focal_length_m.min))
    for i, seg in enumerate(plan.segments):
        for j, v in enumerate(seg.view):
            vals = samples(v.elevation_rad, seg)
            if not vals:
                continue
            for _, e in vals:
                if e > d.gimbal_pitch_max_rad + slack or e < d.gimbal_pitch_min_rad - slack:
                    deg = math.degrees
                    yield make(compiled, compiled.source_map.find(('seq', i, 'view', j, 'elevation'),
                                                                  ('seq', i, 'view', j, 'angle'),
                                                                  ('seq', i, 'view', j)), 'E305',
                               f'sequence `{seg.name}` views {v.target} from elevation {deg(e):.3g}°, but the gimbal '
                               f'pitches {deg(d.gimbal_pitch_min_rad):.3g}° to {deg(d.gimbal_pitch_max_rad):.3g}° '
                               f'(±{deg(slack):.3g}° of frame)', 'choose a lower elevation or widen the gimbal pitch range')
                    break
