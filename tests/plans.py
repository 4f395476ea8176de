"""Plans built by hand, for runtime tests that must not depend on the script compiler."""

from __future__ import annotations

import math

from shotlang.expr import Binary, Call, Distance, Num
from shotlang.plan import (
    CameraModel,
    ControllerSettings,
    DepthCameraModel,
    DroneModel,
    FocalLengthTerm,
    FocusTerm,
    FrameTerm,
    Geofence,
    IntrinsicLimits,
    ObstacleSpec,
    Plan,
    SceneSpec,
    Segment,
    Static,
    TargetSpec,
    ViewTerm,
)

MM = 1e-3
DEG = math.pi / 180


def sim_camera() -> CameraModel:
    """The paper's simulation camera (Table II) and intrinsic limits (Table III)."""
    return CameraModel(
        image_width_px=960,
        image_height_px=540,
        sensor_width_m=23.76 * MM,
        sensor_height_m=13.365 * MM,
        circle_of_confusion_m=0.03 * MM,
        focal_length_m=IntrinsicLimits(15 * MM, 500 * MM, 7 * MM, 35 * MM),
        focus_distance_m=IntrinsicLimits(4.0, 2000.0, 15.0, 8.0),
        aperture_fnum=IntrinsicLimits(1.2, 22.0, 3.0, 4.0),
        principal_point_px=(480.0, 270.0),
    )


def person(name: str = 'actor', heading_rad: float = -math.pi / 2) -> TargetSpec:
    """A 1.8 m person whose nose and hips are named points (target frame, from the centre)."""
    return TargetSpec(
        name=name,
        cls='person',
        height_m=1.8,
        width_m=0.5,
        points={
            'center': (0.0, 0.0, 0.0),
            'nose': (0.0, 0.0, 0.72),
            'hips': (0.0, 0.0, 0.0),
            'top': (0.0, 0.0, 0.9),
            'bottom': (0.0, 0.0, -0.9),
        },
        heading_rad=heading_rad,
        moving=False,
    )


def drone(start=(0.0, -10.0, 2.0), yaw_rad: float = math.pi / 2) -> DroneModel:
    return DroneModel(
        start_position_world=start,
        start_yaw_rad=yaw_rad,
        start_pitch_rad=0.0,
        velocity_max_m_s=6.0,
        acceleration_max_m_s2=1.0,
        jerk_max_m_s3=4.0,
        gimbal_rate_max_rad_s=0.25,
        gimbal_pitch_min_rad=-45 * DEG,
        gimbal_pitch_max_rad=60 * DEG,
        geofence=Geofence((-100.0, -100.0, 0.5), (100.0, 100.0, 40.0)),
        safety_distance_m=2.0,
    )


def cowboy_shot_plan(start=(3.0, -12.0, 2.0), duration_s: float = 12.0, solver: str = 'ipopt',
                     horizon: int = 5) -> Plan:
    """E3 sequence 1: a static actor, nose on the upper third, hips on the lower third, from the front."""
    actor = person()
    seg = Segment(
        name='cowboy-shot',
        t0_s=0.0,
        t1_s=duration_s,
        frame=(
            FrameTerm('actor', 'nose', Num(480.0), Num(180.0), 0.5, 1.0),
            FrameTerm('actor', 'hips', Num(480.0), Num(360.0), 0.5, 1.0),
        ),
        focus=FocusTerm(Binary('-', Distance('actor'), Num(3.0)), None, 10.0, 0.0),
        focal_length=FocalLengthTerm(Num(35 * MM), 10.0),
        view=(ViewTerm('actor', Num(0.0), Num(0.0), None, 500.0, 0.0),),
    )
    return Plan(
        name='cowboy-shot',
        camera=sim_camera(),
        depth_camera=DepthCameraModel(),
        drone=drone(start=start, yaw_rad=math.atan2(-start[1], -start[0])),
        controller=ControllerSettings(dt_s=0.3, horizon_steps=horizon, solver=solver),  # type: ignore[arg-type]
        targets=(actor,),
        obstacles=(),
        scene=SceneSpec(motions={'actor': Static((0.0, 0.0, 0.9))}, ground='desert'),
        segments=(seg,),
    )


def dolly_zoom_plan(solver: str = 'ipopt', horizon: int = 5) -> Plan:
    """E3: the cowboy shot, then focal length 35 → 450 mm with near = d − 3 m, far = d + ramp(5, 55) m."""
    base = cowboy_shot_plan(solver=solver, horizon=horizon)
    first = base.segments[0]
    zoom = Segment(
        name='dolly-zoom',
        t0_s=first.t1_s,
        t1_s=first.t1_s + 60.0,
        frame=first.frame,
        focus=FocusTerm(
            Binary('-', Distance('actor'), Num(3.0)),
            Binary('+', Distance('actor'), Call('ramp', (Num(5.0), Num(55.0)))),
            10.0,
            10.0,
        ),
        focal_length=FocalLengthTerm(Call('ramp', (Num(35 * MM), Num(450 * MM))), 0.75),
        view=first.view,
    )
    cactus = ObstacleSpec('cactus', 'cactus', (-2.0, -9.0, 0.0), 2.5, 0.4)
    return Plan(
        name='dolly-zoom',
        camera=base.camera,
        depth_camera=base.depth_camera,
        drone=base.drone,
        controller=base.controller,
        targets=base.targets,
        obstacles=(cactus,),
        scene=base.scene,
        segments=(first, zoom),
    )
