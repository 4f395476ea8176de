# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# E3 - Dolly zoom in the desert (CineMPC paper, Scenario B, Experiment 3).
# Camera: simulation camera of Table II (960x540 px, 23.76x13.365 mm sensor, c = 0.03 mm).
# Constraints: Table III (f 15-500 mm at 7 mm/s, F 4-2000 m at 15 m/s, A f/1.2-f/22 at 3/s,
# |a| <= 1 m/s^2, |Omega| <= 0.25 rad/s). Scenario B: dt = 0.3 s, N = 5.
# Weights: Table IV, rows E3-seq.1 (w_Dn 10, w_Df 0, w_im.x 0.5, w_im.y 1, w_d 0, w_R 500,
# w_f 10) and E3-seq.2 (w_Dn 10, w_Df 10, w_im.x 0.5, w_im.y 1.5, w_d 0, w_R 500, w_f 0.75).
# Sequence 1: cowboy shot, nose on the upper third, hips on the lower third, from the front.
# Sequence 2: focal length 35 mm -> 450 mm while the framing holds; near = d(actor) - 3 m,
# far ramps from d + 5 m to d + 55 m; distance left to the solver.
#
# Where this script goes beyond the paper's numbers:
# - duration of sequence 2: the ramp climbs 415 mm; at the 7 mm/s rate limit that needs at
#   least 59.3 s, so it lasts 60 s (6.92 mm/s). Sequence 1 lasts 12 s (not stated in the paper).
# - geofence: keeping the cowboy framing (nose-hips 0.72 m over 180 px) needs
#   d = fy * dz / dv = (40.4 px/mm * f) * 0.72 m / 180 px: 5.66 m at 35 mm, 72.8 m at 450 mm, so
#   the box reaches 100 m from the actor (the drone backs away south of him).
# - the paper also narrows the depth of field to d + 1 m when the cacti come into view; that
#   third phase is left out here.
# Thin-lens check of sequence 2 (near d - 3 m, far d + 5..55 m, d as above): the requested
# limits need f/5.8 at the start, f/13.0 half-way and f/22.07 at 450 mm, just past the lens's
# f/22 (the paper's aperture also runs to its limit).
shot: dolly-zoom

camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 35mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 8m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}

drone:
  start: {position: [3m, -12m, 2m], yaw: 100deg, pitch: 0deg}
  max_velocity: 6m/s
  max_acceleration: 1m/s^2
  max_jerk: 4m/s^3
  gimbal: {max_rate: 0.25rad/s, pitch: [-45deg, 60deg]}
  geofence: {min: [-100m, -100m, 0.5m], max: [100m, 100m, 40m]}
  safety_distance: 2m

controller: {dt: 0.3s, horizon: 5, solver: ipopt}

targets:
  actor:
    class: person
    size: {height: 1.8m, width: 0.5m}
    heading: -90deg          # faces south, toward the camera's start
  cactus_front:
    class: cactus
    size: {height: 2.5m, width: 0.8m}
  cactus_back:
    class: cactus
    size: {height: 3m, width: 1m}

scene:
  ground: desert
  motion:
    actor: {static: [0m, 0m, 0.9m]}
    cactus_front: {static: [-2m, -9m, 1.25m]}
    cactus_back: {static: [3m, 25m, 1.5m]}

sequences:
  - name: cowboy-shot
    duration: 12s
    frame:
      actor.nose: {at: [center, upper-third], weight: [0.5, 1]}
      actor.hips: {at: [center, lower-third], weight: [0.5, 1]}
    view: {target: actor, angle: front, distance: free, weight: {rotation: 500}}
    focal_length: {value: 35mm, weight: 10}
    focus: {near: distance(actor) - 3m, weight: {near: 10}}

  - name: dolly-zoom
    duration: 60s
    same: previous           # keep the cowboy-shot framing and viewpoint
    frame:                   # the same positions, with E3-seq.2's w_im.y = 1.5
      actor.nose: {at: [center, upper-third], weight: [0.5, 1.5]}
      actor.hips: {at: [center, lower-third], weight: [0.5, 1.5]}
    focal_length:
      value: ramp(35mm, 450mm)
      weight: 0.75
    focus:
      near: distance(actor) - 3m
      far: distance(actor) + ramp(5m, 55m)
      weight: {near: 10, far: 10}
