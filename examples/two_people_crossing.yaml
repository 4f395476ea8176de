# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# Two people walking on crossing paths, both framed: a script for perception tests (two targets
# of the same class, one passing behind the other in the image). Not an experiment of the
# CineMPC paper; it uses the paper's simulation camera (Table II: 960x540 px, 23.76x13.365 mm,
# c = 0.03 mm), its constraints (Table III) and Scenario A's dt = 0.2 s, N = 5.
#
# The walk (world ENU, m): alice from (-5, 2) east at 1.2 m/s; bob from (1, -4) north at
# 0.8 m/s. Their paths cross at (1, 2): alice is there at t = 5 s, bob at t = 7.5 s, so they
# never meet (closest 1.66 m apart at t = 5.8 s).
# The camera films bob from behind, 12 m away and 10 deg above him, at a steady 20 mm (half
# field of view 30.7 deg). From there (drone at (1, -15.8 + 0.8 t, 3) m, looking north, 10 deg
# down) alice crosses the frame from u = 209 px (t = 0) through u = 480 px at t = 5 s, right
# behind bob (u = 480 px, 2 m nearer the camera) so the detector sees one box where there are
# two people, to u = 731 px at the end (t = 8 s); bob stays at the centre.
# The framing: bob in the centre; alice only held vertically (w_im.x = 0), so that nothing
# pushes the drone to keep her clear of bob (a horizontal goal for her, e.g. a ramp from the
# left to the right third, makes the solver slide sideways and the occlusion never happens).
# Focus: near limit 3 m in front of bob; at 20 mm and f/1.2 (H = 11.1 m) that needs F = 47.6 m,
# beyond H, so the far limit is infinite and alice, behind bob, stays sharp too.
shot: two-people-crossing

camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 20mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 40m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/2}

drone:
  start: {position: [1m, -15.8m, 3m], yaw: 90deg, pitch: 10deg}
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
    duration: 8s
    frame:
      bob: {at: [center, center], weight: [1, 1]}
      alice: {at: [center, center], weight: [0, 0.5]}   # u left free: she crosses the frame
    view:
      target: bob
      angle: back
      elevation: 10deg
      distance: 12m
      weight: {rotation: 100, distance: 10}
    focal_length: {value: 20mm, weight: 10}
    focus: {near: distance(bob) - 3m, weight: {near: 10}}
    avoid: {collision: all}
