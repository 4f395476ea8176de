"""Foreign bags: a ROS 1 flight recorded with MAVROS and a RealSense, read through a topic map."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation

from runtime.bag import BagError, TopicMap, read_flight
from runtime.replay import replay
from shotlang.plan import Plan

NOETIC = get_typestore(Stores.ROS1_NOETIC)
NOETIC.register(get_types_from_msg('geometry_msgs/TransformStamped[] transforms', 'tf2_msgs/msg/TFMessage'))
T = NOETIC.types
START_NS = 1_700_000_000_000_000_000
W, H = 64, 36


def _header(ns: int, frame: str) -> Any:
    sec, nsec = divmod(ns, 10**9)
    return T['std_msgs/msg/Header'](seq=0, stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec),
                                    frame_id=frame)


def _odom(ns: int, p: tuple[float, float, float], yaw: float, v_body: tuple[float, float, float]) -> Any:
    x, y, z, w = Rotation.from_euler('z', yaw).as_quat()
    pose = T['geometry_msgs/msg/Pose'](position=T['geometry_msgs/msg/Point'](x=p[0], y=p[1], z=p[2]),
                                       orientation=T['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w))
    zero = T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    twist = T['geometry_msgs/msg/Twist'](linear=T['geometry_msgs/msg/Vector3'](x=v_body[0], y=v_body[1], z=v_body[2]),
                                         angular=zero)
    return T['nav_msgs/msg/Odometry'](
        header=_header(ns, 'map'), child_frame_id='base_link',
        pose=T['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
        twist=T['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=np.zeros(36)))


def _image(ns: int, encoding: str, data: np.ndarray, step: int) -> Any:
    return T['sensor_msgs/msg/Image'](header=_header(ns, 'camera_color_optical_frame'), height=H, width=W,
                                      encoding=encoding, is_bigendian=0, step=step,
                                      data=np.ascontiguousarray(data).reshape(-1).view(np.uint8))


def _info(ns: int) -> Any:
    K = np.array([[40.0, 0.0, 32.0], [0.0, 40.0, 18.0], [0.0, 0.0, 1.0]])
    roi = T['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return T['sensor_msgs/msg/CameraInfo'](header=_header(ns, 'camera_color_optical_frame'), height=H, width=W,
                                           distortion_model='plumb_bob', D=np.zeros(5), K=K.reshape(9),
                                           R=np.eye(3).reshape(9), P=np.hstack([K, np.zeros((3, 1))]).reshape(12),
                                           binning_x=0, binning_y=0, roi=roi)


PITCH_RAD = math.radians(10.0)


def _mount_tf() -> Any:
    """base_link → camera_link 10 cm ahead, 5 cm below, pitched 10° down; camera_link → its optical frame."""
    def tf(parent: str, child: str, t: tuple[float, float, float], R: np.ndarray) -> Any:
        x, y, z, w = Rotation.from_matrix(R).as_quat()
        return T['geometry_msgs/msg/TransformStamped'](
            header=_header(START_NS, parent), child_frame_id=child,
            transform=T['geometry_msgs/msg/Transform'](
                translation=T['geometry_msgs/msg/Vector3'](x=t[0], y=t[1], z=t[2]),
                rotation=T['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w)))

    c, s_ = math.cos(PITCH_RAD), math.sin(PITCH_RAD)
    pitch_down = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
    link_to_optical = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # columns: optical x, y, z
    return T['tf2_msgs/msg/TFMessage'](transforms=[
        tf('base_link', 'camera_link', (0.1, 0.0, -0.05), pitch_down),
        tf('camera_link', 'camera_color_optical_frame', (0.0, 0.0, 0.0), link_to_optical)])


def write_mavros_bag(path: Path, seconds: float = 6.0, odom_hz: float = 30.0, ned: bool = False,
                     mount_tf: bool = False, depth_encoding: str = '16UC1') -> Path:
    """Odometry at 30 Hz flying north at 1 m/s, 2 m up, heading north; RGB-D frames at 15 Hz."""
    writer = Writer1(path)
    writer.open()
    if mount_tf:
        static = writer.add_connection('/tf_static', 'tf2_msgs/msg/TFMessage', typestore=NOETIC, latching=1)
        writer.write(static, START_NS, NOETIC.serialize_ros1(_mount_tf(), 'tf2_msgs/msg/TFMessage'))
    conns = {
        'odom': writer.add_connection('/mavros/local_position/odom', 'nav_msgs/msg/Odometry', typestore=NOETIC),
        'color': writer.add_connection('/camera/color/image_raw', 'sensor_msgs/msg/Image', typestore=NOETIC),
        'depth': writer.add_connection('/camera/aligned_depth_to_color/image_raw', 'sensor_msgs/msg/Image',
                                       typestore=NOETIC),
        'info': writer.add_connection('/camera/color/camera_info', 'sensor_msgs/msg/CameraInfo', typestore=NOETIC),
        'imu': writer.add_connection('/mavros/imu/data', 'sensor_msgs/msg/Imu', typestore=NOETIC),
    }

    def put(key: str, ns: int, msg: Any) -> None:
        writer.write(conns[key], ns, NOETIC.serialize_ros1(msg, conns[key].msgtype))

    for k in range(int(seconds * odom_hz)):
        ns = START_NS + round(k / odom_hz * 1e9)
        t = k / odom_hz
        if ned:  # NED world, FRD body: north is +x, up is −z, heading north is yaw 0
            put('odom', ns, _odom(ns, (t, 0.0, -2.0), 0.0, (1.0, 0.0, 0.0)))
        else:  # ENU world, FLU body: north is +y, heading north is yaw π/2
            put('odom', ns, _odom(ns, (0.0, t, 2.0), math.pi / 2, (1.0, 0.0, 0.0)))
        if k % 2 == 0:
            rgb = np.zeros((H, W, 3), np.uint8)
            rgb[..., 0] = 255
            depth = np.full((H, W), 1500, np.uint16)
            depth[0, 0] = 0
            put('color', ns, _image(ns, 'rgb8', rgb, 3 * W))
            put('depth', ns, _image(ns, depth_encoding, depth, 2 * W))
            put('info', ns, _info(ns))
    writer.close()
    return path


@pytest.fixture(scope='module')
def mavros_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_mavros_bag(tmp_path_factory.mktemp('foreign') / 'flight.bag')


def test_topic_map_parses_roles_presets_and_conventions() -> None:
    tmap = TopicMap.parse(['preset=mavros-realsense', 'cine_image=/cam/image', 'odom_frame=ned'])
    assert tmap.topic('odom') == '/mavros/local_position/odom'
    assert tmap.topic('cine_image') == '/cam/image' and tmap.odom_frame == 'ned'


def test_topic_map_rejects_an_unknown_role() -> None:
    with pytest.raises(BagError, match="unknown topic map role 'gps'"):
        TopicMap.parse(['gps=/fix'])


def test_ros1_mavros_flight_ticks_every_plan_step(mavros_bag: Path) -> None:
    flight = read_flight(mavros_bag, TopicMap.parse(['preset=mavros-realsense']), dt_s=0.3)
    # 6 s of odometry at 30 Hz, one tick per 0.3 s.
    assert len(flight.ticks) == 20
    assert flight.ticks[1].t_s == pytest.approx(0.3, abs=1e-9)


def test_mavros_odometry_gives_enu_position_velocity_and_a_forward_camera(mavros_bag: Path) -> None:
    tick = read_flight(mavros_bag, TopicMap.parse(['preset=mavros-realsense']), dt_s=0.3).ticks[10]
    v = tick.vehicle
    assert v.p_world == pytest.approx([0.0, 3.0, 2.0], abs=1e-9)
    assert v.v_world == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)  # body forward = north
    assert v.R_wc[:, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)  # camera looks north


def test_ned_odometry_is_converted_to_enu(tmp_path: Path) -> None:
    bag = write_mavros_bag(tmp_path / 'ned.bag', seconds=1.0, ned=True)
    v = read_flight(bag, TopicMap.parse(['preset=mavros-realsense', 'odom_frame=ned']), dt_s=0.3).ticks[2].vehicle
    assert v.p_world == pytest.approx([0.0, 0.6, 2.0], abs=1e-9)
    assert v.v_world == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)
    assert v.R_wc[:, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-9) and v.R_wc[:, 2] == pytest.approx([0, 0, 1])


def test_realsense_depth_in_millimetres_becomes_metres(mavros_bag: Path) -> None:
    frame = read_flight(mavros_bag, TopicMap.parse(['preset=mavros-realsense']), dt_s=0.3).ticks[3].perception_frame
    assert frame is not None and frame.depth_m is not None
    assert (frame.depth_m[5, 5], frame.depth_m[0, 0]) == (1.5, 0.0)
    assert frame.K[0, 0] == 40.0 and frame.rgb[0, 0].tolist() == [255, 0, 0]


def test_foreign_bag_replays_against_a_script_with_the_plan_lens(mavros_bag: Path, plan: Plan) -> None:
    res = replay(mavros_bag, plan, topic_map=['preset=mavros-realsense'], report=False)
    assert len(res.ticks) == 20 and res.summary is not None
    assert res.ticks[0].segment == 'cowboy-shot' and res.ticks[0].vehicle.focal_length_m == pytest.approx(0.035)
    assert f'{mavros_bag}: topic /lens missing: lens taken as fixed at f=35 mm, F=8 m, A=f/4' in res.problems


def test_foreign_bag_without_topic_map_has_nothing_to_replay(mavros_bag: Path, plan: Plan) -> None:
    from runtime.replay import ReplayError

    with pytest.raises(ReplayError, match='no odometry on /drone/odom'):
        replay(mavros_bag, plan, report=False)


def test_one_topic_can_serve_two_roles(mavros_bag: Path) -> None:
    tmap = TopicMap.parse(['preset=mavros-realsense', 'cine_image=/camera/color/image_raw',
                           'cine_info=/camera/color/camera_info'])
    tick = read_flight(mavros_bag, tmap, dt_s=0.3).ticks[0]
    assert tick.cine_frame is not None and tick.perception_frame is not None
    assert tick.cine_frame.rgb.shape == tick.perception_frame.rgb.shape == (36, 64, 3)


def test_realsense_optical_frame_on_a_tf_mount_gives_the_camera_pose(tmp_path: Path) -> None:
    bag = write_mavros_bag(tmp_path / 'tf.bag', seconds=1.0, mount_tf=True)
    flight = read_flight(bag, TopicMap.parse(['preset=mavros-realsense']), dt_s=0.3)
    frame = flight.ticks[1].perception_frame
    assert frame is not None and not any('no tf from' in p for p in flight.problems)
    # Heading north, pitched 10° down: the optical axis is (0, cos 10°, −sin 10°) = (0, 0.9848, −0.1736).
    assert frame.R_wc[:, 0] == pytest.approx([0.0, 0.98481, -0.17365], abs=1e-5)
    assert frame.R_wc[:, 2] == pytest.approx([0.0, 0.17365, 0.98481], abs=1e-5)
    # 10 cm ahead (north) and 5 cm below the body origin at (0, 0.3, 2).
    assert frame.p_world == pytest.approx([0.0, 0.4, 1.95], abs=1e-9)
    assert flight.ticks[1].vehicle.R_wc == pytest.approx(frame.R_wc)


def test_camera_without_a_tf_mount_is_taken_along_the_body_axis(mavros_bag: Path) -> None:
    flight = read_flight(mavros_bag, TopicMap.parse(['preset=mavros-realsense']), dt_s=0.3)
    assert (f'{mavros_bag}: no tf from base_link to camera_color_optical_frame of /camera/color/image_raw: '
            'camera taken along the body x axis (camera_pitch_deg)') in flight.problems


def test_bag_info_of_a_foreign_ros1_bag(mavros_bag: Path) -> None:
    from runtime.bag import bag_info

    lines = bag_info(mavros_bag).splitlines()
    assert 'format:   ROS 1' in lines and 'script:   (none stored)' in lines
    assert ['/mavros/local_position/odom', '180', 'nav_msgs/msg/Odometry'] in [line.split() for line in lines]


def test_depth_in_an_unknown_encoding_keeps_the_colour_and_says_so(tmp_path: Path) -> None:
    bag = write_mavros_bag(tmp_path / 'rgb16.bag', seconds=0.5, depth_encoding='8UC1')
    flight = read_flight(bag, TopicMap.parse(['preset=mavros-realsense']), dt_s=0.3)
    frame = flight.ticks[0].perception_frame
    assert frame is not None and frame.depth_m is None
    assert ("perception_depth: depth encoding '8UC1' is not supported (32FC1 in m, 16UC1 in mm); "
            'frames kept without depth') in flight.problems
