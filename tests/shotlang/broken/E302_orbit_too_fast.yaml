# a full orbit at 20 m in 12 s needs 10.5 m/s; the drone flies at most 6 m/s
# expect: E302 @ 35
shot: broken
camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 35mm}
  focus_distance: {range: [4m, 2000m], rate: 15m/s, initial: 8m}
  aperture: {range: [f/1.2, f/22], rate: 3/s, initial: f/4}
drone:
  start: {position: [3m, -12m, 2m], yaw: 100deg, pitch: 0deg}
  max_acceleration: 1m/s^2
  gimbal: {max_rate: 0.25rad/s, pitch: [-45deg, 60deg]}
  geofence: {min: [-100m, -100m, 0.5m], max: [100m, 100m, 40m]}
  safety_distance: 2m
controller: {dt: 0.3s, horizon: 5, solver: ipopt}
targets:
  actor:
    class: person
    size: {height: 1.8m, width: 0.5m}
    heading: -90deg
scene:
  ground: desert
  motion:
    actor: {static: [0m, 0m, 0.9m]}
sequences:
  - name: cowboy-shot
    duration: 12s
    frame:
      actor.nose: {at: [center, upper-third], weight: [0.5, 1]}
      actor.hips: {at: [center, lower-third], weight: [0.5, 1]}
    view:
      target: actor
      angle: {azimuth: ramp(0deg, 360deg)}  # <-
      distance: 20m
    focal_length: {value: 35mm, weight: 10}
    focus: {near: distance(actor) - 3m}
