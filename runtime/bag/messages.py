"""Project objects to ROS messages and back (rosbags message classes of :func:`types.typestore`).

Frames: ``world`` (ENU), ``drone`` (position of the camera, heading of the camera), ``gimbal``
(camera body FLU) and the optical frames ``camera`` / ``perception_camera`` (x right, y down,
z forward).  Stamps are integer nanoseconds: ``t0_ns`` (plan time 0) plus the capture time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from runtime.bag.errors import BagError
from runtime.bag.types import typestore
from runtime.frame import CameraFrame, Detection
from runtime.state import TargetState, VehicleState
from runtime.tick import SolveSummary

Array = NDArray[np.float64]

WORLD = 'world'
DRONE = 'drone'
GIMBAL = 'gimbal'
CINE_OPTICAL = 'camera'
PERCEPTION_OPTICAL = 'perception_camera'

#: Rows: optical axes in the camera body frame (x_opt = −y_b, y_opt = −z_b, z_opt = x_b).
BODY_TO_OPTICAL = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
#: Rotation of the optical frame in the body frame (columns: optical axes in body coordinates).
R_BODY_OPTICAL = BODY_TO_OPTICAL.T

#: The five cost terms of the paper's objective, in MpcStatus field order.
COST_TERMS = ('dof', 'im', 'p', 'f', 'total')


def _t() -> Any:
    return typestore().types


def stamp(stamp_ns: int) -> Any:
    """builtin_interfaces/Time of integer nanoseconds."""
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return _t()['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec)


def stamp_ns_of(time_msg: Any) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time (ROS 1 time too)."""
    return int(time_msg.sec) * 1_000_000_000 + int(time_msg.nanosec)


def header(stamp_ns: int, frame_id: str = '') -> Any:
    """std_msgs/Header."""
    return _t()['std_msgs/msg/Header'](stamp=stamp(stamp_ns), frame_id=frame_id)


def quaternion(R: Array) -> Any:
    """geometry_msgs/Quaternion of a rotation matrix (all NaN for a non-finite one: a failure stays visible)."""
    R = np.asarray(R, dtype=float)
    if not np.all(np.isfinite(R)):
        nan = math.nan
        return _t()['geometry_msgs/msg/Quaternion'](x=nan, y=nan, z=nan, w=nan)
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return _t()['geometry_msgs/msg/Quaternion'](x=float(x), y=float(y), z=float(z), w=float(w))


def rotation(q: Any) -> Array:
    """Rotation matrix of a geometry_msgs/Quaternion (identity for all zeros, NaN for a non-finite one)."""
    xyzw = np.array([q.x, q.y, q.z, q.w], dtype=float)
    if not np.all(np.isfinite(xyzw)):
        return np.full((3, 3), np.nan)
    if not np.any(xyzw):
        return np.eye(3)
    return Rotation.from_quat(xyzw).as_matrix()


def point(p: Array | Sequence[float]) -> Any:
    """geometry_msgs/Point."""
    return _t()['geometry_msgs/msg/Point'](x=float(p[0]), y=float(p[1]), z=float(p[2]))


def vector3(v: Array | Sequence[float]) -> Any:
    """geometry_msgs/Vector3."""
    return _t()['geometry_msgs/msg/Vector3'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def xyz(msg: Any) -> Array:
    """(3,) array of a Point or Vector3."""
    return np.array([msg.x, msg.y, msg.z], dtype=float)


def pose(p: Array, R: Array) -> Any:
    """geometry_msgs/Pose."""
    return _t()['geometry_msgs/msg/Pose'](position=point(p), orientation=quaternion(R))


def heading_rotation(R_wc: Array) -> Array:
    """The drone's rotation: the camera's heading (yaw about world z) with no pitch or roll."""
    forward = R_wc[:, 0]
    yaw = math.atan2(forward[1], forward[0]) if abs(forward[0]) + abs(forward[1]) > 1e-12 else 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(stamp_ns: int, parent: str, child: str, p: Array, R: Array) -> Any:
    """geometry_msgs/TransformStamped placing ``child`` at ``p``, ``R`` in ``parent``."""
    T = _t()
    tf = T['geometry_msgs/msg/Transform'](translation=vector3(p), rotation=quaternion(R))
    return T['geometry_msgs/msg/TransformStamped'](header=header(stamp_ns, parent), child_frame_id=child,
                                                   transform=tf)


def tf_message(transforms: Sequence[Any]) -> Any:
    """tf2_msgs/TFMessage."""
    return _t()['tf2_msgs/msg/TFMessage'](transforms=list(transforms))


def vehicle_transforms(stamp_ns: int, vehicle: VehicleState) -> list[Any]:
    """world → drone (position, heading) and drone → gimbal (the rest of the camera rotation)."""
    R_wd = heading_rotation(vehicle.R_wc)
    return [
        transform(stamp_ns, WORLD, DRONE, vehicle.p_world, R_wd),
        transform(stamp_ns, DRONE, GIMBAL, np.zeros(3), R_wd.T @ vehicle.R_wc),
    ]


def odometry(stamp_ns: int, vehicle: VehicleState) -> Any:
    """nav_msgs/Odometry of the drone: pose in world, twist in the drone frame (ROS convention)."""
    T = _t()
    R_wd = heading_rotation(vehicle.R_wc)
    zeros = np.zeros(36)
    twist = T['geometry_msgs/msg/Twist'](linear=vector3(R_wd.T @ vehicle.v_world), angular=vector3(np.zeros(3)))
    return T['nav_msgs/msg/Odometry'](
        header=header(stamp_ns, WORLD),
        child_frame_id=DRONE,
        pose=T['geometry_msgs/msg/PoseWithCovariance'](pose=pose(vehicle.p_world, R_wd), covariance=zeros),
        twist=T['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=zeros.copy()),
    )


def lens_state(stamp_ns: int, vehicle: VehicleState, coc_m: float) -> Any:
    """shotlang_msgs/LensState with the depth of field of the vehicle's lens (paper §IV-B)."""
    from runtime import optics

    f, F, A = vehicle.focal_length_m, vehicle.focus_distance_m, vehicle.aperture_fnum
    return _t()['shotlang_msgs/msg/LensState'](
        header=header(stamp_ns, CINE_OPTICAL),
        focal_length_m=float(f),
        focus_distance_m=float(F),
        aperture_fnum=float(A),
        near_limit_m=float(optics.near_limit_m(f, F, A, coc_m)),
        far_limit_m=float(optics.far_limit_m(f, F, A, coc_m)),
        hyperfocal_m=float(optics.hyperfocal_m(f, A, coc_m)),
    )


def sequence(stamp_ns: int, name: str, index: int, t0_s: float, t1_s: float, t_s: float) -> Any:
    """shotlang_msgs/Sequence."""
    duration = t1_s - t0_s
    progress = min(1.0, max(0.0, (t_s - t0_s) / duration)) if duration > 0 else 0.0
    return _t()['shotlang_msgs/msg/Sequence'](header=header(stamp_ns), name=name, index=index, t0_s=float(t0_s),
                                              t1_s=float(t1_s), plan_time_s=float(t_s), progress=progress)


def mpc_status(stamp_ns: int, solve: SolveSummary) -> Any:
    """shotlang_msgs/MpcStatus: status, iterations, time and each cost term (NaN when absent)."""
    extra = {k: v for k, v in solve.cost_terms.items() if k not in COST_TERMS}
    costs = {f'cost_{k}': float(solve.cost_terms.get(k, math.nan)) for k in COST_TERMS}
    return _t()['shotlang_msgs/msg/MpcStatus'](
        header=header(stamp_ns), status=solve.status, iterations=int(solve.iterations),
        solved_by=solve.solved_by, solve_time_s=float(solve.solve_time_s), **costs,
        extra_cost_names=list(extra), extra_cost_values=np.array(list(extra.values()), dtype=np.float64),
    )


def mpc_plan(stamp_ns: int, solve: SolveSummary, dt_s: float, R_wc: Array) -> Any:
    """nav_msgs/Path of the planned drone positions, one pose every ΔT from the tick's stamp."""
    T = _t()
    poses = [
        T['geometry_msgs/msg/PoseStamped'](header=header(stamp_ns + round(k * dt_s * 1e9), WORLD),
                                           pose=pose(p, R_wc))
        for k, p in enumerate(np.asarray(solve.p_world_plan, dtype=float).reshape(-1, 3))
    ]
    return T['nav_msgs/msg/Path'](header=header(stamp_ns, WORLD), poses=poses)


def solve_summary(status: Any, path: Any | None) -> SolveSummary:
    """SolveSummary of an MpcStatus and the Path recorded at the same tick."""
    costs = {k: float(getattr(status, f'cost_{k}')) for k in COST_TERMS}
    costs = {k: v for k, v in costs.items() if not math.isnan(v)}
    costs.update(zip(status.extra_cost_names, (float(v) for v in status.extra_cost_values), strict=True))
    plan = (np.array([xyz(ps.pose.position) for ps in path.poses], dtype=float).reshape(-1, 3)
            if path is not None else np.zeros((0, 3)))
    # Bags recorded before MpcStatus had solved_by decode with their own definition, without it.
    return SolveSummary(status=status.status, iterations=int(status.iterations),
                        solve_time_s=float(status.solve_time_s), cost_terms=costs, p_world_plan=plan,
                        solved_by=str(getattr(status, 'solved_by', '')))


def target_array(stamp_ns: int, targets: Sequence[TargetState], classes: dict[str, str],
                 lost: Sequence[str] = ()) -> Any:
    """shotlang_msgs/TargetEstimateArray (world frame), with the names of lost tracks."""
    T = _t()
    items = []
    for tgt in targets:
        cov = tgt.covariance
        items.append(T['shotlang_msgs/msg/TargetEstimate'](
            name=tgt.name, cls=classes.get(tgt.name, ''), pose=pose(tgt.p_world, tgt.R_wt),
            velocity=vector3(tgt.v_world),
            position_covariance=(np.asarray(cov, dtype=float).reshape(9) if cov is not None else np.zeros(9)),
            has_covariance=cov is not None,
        ))
    return T['shotlang_msgs/msg/TargetEstimateArray'](header=header(stamp_ns, WORLD), targets=items, lost=list(lost))


def targets_of(msg: Any) -> tuple[TargetState, ...]:
    """TargetStates of a TargetEstimateArray."""
    return tuple(
        TargetState(
            name=t.name, p_world=xyz(t.pose.position), v_world=xyz(t.velocity), R_wt=rotation(t.pose.orientation),
            covariance=np.asarray(t.position_covariance, dtype=float).reshape(3, 3).copy() if t.has_covariance else None,
        )
        for t in msg.targets
    )


def detection_array(stamp_ns: int, detections: Sequence[Detection]) -> Any:
    """shotlang_msgs/DetectionArray."""
    T = _t()
    items = [T['shotlang_msgs/msg/Detection'](cls=d.cls, score=float(d.score), u_min_px=float(d.u_min_px),
                                               v_min_px=float(d.v_min_px), u_max_px=float(d.u_max_px),
                                               v_max_px=float(d.v_max_px), camera=d.camera)
             for d in detections]
    return T['shotlang_msgs/msg/DetectionArray'](header=header(stamp_ns), detections=items)


def detections_of(msg: Any) -> tuple[Detection, ...]:
    """Detections of a DetectionArray."""
    return tuple(Detection(d.cls, float(d.score), float(d.u_min_px), float(d.v_min_px), float(d.u_max_px),
                           float(d.v_max_px), d.camera) for d in msg.detections)


def setpoint_array(stamp_ns: int, t0_ns: int, setpoints: Sequence[VehicleState]) -> Any:
    """shotlang_msgs/VehicleSetpointArray, each setpoint stamped with its own time."""
    T = _t()
    items = [T['shotlang_msgs/msg/VehicleSetpoint'](
        header=header(t0_ns + round(s.t_s * 1e9), WORLD), position=point(s.p_world), velocity=vector3(s.v_world),
        orientation=quaternion(s.R_wc), focal_length_m=float(s.focal_length_m),
        focus_distance_m=float(s.focus_distance_m), aperture_fnum=float(s.aperture_fnum))
        for s in setpoints]
    return T['shotlang_msgs/msg/VehicleSetpointArray'](header=header(stamp_ns, WORLD), setpoints=items)


def setpoints_of(msg: Any, t0_ns: int) -> tuple[VehicleState, ...]:
    """VehicleStates of a VehicleSetpointArray (plan time from ``t0_ns``)."""
    return tuple(VehicleState(t_s=(stamp_ns_of(s.header.stamp) - t0_ns) * 1e-9, p_world=xyz(s.position),
                              v_world=xyz(s.velocity), R_wc=rotation(s.orientation),
                              focal_length_m=float(s.focal_length_m), focus_distance_m=float(s.focus_distance_m),
                              aperture_fnum=float(s.aperture_fnum))
                 for s in msg.setpoints)


def camera_info(stamp_ns: int, frame_id: str, K: Array, width: int, height: int) -> Any:
    """sensor_msgs/CameraInfo of a distortion-free camera with calibration ``K`` (P = [K | 0])."""
    T = _t()
    K = np.asarray(K, dtype=float)
    P = np.zeros((3, 4))
    P[:, :3] = K
    roi = T['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return T['sensor_msgs/msg/CameraInfo'](
        header=header(stamp_ns, frame_id), height=int(height), width=int(width), distortion_model='plumb_bob',
        d=np.zeros(5), k=K.reshape(9).copy(), r=np.eye(3).reshape(9), p=P.reshape(12), binning_x=0, binning_y=0,
        roi=roi,
    )


def K_of(info: Any) -> Array:
    """3×3 calibration matrix of a CameraInfo."""
    k = info.k if hasattr(info, 'k') else info.K  # ROS 2 spells it k, ROS 1 K
    return np.asarray(k, dtype=float).reshape(3, 3).copy()


def image_rgb(stamp_ns: int, frame_id: str, rgb: NDArray[np.uint8]) -> Any:
    """sensor_msgs/Image, rgb8."""
    h, w = rgb.shape[:2]
    data = np.ascontiguousarray(rgb, dtype=np.uint8).reshape(-1)
    return _t()['sensor_msgs/msg/Image'](header=header(stamp_ns, frame_id), height=h, width=w, encoding='rgb8',
                                         is_bigendian=0, step=3 * w, data=data)


def image_depth(stamp_ns: int, frame_id: str, depth_m: NDArray[np.float32]) -> Any:
    """sensor_msgs/Image, 32FC1 in metres (0 = no measurement)."""
    h, w = depth_m.shape
    data = np.ascontiguousarray(depth_m, dtype='<f4').reshape(-1).view(np.uint8)
    return _t()['sensor_msgs/msg/Image'](header=header(stamp_ns, frame_id), height=h, width=w, encoding='32FC1',
                                         is_bigendian=0, step=4 * w, data=data)


def compressed_rgb(stamp_ns: int, frame_id: str, rgb: NDArray[np.uint8], quality: int = 90) -> Any:
    """sensor_msgs/CompressedImage, JPEG."""
    ok, buf = cv2.imencode('.jpg', cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        msg = f'JPEG encoding of a {rgb.shape} image failed'
        raise BagError(msg)
    return _t()['sensor_msgs/msg/CompressedImage'](header=header(stamp_ns, frame_id), format='jpeg',
                                                   data=buf.reshape(-1))


def rgb_of(msg: Any) -> NDArray[np.uint8]:
    """(H, W, 3) RGB of an Image (rgb8, bgr8, mono8, rgba8, bgra8) or CompressedImage."""
    if hasattr(msg, 'format'):
        img = cv2.imdecode(np.asarray(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            bad = f'compressed image ({msg.format!r}) could not be decoded'
            raise BagError(bad)
        return np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), dtype=np.uint8)
    h, w, enc = int(msg.height), int(msg.width), msg.encoding.lower()
    channels = {'rgb8': 3, 'bgr8': 3, 'mono8': 1, 'rgba8': 4, 'bgra8': 4}
    if enc not in channels:
        unknown = f'image encoding {msg.encoding!r} is not supported (rgb8, bgr8, rgba8, bgra8, mono8)'
        raise BagError(unknown)
    n = channels[enc]
    step = int(msg.step) or w * n
    raw = np.asarray(msg.data, dtype=np.uint8).reshape(h, step)[:, : w * n].reshape(h, w, n)
    if enc == 'rgb8':
        out = raw
    elif enc == 'mono8':
        out = np.repeat(raw, 3, axis=2)
    elif enc == 'bgr8':
        out = raw[:, :, ::-1]
    else:
        out = raw[:, :, [0, 1, 2]] if enc == 'rgba8' else raw[:, :, [2, 1, 0]]
    return np.asarray(out, dtype=np.uint8)


def depth_of(msg: Any) -> NDArray[np.float32]:
    """(H, W) depth in metres of a 32FC1 (m) or 16UC1 (mm) image; NaN and 0 become 0 (no measurement)."""
    h, w, enc = int(msg.height), int(msg.width), msg.encoding.upper()
    endian = '>' if msg.is_bigendian else '<'
    if enc == '32FC1':
        dtype, scale = np.dtype(f'{endian}f4'), 1.0
    elif enc in ('16UC1', 'MONO16'):
        dtype, scale = np.dtype(f'{endian}u2'), 1000.0  # mm per m
    else:
        unknown = f'depth encoding {msg.encoding!r} is not supported (32FC1 in m, 16UC1 in mm)'
        raise BagError(unknown)
    step = int(msg.step) or w * dtype.itemsize
    rows = np.asarray(msg.data, dtype=np.uint8).reshape(h, step)[:, : w * dtype.itemsize]
    depth = np.ascontiguousarray(rows).view(dtype).reshape(h, w).astype(np.float32)
    if scale != 1.0:
        depth /= np.float32(scale)  # division, so 1500 mm is exactly 1.5 m
    depth[~np.isfinite(depth)] = 0.0
    return depth


def string(text: str) -> Any:
    """std_msgs/String."""
    return _t()['std_msgs/msg/String'](data=text)


def frame_of(rgb: NDArray[np.uint8], depth: NDArray[np.float32] | None, K: Array, stamp_s: float, camera: str,
             R_wc: Array, p_world: Array) -> CameraFrame:
    """A CameraFrame from decoded images (views of the message buffers, not copies)."""
    return CameraFrame(stamp_s=stamp_s, camera=camera, rgb=np.asarray(rgb, dtype=np.uint8),
                       depth_m=None if depth is None else np.asarray(depth, dtype=np.float32),
                       K=np.asarray(K, dtype=float), R_wc=np.asarray(R_wc, dtype=float),
                       p_world=np.asarray(p_world, dtype=float))
