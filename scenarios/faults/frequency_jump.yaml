# faults/frequency_jump: k2's oscillator jumps from -18 to +400 ppm at 4 s (a VM migrated to
# another host, a thermal jump). No step: the sync's drift fit follows it; the rules: its
# stamps stay within 2 ms of the server's, and fusion is never interrupted for more than 2
# cycles.
name: faults_frequency_jump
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
  - {kind: frequency_jump, host: k2, at_s: 4.0, drift_ppm: 400}

checks:
  - {name: back to full fusion within 2 cycles, metric: faults.0.recovered_after_cycles, min: 0, max: 2}
  - {name: k2's stamps stayed in sync, metric: faults.0.max_send_clock_error_ms, max: 2.0}
  - {name: the sync followed the new drift, metric: timing.sync_error_ms.max, max: 1.0}
  - {name: "accuracy as without faults (6.4 mm, from the frames of free-running sensors up to 33 ms apart)", metric: accuracy.trilateration.rmse_mm, max: 10.0}
