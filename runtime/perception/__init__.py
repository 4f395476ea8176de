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

How a frame becomes an estimate (paper §VI):

1. ``detection``: boxes of the scripted classes (``SimColorDetector`` for the simulator's
   frames: hue/saturation per class colour with the image's brightness normalised, the
   image's dominant colours as background, depth to part a white target from the sky, and a
   size check against the depth; ``HogPersonDetector`` for real footage; ``YoloOnnxDetector``
   for a user's model).
2. ``depth``: ρ = median over the box's rows of each row's minimum valid depth (eq. depth);
   the centre pixel and depth are the box centre and ρ corrected by the class's body model
   (``body``) placed at the target's current heading: the plan tracks the centre of the
   target's box, while ρ is the nearest surface (a plane's near wing, a person's chest) and
   the box is what is visible (cut by the image border, extended by a wing).  Then
   p = ρ K⁻¹ [u v 1]ᵀ with the K of the frame's camera, to the world with the frame's pose.
   The measurement's covariance is long along the ray and grows with the heading's
   uncertainty.  Without valid depth (beyond the depth camera's range) the target is ranged by
   its apparent height instead, with a larger uncertainty.
3. ``association``: squared Mahalanobis gate (χ², 3 dof, 99.9 %) and
   ``scipy.optimize.linear_sum_assignment`` per frame; a track that no detection fits takes
   one in a wider gate as a manoeuvre (its velocity uncertainty is reopened).
4. ``estimation``: one filterpy constant-velocity Kalman filter per target with white-noise
   accelerations (2 m/s² moving, 0.05 m/s² static); orientation from the velocity
   (r1 = v, r2 = v × g, r3 = r1 × r2: a right-handed FLU frame; the paper's r2 × r1 points
   down), with speed hysteresis and the script's heading t_R until the target moves.

Tracks start at the scene's start positions when the plan has them (simulated scenes), else
from the first detections of their class (left to right when two share a class).  A LOST
track is picked up again by a detection of its class within ``reacquire_radius_m`` plus the
distance it could have flown at its last speed.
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
