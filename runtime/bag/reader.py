"""Reading a flight back from a bag (ROS 1 or ROS 2, ours or foreign) as Ticks, tolerating damage.

Topics are found by *role* (odometry, lens, cine image, …); :class:`TopicMap` maps roles to a
foreign bag's topics and says how to read its conventions (ENU or NED odometry).  What cannot
be read is listed in :attr:`Flight.problems` (one line each: what and where) and counted,
never raised: a replay scores what there is.
"""

from __future__ import annotations

import math
import shutil
import struct
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Reader1Error
from rosbags.rosbag2 import ReaderError as Reader2Error
from rosbags.serde import SerdeError
from rosbags.typesys import TypesysError

from runtime.bag import messages as m
from runtime.bag.errors import BagError
from runtime.bag.recovery import Recovered, recover
from runtime.bag.types import typestore
from runtime.frame import CameraFrame
from runtime.state import VehicleState
from runtime.tick import SolveSummary, Tick

#: Role → topic of a shotlang recording.
DEFAULT_TOPICS: dict[str, str] = {
    'script': '/shot/script',
    'plan': '/shot/plan',
    'sequence': '/sequence',
    'odom': '/drone/odom',
    'tf': '/tf',
    'tf_static': '/tf_static',
    'lens': '/lens',
    'mpc_status': '/mpc/status',
    'mpc_plan': '/mpc/plan',
    'targets_truth': '/targets/truth',
    'targets_est': '/targets/estimates',
    'detections': '/perception/detections',
    'setpoints': '/drone/setpoints',
    'cine_image': '/cine/image',
    'cine_info': '/cine/camera_info',
    'cine_depth': '/cine/depth',
    'perception_color': '/perception/color',
    'perception_depth': '/perception/depth',
    'perception_info': '/perception/camera_info',
}

#: A flight recorded with MAVROS and a RealSense on a forward-looking mount.
MAVROS_REALSENSE: dict[str, str] = {
    'odom': '/mavros/local_position/odom',
    'perception_color': '/camera/color/image_raw',
    'perception_depth': '/camera/aligned_depth_to_color/image_raw',
    'perception_info': '/camera/color/camera_info',
}

_IMAGE = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage')
_INFO = ('sensor_msgs/msg/CameraInfo',)
#: Message types each role can be read from.
ROLE_TYPES: dict[str, tuple[str, ...]] = {
    'script': ('std_msgs/msg/String',),
    'plan': ('std_msgs/msg/String',),
    'sequence': ('shotlang_msgs/msg/Sequence',),
    'odom': ('nav_msgs/msg/Odometry',),
    'tf': ('tf2_msgs/msg/TFMessage',),
    'tf_static': ('tf2_msgs/msg/TFMessage',),
    'lens': ('shotlang_msgs/msg/LensState',),
    'mpc_status': ('shotlang_msgs/msg/MpcStatus',),
    'mpc_plan': ('nav_msgs/msg/Path',),
    'targets_truth': ('shotlang_msgs/msg/TargetEstimateArray',),
    'targets_est': ('shotlang_msgs/msg/TargetEstimateArray',),
    'detections': ('shotlang_msgs/msg/DetectionArray',),
    'setpoints': ('shotlang_msgs/msg/VehicleSetpointArray',),
    'cine_image': _IMAGE,
    'cine_info': _INFO,
    'cine_depth': ('sensor_msgs/msg/Image',),
    'perception_color': _IMAGE,
    'perception_depth': ('sensor_msgs/msg/Image',),
    'perception_info': _INFO,
}

_IMAGE_ROLES = frozenset({'cine_image', 'cine_depth', 'perception_color', 'perception_depth'})

#: Rotation of world ENU from world NED, and of body FLU from body FRD (both are their own inverse).
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class TopicMap:
    """Where each role's topic is in a bag and the conventions of its odometry."""

    #: Role → topic overrides (see :data:`DEFAULT_TOPICS` for the roles).
    topics: dict[str, str] = field(default_factory=dict)
    #: 'enu' (ROS REP 103, MAVROS) or 'ned' (odometry in NED world with an FRD body).
    odom_frame: Literal['enu', 'ned'] = 'enu'
    #: Camera pitch below the body's forward axis (rad, positive down) when the bag has no gimbal tf.
    camera_pitch_rad: float = 0.0

    def topic(self, role: str) -> str:
        """The topic of ``role``."""
        return self.topics.get(role, DEFAULT_TOPICS[role])

    @staticmethod
    def parse(items: Iterable[str]) -> TopicMap:
        """From ``role=/topic`` strings, plus ``preset=mavros-realsense``, ``odom_frame=ned``, ``camera_pitch_deg=X``."""
        topics: dict[str, str] = {}
        odom_frame: Literal['enu', 'ned'] = 'enu'
        pitch = 0.0
        for item in items:
            role, sep, value = item.partition('=')
            role, value = role.strip(), value.strip()
            if not sep or not value:
                msg = f'topic map entry {item!r}: expected role=/topic'
                raise BagError(msg)
            if role == 'preset':
                if value != 'mavros-realsense':
                    msg = f'unknown topic map preset {value!r} (known: mavros-realsense)'
                    raise BagError(msg)
                topics.update(MAVROS_REALSENSE)
            elif role == 'odom_frame':
                if value not in ('enu', 'ned'):
                    msg = f'odom_frame {value!r}: expected enu or ned'
                    raise BagError(msg)
                odom_frame = value  # type: ignore[assignment]
            elif role == 'camera_pitch_deg':
                try:
                    pitch = math.radians(float(value))
                except ValueError:
                    msg = f'camera_pitch_deg {value!r}: expected a number of degrees'
                    raise BagError(msg) from None
            elif role in DEFAULT_TOPICS:
                topics[role] = value
            else:
                msg = f'unknown topic map role {role!r} (known: {", ".join(sorted(DEFAULT_TOPICS))})'
                raise BagError(msg)
        return TopicMap(topics, odom_frame, pitch)


@dataclass
class Flight:
    """A recorded flight as read back: ticks, the stored script and plan, and what went wrong."""

    path: Path
    ticks: list[Tick]
    script_text: str
    plan_json: str
    #: Stamp of plan time 0 (ns).
    t0_ns: int
    #: One line per problem: what and where.
    problems: list[str]
    #: Messages that could not be read (corrupt, unknown type) and bytes lost to damage.
    skipped_messages: int = 0
    skipped_bytes: int = 0
    #: Messages read per topic.
    counts: dict[str, int] = field(default_factory=dict)
    recovered: Recovered | None = None
    #: False when reading stopped at damage before the end of the bag.
    read_to_end: bool = True
    _decode: Callable[[int, str], CameraFrame | None] | None = field(default=None, repr=False)

    def frame(self, index: int, camera: str) -> CameraFrame | None:
        """The frame of ``camera`` ('cine', 'perception') at tick ``index``, decoded now (``lazy_frames``)."""
        return self._decode(index, camera) if self._decode is not None else None


class _Series:
    """Messages of one role sorted by stamp, with nearest-stamp lookup."""

    def __init__(self, items: list[tuple[int, Any]]) -> None:
        items.sort(key=lambda x: x[0])
        self.stamps = np.array([s for s, _ in items], dtype=np.int64)
        self.msgs = [msg for _, msg in items]

    def __len__(self) -> int:
        return len(self.msgs)

    def nearest(self, stamp_ns: int, tol_ns: int) -> Any | None:
        if not self.msgs:
            return None
        i = int(np.searchsorted(self.stamps, stamp_ns))
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(self.msgs) and abs(int(self.stamps[j]) - stamp_ns) <= tol_ns:
                if best is None or abs(int(self.stamps[j]) - stamp_ns) < abs(int(self.stamps[best]) - stamp_ns):
                    best = j
        return self.msgs[best] if best is not None else None


def _header_stamp(msg: Any, fallback: int) -> int:
    hdr = getattr(msg, 'header', None)
    if hdr is not None:
        ns = m.stamp_ns_of(hdr.stamp)
        if ns > 0:
            return ns
    return fallback


def open_reader(path: Path, problems: list[str]) -> tuple[AnyReader, Path, Recovered | None, Path | None]:
    """An open AnyReader on ``path``, the file it reads, the recovery (if any) and a temporary folder.

    An unclosed or truncated bag is first recovered into the temporary folder; problems get a
    line saying so.  The caller closes the reader and removes the folder.
    """
    target = path
    if path.is_dir() and path.suffix == '.bag':  # AnyReader would take the directory for ROS 1
        files = sorted([*path.glob('*.mcap'), *path.glob('*.db3')])
        if files and (path / 'metadata.yaml').exists():
            target = files[0]
    try:
        # The default typestore decodes bags recorded without message definitions (old sqlite3 bags).
        reader = AnyReader([target], default_typestore=typestore())
        reader.open()
        return reader, target, None, None
    except FileNotFoundError as err:
        if not path.exists():
            msg = f'{path}: no such bag'
            raise BagError(msg) from None
        first_error = 'metadata.yaml missing' if path.is_dir() else str(err)
    except (AnyReaderError, Reader1Error, Reader2Error, TypesysError, ValueError, KeyError, OSError) as err:
        first_error = str(err)
    if path.suffix == '.bag' and path.is_file():
        msg = f'{path}: unreadable ROS 1 bag: {first_error}'
        raise BagError(msg)
    tmp = Path(tempfile.mkdtemp(prefix='shotlang-recovered-'))
    try:
        rec = recover(path, tmp / 'bag')
    except BagError as err:
        shutil.rmtree(tmp, ignore_errors=True)
        msg = f'{path}: unreadable bag ({first_error}); {err}'
        raise BagError(msg) from None
    why = f', {rec.reason}' if rec.reason else ''
    problems.append(f'{path}: bag was not closed or is truncated ({first_error.rstrip(".")}{why}); '
                    f'recovered {rec.messages} messages, {rec.bytes_skipped} of {rec.bytes_total} bytes unusable')
    try:
        reader = AnyReader([rec.path])
        reader.open()
    except (AnyReaderError, Reader2Error, TypesysError) as err:
        shutil.rmtree(tmp, ignore_errors=True)
        msg = f'{path}: recovered copy is unreadable too: {err}'
        raise BagError(msg) from None
    return reader, rec.path, rec, tmp


def read_flight(path: str | Path, topic_map: TopicMap | None = None, dt_s: float | None = None,
                frames: bool | Iterable[str] = True,
                initial_lens: tuple[float, float, float] | None = None, lazy_frames: bool = False) -> Flight:
    """Read the flight in the bag at ``path`` as Ticks (see module doc).

    ``dt_s`` spaces the ticks of a bag with no /sequence or /mpc/status (foreign bags; default
    0.1 s); ``initial_lens`` (f m, F m, A) stands in for a bag with no lens topic; ``frames``
    False skips the images (faster when only the states are scored), or names the cameras
    whose images to read ('cine', 'perception').  With ``lazy_frames`` the ticks carry no
    frames and :meth:`Flight.frame` decodes one when asked, so a long take never sits
    decoded in memory at once.
    """
    path = Path(path)
    cameras = ({'cine', 'perception'} if frames is True else set() if frames is False else set(frames))
    tmap = topic_map or TopicMap()
    problems: list[str] = []
    reader, _target, recovered, tmp = open_reader(path, problems)
    try:
        flight = _read(reader, path, tmap, dt_s, cameras, initial_lens, problems, recovered, lazy_frames)
    finally:
        reader.close()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    if flight.read_to_end or recovered is not None or _is_ros1(path):
        return flight
    # Damage inside a closed MCAP (a corrupt chunk): salvage every readable chunk around it.
    tmp = Path(tempfile.mkdtemp(prefix='shotlang-recovered-'))
    try:
        try:
            rec = recover(path, tmp / 'bag')
        except BagError as err:
            flight.problems.append(f'{path}: salvage after the damage failed: {err}')
            return flight
        problems = [p for p in flight.problems if 'reading stopped early' not in p]
        problems.append(f'{path}: damaged inside: {rec.chunks_skipped} corrupt chunk(s) skipped, '
                        f'{rec.bytes_skipped} of {rec.bytes_total} bytes unusable; {rec.messages} messages read')
        reader = AnyReader([rec.path], default_typestore=typestore())
        reader.open()
        try:
            return _read(reader, path, tmap, dt_s, cameras, initial_lens, problems, rec, lazy_frames)
        finally:
            reader.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _is_ros1(path: Path) -> bool:
    return path.is_file() and path.suffix == '.bag'


def _read(reader: AnyReader, path: Path, tmap: TopicMap, dt_s: float | None, cameras: set[str],
          initial_lens: tuple[float, float, float] | None, problems: list[str],
          recovered: Recovered | None, lazy_frames: bool) -> Flight:
    roles = {role: tmap.topic(role) for role in DEFAULT_TOPICS}
    by_topic = {c.topic: c for c in reader.connections}
    wanted: dict[str, list[str]] = {}
    for role, topic in roles.items():
        if role in _IMAGE_ROLES and role.split('_')[0] not in cameras:
            continue
        conn = by_topic.get(topic)
        if conn is None:
            continue
        if conn.msgtype not in reader.typestore.fielddefs:
            problems.append(f'{path}: topic {topic} has type {conn.msgtype!r} without a definition; skipped')
            continue
        if conn.msgtype not in ROLE_TYPES[role]:
            problems.append(f'{path}: topic {topic} has type {conn.msgtype!r}, expected '
                            f'{" or ".join(ROLE_TYPES[role])} for {role}; skipped')
            continue
        wanted.setdefault(conn.topic, []).append(role)
    conns = [c for c in reader.connections if c.topic in wanted]
    raw: dict[str, list[tuple[int, Any]]] = {role: [] for role in DEFAULT_TOPICS}
    skipped = 0
    read_to_end = True
    bad: dict[str, str] = {}
    try:
        for conn, log_ns, data in (reader.messages(connections=conns) if conns else ()):  # () would read all
            try:
                msg = reader.deserialize(data, conn.msgtype)
            except (AnyReaderError, SerdeError, ValueError, IndexError, KeyError, AssertionError, struct.error) as err:
                skipped += 1
                bad.setdefault(conn.topic, str(err) or type(err).__name__)
                continue
            for role in wanted[conn.topic]:
                raw[role].append((_header_stamp(msg, log_ns), msg))
    except Exception as err:  # noqa: BLE001 - damage can surface from any decoder; keep what was read
        problems.append(f'{path}: reading stopped early: {err}')
        read_to_end = False
    for topic, first in bad.items():
        problems.append(f'{path}: topic {topic}: unreadable messages skipped ({first})')
    series = {role: _Series(items) for role, items in raw.items()}
    counts = {roles[r]: len(s) for r, s in series.items() if len(s)}
    script = series['script'].msgs[0].data if len(series['script']) else ''
    plan_json = series['plan'].msgs[0].data if len(series['plan']) else ''
    ticks, t0_ns, refs = _ticks(series, tmap, dt_s, initial_lens, problems, path, roles)

    def decode(index: int, camera: str) -> CameraFrame | None:
        ref = refs[index].get(camera)
        return _decode_frame(series, camera, *ref, t0_ns, problems) if ref is not None else None

    if not lazy_frames:
        ticks = [replace(tk, cine_frame=decode(i, 'cine'), perception_frame=decode(i, 'perception'))
                 if refs[i] else tk for i, tk in enumerate(ticks)]
    return Flight(path=path, ticks=ticks, script_text=script, plan_json=plan_json, t0_ns=t0_ns, problems=problems,
                  skipped_messages=skipped, skipped_bytes=recovered.bytes_skipped if recovered else 0, counts=counts,
                  recovered=recovered, read_to_end=read_to_end, _decode=decode if lazy_frames else None)


def _vehicle_pose(odom: Any, tmap: TopicMap) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p_world, R_world_body (FLU), v_world) of an Odometry, converted to ENU/FLU."""
    p = m.xyz(odom.pose.pose.position)
    R = m.rotation(odom.pose.pose.orientation)
    v_body = m.xyz(odom.twist.twist.linear)
    if tmap.odom_frame == 'ned':
        p = NED_TO_ENU @ p
        R = NED_TO_ENU @ R @ FRD_TO_FLU
        v_body = FRD_TO_FLU @ v_body
    return p, R, R @ v_body


def _gimbal_rotations(series: _Series, frames_of_interest: Sequence[str]) -> dict[str, _Series]:
    """Per child frame, its transform messages out of /tf (only the frames asked for)."""
    out: dict[str, list[tuple[int, Any]]] = {f: [] for f in frames_of_interest}
    for stamp_ns, msg in zip(series.stamps, series.msgs, strict=True):
        for tf in msg.transforms:
            if tf.child_frame_id in out:
                out[tf.child_frame_id].append((int(stamp_ns), tf.transform))
    return {k: _Series(v) for k, v in out.items()}


def _tf_tree(series: dict[str, _Series]) -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """child → (parent, R, t) of every rigid transform (/tf_static, and the first /tf of each child)."""
    tree: dict[str, tuple[str, np.ndarray, np.ndarray]] = {}
    for role in ('tf', 'tf_static'):  # static last: it wins
        seen: set[str] = set()
        for msg in series[role].msgs:
            for tf in msg.transforms:
                if tf.child_frame_id in seen:
                    continue
                seen.add(tf.child_frame_id)
                tree[tf.child_frame_id] = (tf.header.frame_id, m.rotation(tf.transform.rotation),
                                           m.xyz(tf.transform.translation))
    return tree


def _chain(tree: dict[str, tuple[str, np.ndarray, np.ndarray]], base: str,
           frame: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(R, t) placing ``frame`` in ``base`` through the tf tree, None when they are not connected."""
    R, t, cur = np.eye(3), np.zeros(3), frame
    for _ in range(64):
        if cur == base:
            return R, t
        if cur not in tree:
            return None
        parent, Rc, tc = tree[cur]
        R, t, cur = Rc @ R, Rc @ t + tc, parent
    return None


def _foreign_mounts(series: dict[str, _Series], problems: list[str], path: Path,
                    roles: dict[str, str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Camera body (FLU) pose in the odometry's child frame, per camera, from a foreign bag's tf tree.

    Frames named ``*optical_frame`` (REP 103) are optical (z forward) and turned into the body frame.
    """
    if not len(series['odom']):
        return {}
    base = series['odom'].msgs[0].child_frame_id
    tree = _tf_tree(series)
    mounts = {}
    for camera, role in (('cine', 'cine_image'), ('perception', 'perception_color')):
        if not len(series[role]):
            continue
        frame = series[role].msgs[0].header.frame_id
        found = _chain(tree, base, frame) if base and frame else None
        if found is None:
            problems.append(f'{path}: no tf from {base or "(odometry child frame)"} to {frame or "(no frame id)"} '
                            f'of {roles[role]}: camera taken along the body x axis (camera_pitch_deg)')
            continue
        R, t = found
        mounts[camera] = (R @ m.BODY_TO_OPTICAL if frame.endswith('optical_frame') else R, t)
    return mounts


def _tick_stamps(series: dict[str, _Series], dt_s: float) -> tuple[np.ndarray, str]:
    for role in ('sequence', 'mpc_status'):
        if len(series[role]):
            return series[role].stamps, role
    odom = series['odom']
    if not len(odom):
        return np.zeros(0, dtype=np.int64), ''
    step = round(dt_s * 1e9)
    picked, next_ns = [], int(odom.stamps[0])
    for s in odom.stamps:
        if int(s) >= next_ns:
            picked.append(int(s))
            next_ns = int(s) + step - step // 10  # a tenth of slack for jittery clocks
    return np.array(picked, dtype=np.int64), 'odom'


def _ticks(series: dict[str, _Series], tmap: TopicMap, dt_s: float | None,
           initial_lens: tuple[float, float, float] | None, problems: list[str], path: Path,
           roles: dict[str, str]) -> tuple[list[Tick], int, list[dict[str, _FrameRef]]]:
    dt = dt_s or 0.1
    stamps, clock = _tick_stamps(series, dt)
    if not len(stamps):
        problems.append(f'{path}: no odometry on {roles["odom"]} and no /sequence: nothing to replay')
        return [], 0, []
    if len(series['plan']):
        t0_ns = int(series['plan'].stamps[0])
    else:
        t0_ns = int(stamps[0])
    if clock != 'sequence' and len(series['sequence']) == 0 and clock == 'odom':
        problems.append(f'{path}: no {roles["sequence"]}: ticks every {dt:g} s of {roles["odom"]}')
    tol = round(0.5 * dt * 1e9) if clock == 'odom' else round(0.05e9)
    if len(series['sequence']) > 1:
        tol = max(1, int(np.min(np.diff(series['sequence'].stamps))) // 2)
    if not len(series['odom']):
        problems.append(f'{path}: topic {roles["odom"]} missing: vehicle states unknown, ticks dropped')
        return [], t0_ns, []
    if not len(series['lens']):
        where = (f'f={initial_lens[0] * 1e3:g} mm, F={initial_lens[1]:g} m, A=f/{initial_lens[2]:g}'
                 if initial_lens else "the plan's start values")
        problems.append(f'{path}: topic {roles["lens"]} missing: lens taken as fixed at {where}')
    tfs = _gimbal_rotations(series['tf'], (m.DRONE, m.GIMBAL))
    mounts = {} if len(tfs[m.GIMBAL]) else _foreign_mounts(series, problems, path, roles)
    camera_mount = mounts.get('cine', mounts.get('perception'))
    static = {}
    for msg in series['tf_static'].msgs:
        for tf in msg.transforms:
            static[tf.child_frame_id] = tf.transform
    R_pitch = np.array([[math.cos(tmap.camera_pitch_rad), 0.0, math.sin(tmap.camera_pitch_rad)], [0.0, 1.0, 0.0],
                        [-math.sin(tmap.camera_pitch_rad), 0.0, math.cos(tmap.camera_pitch_rad)]])
    odom_tol = max(tol, round(0.5 * dt * 1e9))
    ticks: list[Tick] = []
    refs: list[dict[str, _FrameRef]] = []
    dropped = 0
    for stamp_ns in (int(s) for s in stamps):
        odom = series['odom'].nearest(stamp_ns, odom_tol)
        if odom is None:
            dropped += 1
            continue
        p, R_wb, v = _vehicle_pose(odom, tmap)
        gimbal = tfs[m.GIMBAL].nearest(stamp_ns, tol)
        if gimbal is not None:
            R_wc = R_wb @ m.rotation(gimbal.rotation)
        else:
            R_wc = R_wb @ camera_mount[0] if camera_mount is not None else R_wb @ R_pitch
        lens = series['lens'].nearest(stamp_ns, odom_tol)
        if lens is not None:
            f, F, A = float(lens.focal_length_m), float(lens.focus_distance_m), float(lens.aperture_fnum)
        else:
            f, F, A = initial_lens or (math.nan, math.nan, math.nan)
        t_s = (stamp_ns - t0_ns) * 1e-9
        vehicle = VehicleState(t_s=t_s, p_world=p, v_world=v, R_wc=R_wc, focal_length_m=f, focus_distance_m=F,
                               aperture_fnum=A)
        seq = series['sequence'].nearest(stamp_ns, tol)
        status = series['mpc_status'].nearest(stamp_ns, tol)
        solve: SolveSummary | None = (m.solve_summary(status, series['mpc_plan'].nearest(stamp_ns, tol))
                                      if status is not None else None)
        truth = series['targets_truth'].nearest(stamp_ns, tol)
        est = series['targets_est'].nearest(stamp_ns, tol)
        dets = series['detections'].nearest(stamp_ns, tol)
        sps = series['setpoints'].nearest(stamp_ns, tol)
        frame_tol = max(tol, round(0.5 * dt * 1e9))
        poses = {}
        for camera, child in (('cine', m.CINE_OPTICAL), ('perception', m.PERCEPTION_OPTICAL)):
            if camera in mounts:  # foreign: the camera's mount on the body
                R_b, t_b = mounts[camera]
                poses[camera] = (R_wb @ R_b, p + R_wb @ t_b)
            elif child in static:  # ours: the static mount of the optical frame on the gimbal
                mount = static[child]
                poses[camera] = (R_wc @ m.rotation(mount.rotation) @ m.BODY_TO_OPTICAL,
                                 p + R_wc @ m.xyz(mount.translation))
            else:
                poses[camera] = (R_wc, p)
        found = {}
        for camera in ('cine', 'perception'):
            j = _nearest_image(series, camera, stamp_ns, frame_tol)
            if j is not None:
                found[camera] = (j, *poses[camera])
        refs.append(found)
        ticks.append(Tick(
            t_s=t_s, segment=seq.name if seq is not None else '', vehicle=vehicle,
            targets_true=m.targets_of(truth) if truth is not None else (),
            targets_est=m.targets_of(est) if est is not None else (),
            solve=solve, detections=m.detections_of(dets) if dets is not None else (),
            setpoints=m.setpoints_of(sps, t0_ns) if sps is not None else (),
            lost_targets=tuple(getattr(est, 'lost', ())) if est is not None else (),
        ))
    if dropped:
        problems.append(f'{path}: {dropped} of {len(stamps)} ticks dropped: no odometry on {roles["odom"]} near them')
    return ticks, t0_ns, refs


#: Where a tick's image is: its index in the camera's image series and the camera pose (R_wc, p_world).
_FrameRef = tuple[int, np.ndarray, np.ndarray]


def _roles_of(camera: str) -> tuple[str, str, str]:
    return (('cine_image', 'cine_depth', 'cine_info') if camera == 'cine'
            else ('perception_color', 'perception_depth', 'perception_info'))


def _nearest_image(series: dict[str, _Series], camera: str, stamp_ns: int, tol_ns: int) -> int | None:
    """Index of the camera's image nearest the tick within ``tol_ns``."""
    images = series[_roles_of(camera)[0]]
    if not len(images):
        return None
    i = int(np.searchsorted(images.stamps, stamp_ns))
    cands = [j for j in (i - 1, i) if 0 <= j < len(images) and abs(int(images.stamps[j]) - stamp_ns) <= tol_ns]
    return min(cands, key=lambda k: abs(int(images.stamps[k]) - stamp_ns)) if cands else None


def _decode_frame(series: dict[str, _Series], camera: str, j: int, R_wc: np.ndarray, p_world: np.ndarray,
                  t0_ns: int, problems: list[str]) -> CameraFrame | None:
    """The camera's ``j``-th image with its depth and K, at camera pose ``R_wc``, ``p_world``."""
    color_role, depth_role, info_role = _roles_of(camera)
    images = series[color_role]
    img_ns = int(images.stamps[j])
    def once(line: str) -> None:
        if line not in problems:
            problems.append(line)

    try:
        rgb = m.rgb_of(images.msgs[j])
    except BagError as err:
        once(f'{color_role}: {err}; such frames skipped')
        return None
    depth_msg = series[depth_role].nearest(img_ns, 1_000_000)
    depth = None
    if depth_msg is not None:
        try:
            depth = m.depth_of(depth_msg)
        except BagError as err:
            once(f'{depth_role}: {err}; frames kept without depth')
    info = series[info_role].nearest(img_ns, 1_000_000_000)  # the closest calibration, if within a second
    K = m.K_of(info) if info is not None else np.full((3, 3), np.nan)
    return m.frame_of(rgb, depth, K, (img_ns - t0_ns) * 1e-9, camera, R_wc, p_world)
