# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# E1 - Filming a moving plane from different perspectives (CineMPC paper, Scenario A,
# Experiment 1: plane flight over a forest).
# Camera: simulation camera of Table II (960x540 px, 23.76x13.365 mm sensor, beta = 40.40 px/mm,
# c = 0.03 mm). Constraints: Table III (f 15-500 mm at 7 mm/s, F 4-2000 m at 15 m/s,
# A f/1.2-f/22 at 3/s, |a| <= 1 m/s^2, |Omega| <= 0.25 rad/s). Controller: Scenario A,
# dt = 0.2 s, N = 5. Weights: Table IV rows E1-seq.1 .. E1-seq.4:
#     seq   w_im.x  w_im.y  w_d  w_R    w_Dn  w_Df  w_f
#     1     1.25    0.5     20   100    0     0     0
#     2     2       0.5     20   2000   0     0     0
#     3     1.5     1       20   200    0     0     0
#     4     1.5     0.5     20   350    0     0     0
# w_Dn = w_Df = 0 and w_f = 0: the sequences have no `focus` and no `focal_length` entry, so the
# focal length is free and the solver uses it for the composition (paper: "this experiment just
# focuses on the control of the focal length for J_im").
# The plane is framed as "two targets": the middle-top and middle-bottom of its box (points
# `top` and `bottom`, +-1.5 m from its centre), and the vertical composition varies around the
# rule of thirds from one sequence to the next; the viewpoint and distance change every sequence.
#
# Not stated in the paper, chosen here:
# - the plane's path: six legs whose heading turns left by 30-45 deg at each waypoint, climbing
#   from 20 m to 26 m and back, at 4 -> 7 -> 10 -> 10 -> 8 -> 6 m/s (the paper: "unknown and
#   varying direction, orientation, and velocity ... maximum speed of 10 m/s"). The first leg is
#   slow because the drone starts at rest and accelerates at 1 m/s^2.
# - max_velocity 15 m/s, so the drone can keep pace with a 10 m/s plane; geofence: the box the
#   plane flies in (x 0..132 m, y 0..210 m) widened by the viewing distances.
# - sequence durations 12 s (48 s in all; the plane reaches its last waypoint at ~55 s).
# Hand check of the composition (f = fy * dz / (beta * dv), dz = projected top-bottom height):
#   seq 1: 90 px at 25 m, dz = 3 m            -> f = 750 px / 40.4 = 18.6 mm
#   seq 2: 90 px at 30 m, dz = 3 cos 30 = 2.6 m -> f = 25.7 mm
#   seq 3: 180 px at 20 m, dz = 3 cos 10 = 2.95 m -> f = 30.2 mm
#   seq 4: 135 px at 25 m, dz = 3 cos 15 = 2.9 m  -> f = 28.8 mm      (all within 15-500 mm)
# Start: 24 m north of the plane, 2 m below it, looking at it (yaw -83 deg, pitch -5 deg up):
# at the initial 35 mm the top projects at v = 190 px and the bottom at v = 364 px.
shot: plane-over-forest

camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 35mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 25m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/8}

drone:
  start: {position: [-3m, 24m, 18m], yaw: -83deg, pitch: -5deg}
  max_velocity: 15m/s
  max_acceleration: 1m/s^2
  max_jerk: 4m/s^3
  gimbal: {max_rate: 0.25rad/s, pitch: [-45deg, 60deg]}
  geofence: {min: [-50m, -50m, 2m], max: [200m, 290m, 60m]}
  safety_distance: 5m

controller: {dt: 0.2s, horizon: 5, solver: ipopt}

targets:
  plane:
    class: plane
    size: {height: 3m, width: 10m}    # box 10 m long and wide (wingspan), 3 m tall
    heading: 0deg                     # first leg flies east
    moving: true

scene:
  ground: forest
  lighting: normal
  motion:
    plane:
      waypoints:
        - [0m, 0m, 20m]
        - [40m, 0m, 20m]
        - [92m, 30m, 23m]
        - [132m, 100m, 26m]
        - [132m, 160m, 26m]
        - [82m, 210m, 23m]
        - [0m, 210m, 20m]
      speed: [4m/s, 7m/s, 10m/s, 10m/s, 8m/s, 6m/s]
      loop: false

sequences:
  - name: side-tracking
    duration: 12s
    frame:
      plane.top: {at: [center, upper-third], weight: [1.25, 0.5]}
      plane.bottom: {at: [center, center], weight: [1.25, 0.5]}
    view: {target: plane, angle: left, distance: 25m, weight: {rotation: 100, distance: 20}}

  - name: high-angle
    duration: 12s
    frame:
      plane.top: {at: [center, center], weight: [2, 0.5]}
      plane.bottom: {at: [center, lower-third], weight: [2, 0.5]}
    view:
      target: plane
      angle: {azimuth: 45deg, elevation: 30deg}   # front-left, from above
      distance: 30m
      weight: {rotation: 2000, distance: 20}

  - name: rear-three-quarter
    duration: 12s
    frame:
      plane.top: {at: [center, upper-third], weight: [1.5, 1]}
      plane.bottom: {at: [center, lower-third], weight: [1.5, 1]}
    view:
      target: plane
      angle: {azimuth: 135deg, elevation: 10deg}  # behind the plane's left wing
      distance: 20m
      weight: {rotation: 200, distance: 20}

  - name: low-angle
    duration: 12s
    frame:
      plane.top: {at: [center, 0.25], weight: [1.5, 0.5]}
      plane.bottom: {at: [center, center], weight: [1.5, 0.5]}
    view:
      target: plane
      angle: {azimuth: 90deg, elevation: -15deg}  # from its left, below it
      distance: 25m
      weight: {rotation: 350, distance: 20}
