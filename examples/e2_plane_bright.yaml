# yaml-language-server: $schema=../grammar/shot-script.schema.json
#
# E2 - Analysis of the perception module, bright variant (CineMPC paper, Scenario A,
# Experiment 2): E1 (examples/e1_plane.yaml) re-run in an over-illuminated scene (exposure
# x1.4) and with a lens deliberately set to blur the plane for the whole shot.
# Everything else - camera (Table II), constraints (Table III), dt = 0.2 s, N = 5, the plane's
# path, the four sequences and their Table IV E1 weights - is E1 unchanged; see e1_plane.yaml
# for the numbers and their hand check.
# The blur: the paper "deliberately alter[s] certain camera parameters to intentionally blur the
# scene throughout the entire experiment" without saying which; here the focus distance is
# fixed at 4 m (the nearest the lens focuses) and the aperture fixed wide open at f/1.2.
# Thin lens at f = 25 mm: H = f^2/(A c) + f = 17.4 m, so the depth of field is 3.25-5.19 m and the
# plane, 20-30 m away, is outside it; its blur circle is f^2/(A (F - f)) * (D - F)/D
# = 0.131 mm * 0.84 = 0.11 mm = 4.4 px at 25 m (6.4 px at f = 30 mm).
# Exposure: the `bright` preset (x2.2) turns 92 % of the first frame pure white, the plane
# included, which leaves a detector nothing to find; x1.4 over-exposes (25 % of the pixels pure
# white, 80 % with a saturated channel) while the plane still stands out from the sky.
shot: plane-over-forest-bright

camera:
  image: {width: 960px, height: 540px}
  sensor: {width: 23.76mm, height: 13.365mm}
  circle_of_confusion: 0.03mm
  focal_length: {range: [15mm, 500mm], rate: 7mm/s, initial: 35mm}
  focus_distance: {fixed: 4m}          # deliberately far from the plane (E2)
  aperture: {fixed: f/1.2}             # wide open: shallowest depth of field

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
  exposure: 1.4                       # over-exposed; see the header for why not `lighting: bright`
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
