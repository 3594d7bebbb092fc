# paper_walk_level: what-if: paper_walk's session with the sensors level (optical axes
# horizontal) at 1.35 m, the rig trigait first chose. It shows the paper's method failing near
# the sensor plane: the hips are almost never trilaterated (in 96 % of cycles the spheres do
# not meet: negative_radicand), and the knees and ankles are less accurate than in paper_walk's
# tilted rig (docs/geometry.md).
#
# paper_walk: the paper's gait session (Yang et al., Sec. IV-C, Fig. 5 and the timing table):
# three Kinect v2 sensors at the vertices of an isosceles triangle 4.6 m high, a 176 cm subject
# walking the paper's script (3 steps forward, 4 back, 4 forward, 5 back, 3 forward) on a 3 m
# line inside it, one fused position per 60 ms cycle, LAN network, PC clocks with offsets and
# drift. Every default effect of the simulated Kinect (docs/sensor_model.md); body tracker with
# occlusion. Each Kinect free-runs at 30 Hz on its own
# oscillator (drift) with its own device clock (three started together differed by ~3 s:
# SENSOR_MODEL.md); the frame phases are drawn from the seed.
#
# What the paper does not state, chosen here and why (see docs/geometry.md):
# - base 4.6 m (the sides are then 5.14 m, every pair < 10 m);
# - sensors 1.35 m above the floor, optical axes horizontal, joints below the sensor plane: all
#   six joints stay on one side of the plane (the paper's sign rule needs that) and the ankles
#   stay in every sensor's vertical field of view (+/-30 deg) along the whole line;
# - the walking line runs parallel to k1-k2 at y = 2.2 m: along it every joint is 2.3-4.4 m
#   from every sensor (inside the Kinect's 0.5-4.5 m range); each sensor is turned toward the
#   line's centre (the trilateration uses ranges only, so yaw does not enter it).
name: paper_walk_level
seed: 1
duration_s: 62.0   # 60 s of walking after the ~1 s the clients take to synchronize

rig:
  point_side: below
  sensors:
    - name: k1
      position_m: [0.0, 0.0, 1.35]
      yaw_deg: 43.73
      clock: {offset_ms: 37.5, drift_ppm: 42.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: 25.0, clock_offset_s: 1.2, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7611"
    - name: k2
      position_m: [4.6, 0.0, 1.35]
      yaw_deg: 136.27
      clock: {offset_ms: -120.25, drift_ppm: -18.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: -40.0, clock_offset_s: 4.1, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7612"
    - name: k3
      position_m: [2.3, 4.6, 1.35]
      yaw_deg: 270.0
      clock: {offset_ms: 250.0, drift_ppm: 75.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: 60.0, clock_offset_s: 7.4, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7613"

server:
  address: "127.0.0.1:7610"
  clock: {offset_ms: 0.0, drift_ppm: 0.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}

network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 0.0}   # a quiet switched LAN

schedule: {fusion_slots: 1}   # the paper: 15 ms slots (the default), 3 client slots + 1 fusion slot = 60 ms
# The clock sync (NTPv4, docs/timing.md): on the LAN, 20 exchanges a second per client (48-byte
# packets: ~1.9 KB/s of NTP payload) after a 1 s burst of 100, and a 512-exchange window (~25 s): sync error p99
# 0.026 ms where 1 s polls and a 16-exchange window gave 0.148 ms (docs/timing.md).
sync: {burst_count: 100, burst_interval_ms: 10, poll_interval_s: 0.05, window_size: 512}
measurement: {patch_px: 20, depth_source: depth_patch}   # the paper's D: 20x20 patch mean

scene:
  kind: walk
  walk:
    clip: motion/cmu/07_04.bvh
    subject_height_m: 1.76
    line_start_m: [0.8, 2.2, 0.0]
    line_end_m: [3.8, 2.2, 0.0]
    script_steps: [3, -4, 4, -5, 3]
    repeat_script: true

sensor_model:
  depth_noise: true
  tracker: occlusion

# The paper's figures, printed next to this run's: the timing table, and Table III's standard
# deviations of the difference to the inertial reference per joint and axis (cm there, mm
# here; x is the walking direction in both). (The paper's trial was stepping in place.)
reference:
  timing.within_1ms_pct: 98.37
  timing.per_sensor.k1.max_error_ms: 8
  timing.per_sensor.k2.max_error_ms: 1
  timing.per_sensor.k3.max_error_ms: 4
  accuracy.trilateration.per_joint.hip_right.std_mm.0: 52.6
  accuracy.trilateration.per_joint.hip_right.std_mm.1: 12.8
  accuracy.trilateration.per_joint.hip_right.std_mm.2: 18.7
  accuracy.trilateration.per_joint.knee_right.std_mm.0: 44.8
  accuracy.trilateration.per_joint.knee_right.std_mm.1: 11.6
  accuracy.trilateration.per_joint.knee_right.std_mm.2: 11.9
  accuracy.trilateration.per_joint.ankle_right.std_mm.0: 35.8
  accuracy.trilateration.per_joint.ankle_right.std_mm.1: 23.3
  accuracy.trilateration.per_joint.ankle_right.std_mm.2: 34.0
  accuracy.trilateration.per_joint.hip_left.std_mm.0: 41.2
  accuracy.trilateration.per_joint.hip_left.std_mm.1: 18.7
  accuracy.trilateration.per_joint.hip_left.std_mm.2: 38.9
  accuracy.trilateration.per_joint.knee_left.std_mm.0: 69.0
  accuracy.trilateration.per_joint.knee_left.std_mm.1: 26.0
  accuracy.trilateration.per_joint.knee_left.std_mm.2: 43.7
  accuracy.trilateration.per_joint.ankle_left.std_mm.0: 58.1
  accuracy.trilateration.per_joint.ankle_left.std_mm.1: 22.7
  accuracy.trilateration.per_joint.ankle_left.std_mm.2: 42.4

# What the README says of this rig, then regression guards: the values measured when they were
# set (seed 1, every default effect of the simulated Kinect on) plus about a quarter (single
# sensors 179-223 mm; trilateration 431 mm, mostly knees and ankles; knees and ankles fused
# 895-946 times of 1031 cycles). The hips: the spheres do not meet in 959-964 cycles; in 33-34
# the tracker's errors happen to lengthen the ranges enough that they do.
checks:
  - {name: hips almost never fused (left), metric: fused.hip_left, max: 60}
  - {name: hips almost never fused (right), metric: fused.hip_right, max: 60}
  - {name: the spheres do not meet at the hip, metric: fusion_failures.trilateration.hip_left.negative_radicand, min: 900}
  - {name: knee_left fused, metric: fused.knee_left, min: 800}
  - {name: knee_right fused, metric: fused.knee_right, min: 800}
  - {name: ankle_left fused, metric: fused.ankle_left, min: 800}
  - {name: ankle_right fused, metric: fused.ankle_right, min: 800}
  - {name: k1 alone, metric: accuracy.single_k1.rmse_mm, max: 225}
  - {name: k2 alone, metric: accuracy.single_k2.rmse_mm, max: 240}
  - {name: k3 alone, metric: accuracy.single_k3.rmse_mm, max: 280}
  - {name: trilateration, metric: accuracy.trilateration.rmse_mm, max: 540}
  - {name: frames within 1 ms of the schedule, metric: timing.within_1ms_pct, min: 95.0}
  - {name: sync error p99, metric: timing.sync_error_ms.p99, max: 0.5}
  - {name: no rejected datagrams, metric: rejected_datagrams, max: 0}
