"""The recorder writes a bag standard tools read, with standard types, stamps and QoS."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability

from runtime.bag import BagError, Recorder
from runtime.bag.types import custom_msg_files, typestore
from runtime.tick import Tick
from shotlang.plan import Plan
from tests.runtime.bag.conftest import record
from tests.runtime.bag.flights import T0_NS

STANDARD_TYPES = {
    '/cine/image': 'sensor_msgs/msg/Image',
    '/cine/camera_info': 'sensor_msgs/msg/CameraInfo',
    '/perception/color': 'sensor_msgs/msg/Image',
    '/perception/depth': 'sensor_msgs/msg/Image',
    '/perception/camera_info': 'sensor_msgs/msg/CameraInfo',
    '/drone/odom': 'nav_msgs/msg/Odometry',
    '/tf': 'tf2_msgs/msg/TFMessage',
    '/tf_static': 'tf2_msgs/msg/TFMessage',
    '/mpc/plan': 'nav_msgs/msg/Path',
    '/markers': 'visualization_msgs/msg/MarkerArray',
    '/cine/annotations': 'foxglove_msgs/msg/ImageAnnotations',
    '/lens': 'shotlang_msgs/msg/LensState',
    '/mpc/status': 'shotlang_msgs/msg/MpcStatus',
    '/targets/estimates': 'shotlang_msgs/msg/TargetEstimateArray',
    '/targets/truth': 'shotlang_msgs/msg/TargetEstimateArray',
    '/sequence': 'shotlang_msgs/msg/Sequence',
    '/shot/script': 'std_msgs/msg/String',
    '/shot/plan': 'std_msgs/msg/String',
}


def _messages(path: Path, topic: str) -> list[tuple[int, object]]:
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [(ns, reader.deserialize(raw, c.msgtype)) for c, ns, raw in reader.messages(connections=conns)]


def test_bag_opens_with_rosbags_reader_and_topics_have_the_standard_types(recorded: Path) -> None:
    with AnyReader([recorded]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert {t: types.get(t) for t in STANDARD_TYPES} == STANDARD_TYPES
    assert counts['/drone/odom'] == 50
    assert counts['/shot/plan'] == 1


def test_one_storage_file_per_flight(recorded: Path) -> None:
    assert sorted(p.name for p in recorded.iterdir()) == ['flight.mcap', 'metadata.yaml']


def test_tf_static_script_and_plan_are_offered_transient_local(recorded: Path) -> None:
    with AnyReader([recorded]) as reader:
        qos = {c.topic: [q.durability for q in c.ext.offered_qos_profiles] for c in reader.connections}  # type: ignore[union-attr]
    assert qos['/tf_static'] == [QosDurability.TRANSIENT_LOCAL]
    assert qos['/shot/plan'] == [QosDurability.TRANSIENT_LOCAL]
    assert qos['/drone/odom'] == []


def test_header_stamp_is_the_capture_time(recorded: Path) -> None:
    msgs = _messages(recorded, '/drone/odom')
    ns, odom = msgs[10]
    expected = T0_NS + 3_000_000_000  # tick 10 at 10 * 0.3 s
    assert (ns, odom.header.stamp.sec, odom.header.stamp.nanosec) == (expected, expected // 10**9, 0)  # type: ignore[attr-defined]


def test_tf_chain_goes_world_drone_gimbal_and_camera_is_static(recorded: Path) -> None:
    tf = _messages(recorded, '/tf')[0][1]
    static = _messages(recorded, '/tf_static')[0][1]
    pairs = [(t.header.frame_id, t.child_frame_id) for t in tf.transforms]  # type: ignore[attr-defined]
    static_pairs = [(t.header.frame_id, t.child_frame_id) for t in static.transforms]  # type: ignore[attr-defined]
    assert pairs == [('world', 'drone'), ('drone', 'gimbal')]
    assert static_pairs == [('gimbal', 'camera'), ('gimbal', 'perception_camera')]


def test_camera_info_k_follows_the_focal_length(recorded: Path) -> None:
    infos = _messages(recorded, '/cine/camera_info')
    # βx = 960 px / 23.76 mm; f = 35 mm + 1 mm/s · t: 1414.14 px at t = 0, 1454.55 px at t = 1.2 s.
    assert infos[0][1].k[0] == pytest.approx(1414.1414, rel=1e-6)  # type: ignore[attr-defined]
    assert infos[4][1].k[0] == pytest.approx(960 / 23.76e-3 * 0.0362, rel=1e-6)  # type: ignore[attr-defined]


def test_lens_state_carries_the_depth_of_field(recorded: Path) -> None:
    lens = _messages(recorded, '/lens')[0][1]
    # f = 35 mm, F = 9 m, f/4, c = 0.03 mm: H = f²/(A c) + f = 10.2433 m;
    # Dn = F(H − f)/(H + F − 2f) = 4.7918 m, Df = F(H − f)/(H − F) = 73.894 m.
    assert lens.hyperfocal_m == pytest.approx(10.24333, rel=1e-5)  # type: ignore[attr-defined]
    assert lens.near_limit_m == pytest.approx(4.79183, rel=1e-5)  # type: ignore[attr-defined]
    assert lens.far_limit_m == pytest.approx(73.8941, rel=1e-5)  # type: ignore[attr-defined]


def test_depth_is_32fc1_in_metres(recorded: Path) -> None:
    depth = _messages(recorded, '/perception/depth')[0][1]
    values = np.frombuffer(depth.data.tobytes(), '<f4').reshape(depth.height, depth.width)  # type: ignore[attr-defined]
    assert depth.encoding == '32FC1'  # type: ignore[attr-defined]
    assert (values[0, 0], values[1, 0], values[1, -1]) == (0.0, 1.0, 20.0)


def test_script_and_compiled_plan_are_stored(recorded: Path, plan: Plan) -> None:
    stored = _messages(recorded, '/shot/plan')[0][1]
    assert Plan.from_json(stored.data) == plan  # type: ignore[attr-defined]


def test_annotations_show_the_goal_points_and_the_thirds_grid(recorded: Path) -> None:
    ann = _messages(recorded, '/cine/annotations')[0][1]
    goals = [(c.position.x, c.position.y) for c in ann.circles]  # type: ignore[attr-defined]
    grid = ann.points[0]  # type: ignore[attr-defined]
    assert goals == [(480.0, 180.0), (480.0, 360.0)]
    assert (grid.type, len(grid.points), grid.points[0].x) == (4, 8, 320.0)


def test_annotations_box_the_target_where_it_projects(recorded: Path, plan: Plan, flight_ticks: list[Tick]) -> None:
    from runtime import optics

    ann = _messages(recorded, '/cine/annotations')[0][1]
    box = [p for p in ann.points if p.type == 2][0]  # type: ignore[attr-defined]
    us, vs = [q.x for q in box.points], [q.y for q in box.points]
    tick = flight_ticks[0]
    K = optics.calibration_matrix(plan.camera, tick.vehicle.focal_length_m)
    u, v, _ = optics.project(tick.targets_true[0].p_world, tick.vehicle.p_world, tick.vehicle.R_wc, K)
    assert min(us) < u < max(us) and min(vs) < v < max(vs)  # the box holds the centre
    # 1.8 m tall at 12.4 m with fy = 1414 px: about 205 px (a little more for the box's depth).
    assert 200.0 < max(vs) - min(vs) < 230.0


def test_perception_annotations_box_the_detections(recorded: Path) -> None:
    ann = _messages(recorded, '/perception/annotations')[0][1]
    box = ann.points[0]  # type: ignore[attr-defined]
    assert [(q.x, q.y) for q in box.points] == [(10.0, 5.0), (20.0, 5.0), (20.0, 25.0), (10.0, 25.0)]
    assert ann.texts[0].text == 'person 0.90'  # type: ignore[attr-defined]


def test_markers_draw_frustum_dof_planes_targets_and_obstacles(recorded: Path) -> None:
    arr = _messages(recorded, '/markers')[0][1]
    assert sorted({mk.ns for mk in arr.markers}) == ['dof', 'estimates', 'frustum', 'obstacles', 'targets']  # type: ignore[attr-defined]


def test_custom_types_come_from_the_msg_files() -> None:
    names = set(custom_msg_files())
    assert {'shotlang_msgs/msg/LensState', 'shotlang_msgs/msg/MpcStatus', 'shotlang_msgs/msg/TargetEstimate',
            'shotlang_msgs/msg/TargetEstimateArray', 'shotlang_msgs/msg/Sequence'} <= names
    assert names <= set(typestore().fielddefs)


def test_compressed_images_are_jpeg(tmp_path: Path, plan: Plan, flight_ticks: list[Tick]) -> None:
    bag = record(tmp_path / 'jpeg', plan, flight_ticks[:3], image_format='compressed')
    with AnyReader([bag]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types['/cine/image'] == 'sensor_msgs/msg/CompressedImage'
    assert _messages(bag, '/cine/image')[0][1].format == 'jpeg'  # type: ignore[attr-defined]


def test_compressed_images_read_back_within_jpeg_error(tmp_path: Path, plan: Plan, flight_ticks: list[Tick]) -> None:
    from runtime.bag import read_flight

    bag = record(tmp_path / 'jpeg', plan, flight_ticks[:3], image_format='compressed')
    back = read_flight(bag).ticks[2].cine_frame
    orig = flight_ticks[2].cine_frame
    assert back is not None and orig is not None and back.rgb.shape == orig.rgb.shape
    assert float(np.mean(np.abs(back.rgb.astype(float) - orig.rgb.astype(float)))) < 3.0  # of 255


def test_sqlite3_storage_is_selectable(tmp_path: Path, plan: Plan, flight_ticks: list[Tick]) -> None:
    bag = record(tmp_path / 'db', plan, flight_ticks[:3], storage='sqlite3')
    assert (bag / 'db.db3').exists()
    assert len(_messages(bag, '/drone/odom')) == 3


def test_recorder_refuses_to_overwrite_a_bag(recorded: Path, plan: Plan) -> None:
    with pytest.raises(BagError, match='cannot create bag'):
        Recorder(recorded, plan).open()


def test_recorder_rejects_an_unknown_storage(tmp_path: Path, plan: Plan) -> None:
    with pytest.raises(BagError, match="unknown bag storage 'zip'"):
        Recorder(tmp_path / 'x', plan, storage='zip')  # type: ignore[arg-type]


def test_far_limit_past_the_hyperfocal_distance_is_infinite(tmp_path: Path, plan: Plan,
                                                            flight_ticks: list[Tick]) -> None:
    from dataclasses import replace

    far = replace(flight_ticks[0], vehicle=replace(flight_ticks[0].vehicle, focus_distance_m=20.0))
    bag = record(tmp_path / 'far', plan, [far])
    assert math.isinf(_messages(bag, '/lens')[0][1].far_limit_m)  # type: ignore[attr-defined]


def test_chunk_compression_shrinks_the_bag_and_reads_back(tmp_path: Path, plan: Plan,
                                                           flight_ticks: list[Tick]) -> None:
    from runtime.bag import read_flight

    packed = record(tmp_path / 'zstd', plan, flight_ticks[:10])
    plain = record(tmp_path / 'plain', plan, flight_ticks[:10], compress=False)
    size = {p.name: sum(f.stat().st_size for f in p.iterdir()) for p in (packed, plain)}
    assert size['zstd'] < 0.8 * size['plain']
    back = read_flight(packed).ticks
    assert len(back) == 10 and np.array_equal(back[9].cine_frame.rgb, flight_ticks[9].cine_frame.rgb)  # type: ignore[union-attr]


def test_a_failed_write_is_one_bag_error_naming_bag_and_tick(tmp_path: Path, plan: Plan, flight_ticks: list[Tick],
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    rec = Recorder(tmp_path / 'full', plan)
    rec.open()

    def disk_full(*_: object) -> None:
        raise OSError(28, 'No space left on device')

    monkeypatch.setattr(rec, '_write', disk_full)
    with pytest.raises(BagError, match=r'full: writing the tick at t=0\.900 s failed: No space left on device'):
        rec.write_tick(flight_ticks[3])
    monkeypatch.undo()
    rec.close()
