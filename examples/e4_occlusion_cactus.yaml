# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# E4 - Handling environmental constraints: occlusion and collision with a cactus (CineMPC paper,
# Scenario B, Experiment 4). The actor of E3 is recorded from the front following the rule of
# thirds for 20 s; a cactus stands where it would occlude him and where the drone would hit it.
# Camera: simulation camera of Table II (960x540 px, 23.76x13.365 mm, c = 0.03 mm).
# Constraints: Table III (f 15-500 mm at 7 mm/s, F 4-2000 m at 15 m/s, A f/1.2-f/22 at 3/s,
# |a| <= 1 m/s^2, |Omega| <= 0.25 rad/s); d_min = 2 m as in the paper. Scenario B: dt = 0.3 s,
# N = 5. Weights: those of E3-seq.1 in Table IV (w_im.x 0.5, w_im.y 1, w_R 500, w_d 0, w_f 10,
# w_Dn 10), the paper giving none of its own for E4.
# The cactus's position is known in advance (an obstacle); the actor is found by perception.
#
# Hand check (not in the paper, chosen here):
# - the framing wanted: nose (1.62 m) on the upper third, hips (0.9 m) on the lower third at
#   35 mm: d = fy * dz / dv = (40.4 px/mm * 35 mm) * 0.72 m / 180 px = 5.66 m, i.e. the camera at
#   about (0, -5.66, 1.26) m looking north, level.
# - the cactus at (0.3, -3.5) m (radius 0.4 m, 2.5 m tall) stands on that line of sight, so from
#   the front the actor is hidden, and that frontal position is only 2.18 m from the cactus's
#   axis: the MPC keeps d_min from the cylinder's surface (horizontally), i.e. 2.4 m from the
#   axis, so the collision constraint is what stops the drone short of the frontal viewpoint,
#   and the occlusion constraint what moves it sideways until the actor is clear, giving up part
#   of the frontal viewpoint, as in the paper.
# - the drone starts at (3, -1, 1.8) m, 3.2 m from the actor and 3.7 m from the cactus's axis,
#   looking at the actor (yaw 162 deg, pitch 10 deg down: nose at v = 103 px, hips at v = 416 px
#   at 35 mm); the straight line to the frontal position passes 0.92 m from the cactus's axis.
# - the geofence (60 x 80 x 19.5 m around the actor) is a choice, not a number of the paper.
shot: occlusion-and-collision

camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 35mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 5m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}

drone:
  start: {position: [3m, -1m, 1.8m], yaw: 162deg, pitch: 10deg}
  max_velocity: 6m/s
  max_acceleration: 1m/s^2
  max_jerk: 4m/s^3
  gimbal: {max_rate: 0.25rad/s, pitch: [-45deg, 60deg]}
  geofence: {min: [-30m, -40m, 0.5m], max: [30m, 40m, 20m]}
  safety_distance: 2m

controller: {dt: 0.3s, horizon: 5, solver: ipopt}

targets:
  actor:
    class: person
    size: {height: 1.8m, width: 0.5m}
    heading: -90deg          # faces south

obstacles:
  cactus: {class: cactus, position: [0.3m, -3.5m, 0m], height: 2.5m, radius: 0.4m}

scene:
  ground: desert
  motion:
    actor: {static: [0m, 0m, 0.9m]}

sequences:
  - name: front-rule-of-thirds
    duration: 20s
    frame:
      actor.nose: {at: [center, upper-third], weight: [0.5, 1]}
      actor.hips: {at: [center, lower-third], weight: [0.5, 1]}
    view: {target: actor, angle: front, distance: free, weight: {rotation: 500}}
    focal_length: {value: 35mm, weight: 10}
    focus: {near: distance(actor) - 1m, weight: {near: 10}}
    avoid:
      occlusion: [actor, cactus]
      collision: [cactus, actor]
