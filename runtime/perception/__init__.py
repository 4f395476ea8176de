"""Perception (paper §VI): detect targets in RGB-D frames, measure their centres, track them.

Use::

    from runtime.perception import Tracker, make_detector
    detector = make_detector('sim' | 'hog' | 'yolo', plan, model_path=None, names_path=None)
    tracker = Tracker(plan)
    for each tick:
        frame = source.render_perception()           # CameraFrame with aligned depth
        update = tracker.update(t_s, frame, detector.detect(frame))
        estimates, predictions, status = update      # also update.estimates, ...

- ``detector.detect(frame) -> list[Detection]`` keeps only the classes of the plan's targets.
- ``update.estimates``: ``tuple[TargetState, ...]`` (world ENU, the centre of each target's box,
  velocity, FLU orientation from the velocity or the script's heading, position covariance),
  one per target that has an estimate, in plan order.
- ``update.predictions``: ``dict[name, TargetPrediction]`` with N+1 poses at t + kΔT (the
  plan's ΔT and N), for the MPC.
- ``update.status``: ``dict[name, TrackStatus]`` for every target: TRACKING (measured now),
  COASTING (missed, predicted, within ``TrackerSettings.lost_timeout_s``), LOST (missed for
  longer: the estimate is frozen at rest where it was lost), WAITING (no start position and
  never seen).  ``update.all_usable`` is False, and ``update.unusable`` names the targets,
  when the loop must hold.
- ``update.measurements``: the measured centre that corrected each target at this update.

Tracks start at the scene's start positions when the plan has them (simulated scenes), else
from the first detections of their class.
"""

from runtime.perception.association import GATE_CHI2_3D, Assignment, assign
from runtime.perception.body import BODIES, BodyPart, ExpectedView, body_points, expected_view
from runtime.perception.depth import DepthSettings, Measurement, box_depth_m, measure, target_pixel
from runtime.perception.detection import (
    YOLO_HELP,
    ClassFilter,
    ColorSettings,
    Detector,
    HogPersonDetector,
    Letterbox,
    SimColorDetector,
    YoloOnnxDetector,
    canonical_class,
    decode_yolo,
    letterbox,
    make_detector,
    non_max_suppression,
    read_class_names,
)
from runtime.perception.errors import DetectorUnavailableError, PerceptionError
from runtime.perception.estimation import (
    OrientationEstimator,
    TargetFilter,
    point_world,
    rotation_from_velocity,
    yaw_of,
)
from runtime.perception.tracker import Tracker, TrackerSettings, TrackerUpdate, TrackStatus, motion_start_world

__all__ = [
    'GATE_CHI2_3D',
    'YOLO_HELP',
    'Assignment',
    'BODIES',
    'BodyPart',
    'ClassFilter',
    'ColorSettings',
    'DepthSettings',
    'Detector',
    'DetectorUnavailableError',
    'ExpectedView',
    'HogPersonDetector',
    'Letterbox',
    'Measurement',
    'OrientationEstimator',
    'PerceptionError',
    'SimColorDetector',
    'TargetFilter',
    'TrackStatus',
    'Tracker',
    'TrackerSettings',
    'TrackerUpdate',
    'YoloOnnxDetector',
    'assign',
    'body_points',
    'box_depth_m',
    'canonical_class',
    'decode_yolo',
    'expected_view',
    'letterbox',
    'make_detector',
    'measure',
    'motion_start_world',
    'non_max_suppression',
    'point_world',
    'read_class_names',
    'rotation_from_velocity',
    'target_pixel',
    'yaw_of',
]
