# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# Two people walking on crossing paths, both framed: a script for perception tests (two targets
# of the same class, one passing behind the other in the image). Not an experiment of the
# CineMPC paper; it uses the paper's simulation camera (Table II: 960x540 px, 23.76x13.365 mm,
# c = 0.03 mm), its constraints (Table III) and Scenario A's dt = 0.2 s, N = 5.
#
# The walk (world ENU, m): alice from (-5, 2) east at 1.2 m/s; bob from (1, -4) north at
# 0.8 m/s. Their paths cross at (1, 2): alice is there at t = 5 s, bob at t = 7.5 s, so they
# never meet (closest 1.66 m apart at t = 5.8 s). Seen from the drone's start (0, -12, 2.5) m,
# looking north, 7 deg down, at 24 mm: at t = 0 alice is at u = 136 px and bob at u = 599 px;
# at t = 5 s alice is at u = 549 px right behind bob (u = 560 px, 2 m nearer the camera), so
# the detector sees one box where there are two people.
# The framing follows that: alice moves from the left third to the right third over the
# sequence, bob stays in the centre; the focal length is free (no J_f term) so the solver may
# zoom out to keep both in view.
shot: two-people-crossing

camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 24mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 14m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/8}

drone:
  start: {position: [0m, -12m, 2.5m], yaw: 90deg, pitch: 7deg}
  max_velocity: 6m/s
  max_acceleration: 1m/s^2
  max_jerk: 4m/s^3
  gimbal: {max_rate: 0.25rad/s, pitch: [-45deg, 60deg]}
  geofence: {min: [-30m, -30m, 0.5m], max: [30m, 30m, 20m]}
  safety_distance: 2m

controller: {dt: 0.2s, horizon: 5, solver: ipopt}

targets:
  alice:
    class: person
    size: {height: 1.7m, width: 0.5m}
    heading: 0deg            # walks east
  bob:
    class: person
    size: {height: 1.8m, width: 0.5m}
    heading: 90deg           # walks north, away from the camera

scene:
  ground: grass
  motion:
    alice: {constant_velocity: {start: [-5m, 2m, 0.85m], velocity: [1.2m/s, 0m/s, 0m/s]}}
    bob: {constant_velocity: {start: [1m, -4m, 0.9m], velocity: [0m/s, 0.8m/s, 0m/s]}}

sequences:
  - name: crossing
    duration: 12s
    frame:
      alice: {at: ["ramp(left-third, right-third)", center], weight: [0.5, 1]}
      bob: {at: [center, center], weight: [1, 1]}
    view:
      target: bob
      angle: back
      distance: 12m
      weight: {rotation: 50, distance: 5}
    focus: {near: distance(bob) - 2m, weight: {near: 10}}   # far limit left open: alice, behind, stays sharp
    avoid: {collision: all}
