# rig5_walk: paper_walk's session and rig with two more Kinects (5 sensors), the what-if of
# "how many sensors": k1-k3 as in paper_walk; k4 and k5 on the same 2.2 m plane at the walking
# line's sides, beyond its ends (x = -0.4 and 4.0 m, y = 3.0 m), 28 deg down and turned toward
# the line's centre (1.8, 2.0). They see the hips always and the ankles 86-89 % of the time
# (`trigait check scenarios/rig5_walk.yaml`: the far end is 4.4 m away). The schedule gives
# each client a slot: 5 x 15 ms + 1 fusion slot = one fused position per 90 ms cycle.
# The trilateration uses k1-k3 (the paper's method is for three); least_squares, multiview and
# filtered use every sensor that saw the joint.
name: rig5_walk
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

    - name: k4
      position_m: [-0.4, 3.0, 2.2]
      yaw_deg: 335.56
      pitch_deg: -28.0
      clock: {offset_ms: -64.0, drift_ppm: -55.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: 15.0, clock_offset_s: 2.9, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7614"
    - name: k5
      position_m: [4.0, 3.0, 2.2]
      yaw_deg: 204.44
      pitch_deg: -28.0
      clock: {offset_ms: 180.0, drift_ppm: 30.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: -22.0, clock_offset_s: 5.6, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7615"

server:
  address: "127.0.0.1:7610"
  clock: {offset_ms: 0.0, drift_ppm: 0.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}

network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 0.0}   # a quiet switched LAN

schedule: {fusion_slots: 1}   # 15 ms slots (the default): 5 client slots + 1 fusion slot = 90 ms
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

# Regression guards: the values measured when they were set (seed 1, every default effect of
# the simulated Kinect on) plus about a seventh: multiview 39.8 mm (hips 29.7-32.5, knees
# 36.3-36.9, ankles 48.5-50.3; paper_walk's three sensors: 50.5), filtered 39.2, 688 fused
# per joint, trilateration 399.6 mm; timing 97.0 % within 1 ms,
# the largest error per sensor 11.7 / 2.7 / 3.2 / 2.5 / 1.9 ms.
checks:
  - {name: multiview, metric: accuracy.multiview.rmse_mm, max: 46}
  - {name: multiview hips, metric: accuracy.multiview.per_joint.hip_left.rmse_mm, max: 38}
  - {name: multiview knees, metric: accuracy.multiview.per_joint.knee_left.rmse_mm, max: 43}
  - {name: multiview ankles, metric: accuracy.multiview.per_joint.ankle_right.rmse_mm, max: 58}
  - {name: multiview fused per joint, metric: accuracy.multiview.per_joint.knee_left.n, min: 650}
  - {name: filtered, metric: accuracy.filtered.rmse_mm, max: 45}
  - {name: k5 alone, metric: accuracy.tracker_k5.rmse_mm, max: 141}
  - {name: trilateration, metric: accuracy.trilateration.rmse_mm, max: 457}
  - {name: frames within 1 ms of the schedule, metric: timing.within_1ms_pct, min: 95.0}
  - {name: k4 largest timing error, metric: timing.per_sensor.k4.max_error_ms, max: 4}
  - {name: k5 largest timing error, metric: timing.per_sensor.k5.max_error_ms, max: 4}
  - {name: sync error p99, metric: timing.sync_error_ms.p99, max: 0.5}
  - {name: no rejected datagrams, metric: rejected_datagrams, max: 0}
