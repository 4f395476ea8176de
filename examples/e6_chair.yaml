# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# E6 - Full platform test with a flying cinematographic drone (CineMPC paper, real experiments,
# Scenario D indoors, Experiment 6). A chair is filmed in two sequences:
#   1. the chair on the left third, the top of the chair on the upper third, the drone 4.5 m
#      away, focal length 7 mm;
#   2. the chair on the right third, the top of the chair at the centre, 3.5 m, 5.4 mm.
# In both the depth of field keeps the chair in focus.
# Camera: the real camera (675x380 px, 6.29x4.71 mm, beta_x = 107.3, beta_y = 80.6 px/mm,
# c_u = 337, c_v = 190 px, c = 0.001 mm). Constraints: the E6 rows of the real-experiment
# constraints table (+-0.15 on p_d, v_d; f 5-10 mm, F 0.4-13 m, v_f and v_F within +-0.1 mm/s
# and m/s). Controller: real experiments, dt = 0.5 s, N = 5.
# Weights: the E6 row of the real-experiment weights table: w_Dn 5, w_im.x 2, w_im.y 2, w_d 400,
# w_f 400. The camera's orientation and the aperture are not controlled (paper: "we do not
# control the orientation of the camera and the aperture"), so there is no viewpoint rotation
# term (w_R = 0) and the gimbal is held at its start attitude (pitch range of one value, rate
# 0.0001 rad/s: the low-level controller needs a rate above zero).
#
# Not stated in the paper, chosen here:
# - the +-0.15 of the table is read as the speed bound (0.15 m/s); acceleration 0.3 m/s^2 and
#   jerk 1 m/s^3 are chosen; the aperture is fixed at f/2.8;
# - the camera looks north with a fixed 10 deg downward pitch (level, the top of a 0.9 m chair on
#   the upper third at 4.5 m would put the drone at 0.40 m);
# - sequence durations of 25 s: the zoom 7 -> 5.4 mm at 0.1 mm/s takes 16 s, the move between
#   the two framings (1.74 m) 11.6 s at 0.15 m/s.
# Hand check (solving u, v of the chair's top and the distance for the drone position):
#   seq 1: f 7 mm, top at (225, 127) px, 4.5 m -> drone at (0.65, -4.39, 1.18) m
#   seq 2: f 5.4 mm, top at (450, 190) px, 3.5 m -> drone at (-0.65, -3.28, 1.48) m
#   near goal d - 0.3 m: F = 5.52 m (depth of field 4.20-8.07 m) in seq 1, F = 4.62 m
#   (3.20-8.29 m) in seq 2, within 0.4-13 m.
# Start: (0.6, -5, 1.2) m, 5.09 m from the chair; its top projects at (246, 125) px at 7 mm.
shot: chair-real-camera

camera:
  image: {width: 675px, height: 380px}
  sensor: {width: 6.29mm, height: 4.71mm}
  principal_point: [337px, 190px]
  circle_of_confusion: 0.001mm
  focal_length: {range: [5mm, 10mm], rate: 0.1mm/s, initial: 7mm}
  focus_distance: {range: [0.4m, 13m], rate: 0.1m/s, initial: 5.5m}
  aperture: {fixed: f/2.8}

drone:
  start: {position: [0.6m, -5m, 1.2m], yaw: 90deg, pitch: 10deg}
  max_velocity: 0.15m/s
  max_acceleration: 0.3m/s^2
  max_jerk: 1m/s^3
  gimbal: {max_rate: 0.0001rad/s, pitch: [10deg, 10deg]}   # held: pitch pinned, yaw <= 0.006 deg/s
  geofence: {min: [-3m, -7m, 0.5m], max: [3m, 2m, 3m]}
  safety_distance: 1m

controller: {dt: 0.5s, horizon: 5, solver: ipopt}

targets:
  chair:
    class: chair
    size: {height: 0.9m, width: 0.5m}
    heading: -90deg          # its front faces the drone

scene:
  ground: floor
  motion:
    chair: {static: [0m, 0m, 0.45m]}

sequences:
  - name: left-third-far
    duration: 25s
    frame:
      chair.top: {at: [left-third, upper-third], weight: [2, 2]}
    view: {target: chair, angle: front, distance: 4.5m, weight: {rotation: 0, distance: 400}}
    focal_length: {value: 7mm, weight: 400}
    focus: {near: distance(chair) - 0.3m, weight: {near: 5}}

  - name: right-third-near
    duration: 25s
    same: previous
    frame:
      chair.top: {at: [right-third, center], weight: [2, 2]}
    view: {target: chair, angle: front, distance: 3.5m, weight: {rotation: 0, distance: 400}}
    focal_length: {value: 5.4mm, weight: 400}
