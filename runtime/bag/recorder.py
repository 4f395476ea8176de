"""Flight recorder: every Tick of a run into one ROS 2 bag (MCAP by default) that viewers open as is.

Each message is stamped with its capture time (``t0_ns`` + plan time).  After every tick the
pending MCAP chunk is closed and the file flushed (sqlite3: committed), so a crash loses at
most the tick being written; :func:`runtime.bag.recovery.recover` indexes what is left.
"""

from __future__ import annotations

import atexit
import time
import weakref
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

import numpy as np
from rosbags.interfaces import Connection, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, WriterError

from runtime.bag import messages as m
from runtime.bag import overlays
from runtime.bag.errors import BagError
from runtime.bag.types import typestore
from runtime.frame import CameraFrame
from runtime.tick import Tick
from shotlang.plan import Plan

_INFINITE = QosTime(2147483647, 4294967295)
#: Transient-local ("latched") QoS, offered on /tf_static and the shot's script and plan.
LATCHED = [Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, _INFINITE,
               _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, avoid_ros_namespace_conventions=False)]

#: Topic → message type of everything the recorder writes.
TOPICS: dict[str, str] = {
    '/shot/script': 'std_msgs/msg/String',
    '/shot/plan': 'std_msgs/msg/String',
    '/tf_static': 'tf2_msgs/msg/TFMessage',
    '/tf': 'tf2_msgs/msg/TFMessage',
    '/sequence': 'shotlang_msgs/msg/Sequence',
    '/drone/odom': 'nav_msgs/msg/Odometry',
    '/drone/setpoints': 'shotlang_msgs/msg/VehicleSetpointArray',
    '/lens': 'shotlang_msgs/msg/LensState',
    '/mpc/status': 'shotlang_msgs/msg/MpcStatus',
    '/mpc/plan': 'nav_msgs/msg/Path',
    '/targets/truth': 'shotlang_msgs/msg/TargetEstimateArray',
    '/targets/estimates': 'shotlang_msgs/msg/TargetEstimateArray',
    '/perception/detections': 'shotlang_msgs/msg/DetectionArray',
    '/cine/image': 'sensor_msgs/msg/Image',
    '/cine/camera_info': 'sensor_msgs/msg/CameraInfo',
    '/cine/depth': 'sensor_msgs/msg/Image',
    '/perception/color': 'sensor_msgs/msg/Image',
    '/perception/depth': 'sensor_msgs/msg/Image',
    '/perception/camera_info': 'sensor_msgs/msg/CameraInfo',
    '/markers': 'visualization_msgs/msg/MarkerArray',
    '/cine/annotations': 'foxglove_msgs/msg/ImageAnnotations',
    '/perception/annotations': 'foxglove_msgs/msg/ImageAnnotations',
}
_LATCHED_TOPICS = frozenset({'/tf_static', '/shot/script', '/shot/plan'})

_STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}


def _close_at_exit(ref: weakref.ref[Recorder]) -> None:
    rec = ref()
    if rec is not None:
        rec.close()


class Recorder:
    """Writes Ticks of one flight into a ROS 2 bag directory at ``path``.

    ``image_format`` 'raw' stores sensor_msgs/Image (rgb8), 'compressed' sensor_msgs/CompressedImage
    (JPEG) for the colour images; depth is always 32FC1 in metres.  ``start_time_ns`` is the
    stamp of plan time 0 (default: the wall clock when the recorder opens).  The cine camera's
    aligned depth (/cine/depth, 2 MB a frame at 960×540) is only kept with ``cine_depth``.
    ``compress`` zstd-compresses the MCAP chunks (half the size of a take with images, at no
    measurable cost in writing or reading; sqlite3 bags are not compressed).
    """

    def __init__(self, path: str | Path, plan: Plan, storage: Literal['mcap', 'sqlite3'] = 'mcap',
                 image_format: Literal['raw', 'compressed'] = 'raw', start_time_ns: int | None = None,
                 overlays: bool = True, cine_depth: bool = False, compress: bool = True) -> None:
        if storage not in _STORAGES:
            msg = f'unknown bag storage {storage!r} (expected mcap or sqlite3)'
            raise BagError(msg)
        if image_format not in ('raw', 'compressed'):
            msg = f'unknown image format {image_format!r} (expected raw or compressed)'
            raise BagError(msg)
        self.path = Path(path)
        self.plan = plan
        self.storage = storage
        self.image_format = image_format
        self.start_time_ns = start_time_ns
        self.draw_overlays = overlays
        self.cine_depth = cine_depth
        self.compress = compress
        self.ticks_written = 0
        self._writer: Writer | None = None
        self._connections: dict[str, Connection] = {}
        self._static_written = False
        self._classes = {t.name: t.cls for t in plan.targets}

    # -- lifecycle ---------------------------------------------------------------------------

    def open(self) -> None:
        """Create the bag and write the script, the compiled plan (both latched)."""
        if self._writer is not None:
            return
        if self.start_time_ns is None:
            self.start_time_ns = time.time_ns()
        try:
            writer = Writer(self.path, version=Writer.VERSION_LATEST, storage_plugin=_STORAGES[self.storage])
            writer.set_custom_data('shotlang.plan_name', self.plan.name)
            writer.set_custom_data('shotlang.script_path', self.plan.source_path)
            writer.set_custom_data('shotlang.t0_ns', str(self.start_time_ns))
            if self.compress and self.storage == 'mcap':
                writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            writer.open()
        except WriterError as err:
            msg = f'{self.path}: cannot create bag: {err}'
            raise BagError(msg) from None
        self._writer = writer
        atexit.register(_close_at_exit, weakref.ref(self))
        t0 = self.start_time_ns
        self._write('/shot/script', t0, m.string(self.plan.source_text))
        self._write('/shot/plan', t0, m.string(self.plan.to_json()))
        self._flush()

    def close(self) -> None:
        """Finish the bag: index, summary and metadata.yaml.  Safe to call twice."""
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()

    def __enter__(self) -> Recorder:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        # Close (not abort) on errors and Ctrl-C too: the take so far stays readable.
        self.close()

    # -- writing -----------------------------------------------------------------------------

    def _connection(self, topic: str) -> Connection:
        conn = self._connections.get(topic)
        if conn is None:
            assert self._writer is not None
            msgtype = TOPICS[topic]
            if topic == '/cine/image' and self.image_format == 'compressed':
                msgtype = 'sensor_msgs/msg/CompressedImage'
            if topic == '/perception/color' and self.image_format == 'compressed':
                msgtype = 'sensor_msgs/msg/CompressedImage'
            conn = self._writer.add_connection(topic, msgtype, typestore=typestore(),
                                               offered_qos_profiles=LATCHED if topic in _LATCHED_TOPICS else ())
            self._connections[topic] = conn
        return conn

    def _write(self, topic: str, stamp_ns: int, msg: Any) -> None:
        assert self._writer is not None
        conn = self._connection(topic)
        self._writer.write(conn, stamp_ns, typestore().serialize_cdr(msg, conn.msgtype))

    def _flush(self) -> None:
        storage: Any = self._writer.storage if self._writer is not None else None
        if storage is None:
            return
        if hasattr(storage, 'close_chunk'):  # MCAP: finish the chunk so it is on disk in full
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()
        elif hasattr(storage, 'conn'):  # sqlite3
            storage.conn.commit()

    def _stamp(self, t_s: float) -> int:
        assert self.start_time_ns is not None
        return self.start_time_ns + round(t_s * 1e9)

    def write_tick(self, tick: Tick) -> None:
        """Write every topic of one tick, then flush so the bag survives a crash right after."""
        if self._writer is None:
            self.open()
        try:
            self._write_tick(tick)
        except OSError as err:
            msg = f'{self.path}: writing the tick at t={tick.t_s:.3f} s failed: {err.strerror or err}'
            raise BagError(msg) from None

    def _write_tick(self, tick: Tick) -> None:
        plan = self.plan
        ns = self._stamp(tick.t_s)
        vehicle = tick.vehicle
        if not self._static_written:
            self._write_static(tick)
        index = next((i for i, s in enumerate(plan.segments) if s.name == tick.segment),
                     plan.segment_index_at(tick.t_s))
        seg = plan.segments[index] if plan.segments else None
        self._write('/sequence', ns, m.sequence(ns, tick.segment, index, seg.t0_s if seg else 0.0,
                                                seg.t1_s if seg else 0.0, tick.t_s))
        self._write('/drone/odom', ns, m.odometry(ns, vehicle))
        self._write('/tf', ns, m.tf_message(m.vehicle_transforms(ns, vehicle)))
        self._write('/lens', ns, m.lens_state(ns, vehicle, plan.camera.circle_of_confusion_m))
        if tick.targets_true:
            self._write('/targets/truth', ns, m.target_array(ns, tick.targets_true, self._classes))
        self._write('/targets/estimates', ns, m.target_array(ns, tick.targets_est, self._classes, tick.lost_targets))
        self._write('/perception/detections', ns, m.detection_array(ns, tick.detections))
        if tick.setpoints:
            assert self.start_time_ns is not None
            self._write('/drone/setpoints', ns, m.setpoint_array(ns, self.start_time_ns, tick.setpoints))
        if tick.solve is not None:
            self._write('/mpc/status', ns, m.mpc_status(ns, tick.solve))
            self._write('/mpc/plan', ns, m.mpc_plan(ns, tick.solve, plan.controller.dt_s, vehicle.R_wc))
        from runtime import optics

        K_cine = optics.calibration_matrix(plan.camera, vehicle.focal_length_m)
        if tick.cine_frame is not None:
            K_cine = np.asarray(tick.cine_frame.K, dtype=float)
            self._write_frame(tick.cine_frame, '/cine/image', '/cine/depth', '/cine/camera_info', m.CINE_OPTICAL)
        else:
            self._write('/cine/camera_info', ns, m.camera_info(ns, m.CINE_OPTICAL, K_cine, plan.camera.image_width_px,
                                                               plan.camera.image_height_px))
        if tick.perception_frame is not None:
            self._write_frame(tick.perception_frame, '/perception/color', '/perception/depth',
                              '/perception/camera_info', m.PERCEPTION_OPTICAL)
        if self.draw_overlays:
            seen = tick.targets_true or tick.targets_est
            self._write('/markers', ns, overlays.markers(ns, plan, vehicle, K_cine, tick.targets_true,
                                                         tick.targets_est))
            cine_ns = self._stamp(tick.cine_frame.stamp_s) if tick.cine_frame is not None else ns
            self._write('/cine/annotations', cine_ns,
                        overlays.image_annotations(cine_ns, plan, tick.t_s, vehicle, seen, tick.detections, K_cine))
            if tick.perception_frame is not None:
                perc_ns = self._stamp(tick.perception_frame.stamp_s)
                perc_dets = [d for d in tick.detections if d.camera == 'perception']
                self._write('/perception/annotations', perc_ns, overlays.perception_annotations(perc_ns, perc_dets))
        self.ticks_written += 1
        self._flush()

    def _write_frame(self, frame: CameraFrame, color_topic: str, depth_topic: str, info_topic: str,
                     frame_id: str) -> None:
        ns = self._stamp(frame.stamp_s)
        h, w = frame.rgb.shape[:2]
        if self.image_format == 'compressed':
            self._write(color_topic, ns, m.compressed_rgb(ns, frame_id, frame.rgb))
        else:
            self._write(color_topic, ns, m.image_rgb(ns, frame_id, frame.rgb))
        if frame.depth_m is not None and (frame.camera != 'cine' or self.cine_depth):
            self._write(depth_topic, ns, m.image_depth(ns, frame_id, frame.depth_m))
        self._write(info_topic, ns, m.camera_info(ns, frame_id, frame.K, w, h))

    def _write_static(self, tick: Tick) -> None:
        """gimbal → optical frame of each camera, from the first tick's frames (else co-located)."""
        vehicle = tick.vehicle
        transforms = []
        for frame, child in ((tick.cine_frame, m.CINE_OPTICAL), (tick.perception_frame, m.PERCEPTION_OPTICAL)):
            R_g_body, p_g = np.eye(3), np.zeros(3)
            if frame is not None:
                R_g_body = vehicle.R_wc.T @ np.asarray(frame.R_wc, dtype=float)
                p_g = vehicle.R_wc.T @ (np.asarray(frame.p_world, dtype=float) - vehicle.p_world)
            transforms.append(m.transform(self._stamp(tick.t_s), m.GIMBAL, child, p_g, R_g_body @ m.R_BODY_OPTICAL))
        self._write('/tf_static', self._stamp(tick.t_s), m.tf_message(transforms))
        self._static_written = True
