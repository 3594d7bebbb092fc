# faults/duplicate: for 4 s a fifth of the datagrams from and to k1 arrive twice (a switch loop,
# a retransmitting bridge). The rules: a measurement's second copy is rejected as a duplicate
# and counted, an NTP answer's second copy matches no outstanding request and is dropped, and
# nothing changes in what is fused.
name: faults_duplicate
seed: 1
duration_s: 12.0

rig:
  point_side: below
  sensors:
    - name: k1
      position_m: [0.0, 0.0, 2.2]
      yaw_deg: 48.01
      pitch_deg: -28.0
      clock: {offset_ms: 37.5, drift_ppm: 42.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: 25.0, clock_offset_s: 1.2}
    - name: k2
      position_m: [3.6, 0.0, 2.2]
      yaw_deg: 131.99
      pitch_deg: -28.0
      clock: {offset_ms: -120.25, drift_ppm: -18.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: -40.0, clock_offset_s: 4.1}
    - name: k3
      position_m: [1.8, 4.6, 2.2]
      yaw_deg: 270.0
      pitch_deg: -28.0
      clock: {offset_ms: 250.0, drift_ppm: 75.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}
      device: {drift_ppm: 60.0, clock_offset_s: 7.4}

server:
  clock: {wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}

network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 0.0}

schedule: {fusion_slots: 1}
sync: {burst_count: 100, burst_interval_ms: 10, poll_interval_s: 0.05, window_size: 512}
measurement: {patch_px: 20, depth_source: tracker_joint}

scene:
  kind: walk
  walk:
    line_start_m: [0.3, 2.0, 0.0]
    line_end_m: [3.3, 2.0, 0.0]

sensor_model:
  depth_noise: false
  flying_pixels: {enabled: false}
  edge_filter: {enabled: false}
  tracker: ideal

faults:
  - {kind: duplicate, host: k1, start_s: 4.0, end_s: 8.0, duplicate_pct: 20}

checks:
  - {name: full fusion throughout, metric: faults.0.cycles_incomplete, max: 0}
  - {name: the copies were made, metric: network.duplicated, min: 25}
  - {name: every measurement's copy is rejected as a duplicate, metric: server.rejected_duplicate, min: 5}
  - {name: k1's stamps stayed in sync, metric: faults.0.max_send_clock_error_ms, max: 2.0}
  - {name: the clocks stayed in sync, metric: timing.sync_error_ms.max, max: 0.5}
  - {name: "accuracy as without faults (6.4 mm, from the frames of free-running sensors up to 33 ms apart)", metric: accuracy.trilateration.rmse_mm, max: 10.0}
