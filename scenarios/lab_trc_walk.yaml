# lab_trc_walk: paper_walk's rig, clocks, network and sensor model, the mannequin driven by a
# lab's own marker recording instead of a BVH clip: OpenSim's example trial (a TRC file) and its
# standing trial. What a lab does with its own recording: point walk.clip at the TRC file, add
# the standing trial when the walking trial lacks the knee and ankle markers, and name the
# markers (walk.markers) if they are named neither as OpenSim's example nor as Plug-in Gait.
# How the joints are derived from the markers: sim/marker_motion.h (and docs/architecture.md).
name: lab_trc_walk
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
    # OpenSim's example gait trial (data/SOURCES.md): 41 skin markers at 60 Hz, walking on
    # the spot as on a treadmill (the belt's ~1.1 m/s is taken out); the knee and ankle
    # landmarks come from the standing trial through the thigh and shank marker clusters.
    clip: motion/opensim_gait2354/subject01_walk1.trc
    static_trial: motion/opensim_gait2354/subject01_static.trc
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

# Regression guards, as paper_walk's: the values measured when they were set (seed 1) plus about
# a seventh. Single sensors 200-211 mm; trilateration 411 mm; multiview 50.6 mm (hips 43.8-44.1,
# knees 44.9-48.0, ankles 59.7-60.0; 984-1002 fused per joint); filtered 49.3 mm. The clients,
# clocks, network and sync are paper_walk's, so is the timing: 99.77 % within 1 ms, the largest
# error per sensor 1.8 / 0.9 / 1.2 ms. The recording's gait cycle (1.233 s) matches the force plates'
# stride of the trial (~1.24 s, data/SOURCES.md).
checks:
  - {name: fused positions per joint, metric: fused.min, min: 950}
  - {name: a gait cycle of the recording's stride, metric: motion.cycle_s, min: 1.18, max: 1.30}
  - {name: the treadmill's belt taken out, metric: motion.markers.belt_speed_m_s, min: 0.9, max: 1.3}
  - {name: k1 alone, metric: accuracy.single_k1.rmse_mm, max: 230}
  - {name: k2 alone, metric: accuracy.single_k2.rmse_mm, max: 240}
  - {name: k3 alone, metric: accuracy.single_k3.rmse_mm, max: 240}
  - {name: trilateration, metric: accuracy.trilateration.rmse_mm, max: 470}
  - {name: multiview, metric: accuracy.multiview.rmse_mm, max: 58}
  - {name: multiview hips, metric: accuracy.multiview.per_joint.hip_left.rmse_mm, max: 51}
  - {name: multiview knees, metric: accuracy.multiview.per_joint.knee_left.rmse_mm, max: 55}
  - {name: multiview ankles, metric: accuracy.multiview.per_joint.ankle_right.rmse_mm, max: 69}
  - {name: filtered, metric: accuracy.filtered.rmse_mm, max: 57}
  - {name: frames within 1 ms of the schedule, metric: timing.within_1ms_pct, min: 95.0}
  - {name: k1 largest timing error, metric: timing.per_sensor.k1.max_error_ms, max: 15}
  - {name: k2 largest timing error, metric: timing.per_sensor.k2.max_error_ms, max: 4}
  - {name: k3 largest timing error, metric: timing.per_sensor.k3.max_error_ms, max: 4}
  - {name: no rejected datagrams, metric: rejected_datagrams, max: 0}
  - {name: cadence within 2 % of the truth, metric: gait.cadence_steps_per_min.error_pct, min: -2, max: 2}
  - {name: step length within 3 cm of the truth, metric: gait.step_length_m.error, min: -0.03, max: 0.03}
  - {name: walking speed within 3 % of the truth, metric: gait.speed_m_s.error_pct, min: -3, max: 3}
