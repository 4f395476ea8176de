# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# E5 - Controlling the depth of field and the image position of two targets using only the
# intrinsics (CineMPC paper, real experiments, Scenario C, Experiment 5). The drone does not
# move; a bottle stands in the foreground and a car in the background, and four sequences pull
# the focus and the zoom:
#   1. the bottle on the left third, in focus (the car is not framed, and out of focus);
#   2. only the focus changes: the car in focus, the bottle blurred;
#   3. the focus stays on the car; the car on the right third (the bottle is not framed);
#   4. the framing stays; the focus goes back to the bottle.
# Camera: the real camera of the paper's table of real-camera parameters (675x380 px,
# 6.29x4.71 mm sensor, beta_x = 107.3, beta_y = 80.6 px/mm, c_u = 337, c_v = 190 px,
# c = 0.001 mm). Constraints: the E5 rows of the real-experiment constraints table (p_d, v_d fixed
# at 0; f 5-10 mm, F 0.4-7 m, v_f and v_F within +-0.5 mm/s and m/s); the aperture is not
# controllable on this lens. Controller: real experiments, dt = 0.5 s, N = 5.
# Weights: the E5 row of the real-experiment weights table: w_Dn 300, w_im.x 1, w_im.y 0,
# w_d 0, w_f 1. The views carry w_R = w_d = 0 (the camera's orientation is not controlled
# either): they only state the distances, so that `shot lint` checks the focus goals.
#
# Not stated in the paper, chosen here:
# - the fixed aperture f/2.8; the layout: camera 1 m above the ground looking north, the bottle
#   1.2 m ahead and 0.179 m to the left, the car 5 m ahead and 0.585 m to the right;
# - the drone held still by a 2 cm geofence around its start and a 1 mm/s speed bound (the
#   paper's bound is exactly 0), the gimbal by a one-value pitch range and a 0.0001 rad/s rate
#   (the low-level controller needs a rate above zero);
# - sequence durations of 12 s: the focus pull 1.25 m -> 6.13 m at 0.5 m/s takes 9.8 s, the
#   zoom 7 mm -> 9 mm at 0.5 mm/s takes 4 s.
# Hand check: u = c_u + beta_x f X / Z.  Bottle (X = -0.179 m, Z = 1.2 m) at f = 7 mm:
#   u = 337 - 107.3 * 7 * 0.149 = 225 px = left third; car (X = 0.585 m, Z = 5 m) at f = 9 mm:
#   u = 337 + 107.3 * 9 * 0.117 = 450 px = right third; both in view from 5 to 10 mm.
# Thin lens (H = f^2/(A c) + f): near goal d - 0.05 m on the bottle (d = 1.213 m) and
# d - 0.5 m on the car (d = 5.040 m):
#   seq 1, f 7 mm (H 17.5 m): F = 1.25 m, depth of field 1.16-1.34 m (car blurred)
#   seq 2, f 7 mm:            F = 6.13 m, depth of field 4.54-9.43 m (bottle blurred)
#   seq 3, f 9 mm (H 28.9 m): F = 5.38 m, depth of field 4.54-6.61 m
#   seq 4, f 9 mm:            F = 1.21 m, depth of field 1.16-1.26 m   (all F within 0.4-7 m)
shot: focus-pull-bottle-car

camera:
  image: {width: 675px, height: 380px}
  sensor: {width: 6.29mm, height: 4.71mm}
  principal_point: [337px, 190px]
  circle_of_confusion: 0.001mm
  focal_length: {range: [5mm, 10mm], rate: 0.5mm/s, initial: 6mm}
  focus_distance: {range: [0.4m, 7m], rate: 0.5m/s, initial: 2m}
  aperture: {fixed: f/2.8}

drone:
  start: {position: [0m, 0m, 1m], yaw: 90deg, pitch: 0deg}
  max_velocity: 1mm/s
  max_acceleration: 0.1m/s^2
  max_jerk: 1m/s^3
  gimbal: {max_rate: 0.0001rad/s, pitch: [0deg, 0deg]}   # held: pitch pinned, yaw <= 0.006 deg/s
  geofence: {min: [-0.01m, -0.01m, 0.99m], max: [0.01m, 0.01m, 1.01m]}
  safety_distance: 0.5m

controller: {dt: 0.5s, horizon: 5, solver: ipopt}

targets:
  bottle:
    class: bottle
    size: {height: 0.25m, width: 0.08m}
  car:
    class: car
    size: {height: 1.5m, width: 1.8m}
    heading: -90deg          # faces the camera

scene:
  ground: grass
  motion:
    bottle: {static: [-0.179m, 1.2m, 1m]}    # on a table, level with the camera
    car: {static: [0.585m, 5m, 0.75m]}

sequences:
  - name: bottle-left-in-focus
    duration: 12s
    frame:
      bottle: {at: [left-third, center], weight: [1, 0]}
    focus: {near: distance(bottle) - 0.05m, weight: {near: 300}}
    focal_length: {value: 7mm, weight: 1}
    view:                    # w_R = w_d = 0 (the drone is fixed); the distances let `shot lint`
      - {target: bottle, distance: 1.213m, weight: {rotation: 0, distance: 0}}   # check the focus
      - {target: car, distance: 5.040m, weight: {rotation: 0, distance: 0}}

  - name: focus-on-car
    duration: 12s
    same: previous
    focus: {near: distance(car) - 0.5m, weight: {near: 300}}

  - name: car-right-third
    duration: 12s
    same: previous
    frame:
      car: {at: [right-third, center], weight: [1, 0]}
    focal_length: {value: 9mm, weight: 1}

  - name: focus-on-bottle
    duration: 12s
    same: previous
    focus: {near: distance(bottle) - 0.05m, weight: {near: 300}}
