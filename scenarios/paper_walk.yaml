# paper_walk: the paper's gait session (Yang et al., Sec. IV-C, Fig. 5 and the timing table):
# three Kinect v2 sensors at the vertices of an isosceles triangle 4.6 m high, a 176 cm subject
# walking the paper's script (3 steps forward, 4 back, 4 forward, 5 back, 3 forward) on a 3 m
# line in its centre, one fused position per 60 ms cycle, LAN network, PC clocks with offsets
# and drift. The simulated Kinect with every default effect (docs/sensor_model.md: depth noise,
# the factory lens, flying pixels and the edge filter, the tracker's errors; multipath and
# interference off); body tracker with occlusion. Each Kinect free-runs at 30 Hz on its
# own oscillator (drift) with its own device clock (three started together differed by ~3 s:
# SENSOR_MODEL.md); the frame phases are drawn from the seed.
#
# What the paper does not state, chosen here and why (see docs/geometry.md):
# - base 3.6 m (sides 4.9 m, every pair < 10 m);
# - sensors 2.2 m above the floor, looking 28 deg down, each turned toward the line's centre:
#   every joint is 1.2-2.1 m below the sensor plane (the paper's z = sqrt(r1^2 - x^2 - y^2) is
#   ill-conditioned near the plane, and with the patch's short ranges the spheres do not meet
#   for joints within ~1 m of it), and hips to ankles stay in every view (the vertical field
#   of view is +/-30 deg about the tilted axis) and within the 4.5 m depth range;
# - the walking line runs parallel to k1-k2 at y = 2.0 m, from x = 0.3 to 3.3 m: every joint
#   is 2.0-3.9 m from every sensor horizontally. (The triangle is 2.0 m wide there: the ends lie
#   outside its sides, as with any base for which the far end stays within the depth range.)
# The level rig of scenarios/paper_walk_level.yaml (1.35 m, axes horizontal) never fuses the
# hips.
name: paper_walk
seed: 1
duration_s: 62.0   # 60 s of walking after the ~1 s the clients take to synchronize

rig:
  point_side: below
  sensors:
    - name: k1
      position_m: [0.0, 0.0, 2.2]
      yaw_deg: 48.01
      pitch_deg: -28.0
      clock: {offset_ms: 37.5, drift_ppm: 42.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: 25.0, clock_offset_s: 1.2, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7611"
    - name: k2
      position_m: [3.6, 0.0, 2.2]
      yaw_deg: 131.99
      pitch_deg: -28.0
      clock: {offset_ms: -120.25, drift_ppm: -18.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: -40.0, clock_offset_s: 4.1, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7612"
    - name: k3
      position_m: [1.8, 4.6, 2.2]
      yaw_deg: 270.0
      pitch_deg: -28.0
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
    line_start_m: [0.3, 2.0, 0.0]
    line_end_m: [3.3, 2.0, 0.0]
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

# The first check is the paper's session size (1000 per joint) less what the tracker loses
# (bodies lost for a window, joints off the image: 991 at seed 1). The accuracy bounds are
# regression guards: the values measured when they were set (seed 1, every default effect of
# the simulated Kinect on) plus about a seventh (single sensors 205-214 mm; trilateration
# 408 mm: hips 477-501, knees 442-468, ankles 231-234 (issue 8: 408.1 -> 408.5); multiview 50.5 mm: hips 42.7-47.6,
# knees 45.4-48.7, ankles 58.0-58.2, 1029-1031 fused per joint; filtered 47.9 mm). The timing
# guards likewise: 99.77 % within 1 ms (the paper: 98.37 %; 97.2 % with the earlier 1 s polls),
# the largest error per sensor 1.8 / 0.9 / 1.2 ms (the paper: 8 / 1 / 4; the paper's Windows
# timers are not modelled yet).
checks:
  - {name: fused positions per joint, metric: fused.min, min: 950}
  - {name: k1 alone, metric: accuracy.single_k1.rmse_mm, max: 235}
  - {name: k2 alone, metric: accuracy.single_k2.rmse_mm, max: 238}
  - {name: k3 alone, metric: accuracy.single_k3.rmse_mm, max: 245}
  - {name: trilateration, metric: accuracy.trilateration.rmse_mm, max: 466}
  - {name: trilateration knees, metric: accuracy.trilateration.per_joint.knee_left.rmse_mm, max: 505}
  - {name: trilateration ankles, metric: accuracy.trilateration.per_joint.ankle_right.rmse_mm, max: 267}
  - {name: multiview, metric: accuracy.multiview.rmse_mm, max: 58}
  - {name: multiview hips, metric: accuracy.multiview.per_joint.hip_left.rmse_mm, max: 55}
  - {name: multiview knees, metric: accuracy.multiview.per_joint.knee_left.rmse_mm, max: 56}
  - {name: multiview ankles, metric: accuracy.multiview.per_joint.ankle_right.rmse_mm, max: 67}
  - {name: multiview fused per joint, metric: accuracy.multiview.per_joint.knee_left.n, min: 1000}
  - {name: filtered, metric: accuracy.filtered.rmse_mm, max: 55}
  - {name: frames within 1 ms of the schedule, metric: timing.within_1ms_pct, min: 95.0}
  - {name: k1 largest timing error, metric: timing.per_sensor.k1.max_error_ms, max: 15}
  - {name: k2 largest timing error, metric: timing.per_sensor.k2.max_error_ms, max: 4}
  - {name: k3 largest timing error, metric: timing.per_sensor.k3.max_error_ms, max: 4}
  # Issue 10's target: sync error p99 at most 0.05 ms (measured 0.026; p50 0.0047, max 0.065).
  - {name: sync error p50, metric: timing.sync_error_ms.p50, max: 0.01}
  - {name: sync error p99, metric: timing.sync_error_ms.p99, max: 0.05}
  - {name: sync error max, metric: timing.sync_error_ms.max, max: 0.1}
  - {name: no rejected datagrams, metric: rejected_datagrams, max: 0}
  # Gait parameters of the most accurate fused method against the same analysis of the truth
  # (issue 9's targets).
  - {name: cadence within 2 % of the truth, metric: gait.cadence_steps_per_min.error_pct, min: -2, max: 2}
  - {name: step length within 3 cm of the truth, metric: gait.step_length_m.error, min: -0.03, max: 0.03}
  - {name: walking speed within 3 % of the truth, metric: gait.speed_m_s.error_pct, min: -3, max: 3}
