# faults/combined: several faults at once and in a row: bursty loss on every link (3-9 s), k2
# partitioned (4-5 s), k1's clock set 1 s back (5 s), k3's client crashing (6-7 s) and k1's
# sensor dropping out (7.5-8 s), k2's oscillator jumping (8 s). The rules as for each alone:
# the server never stops, everything missing is counted, and after the last fault ends the rig
# is back to full fusion within 2 cycles.
name: faults_combined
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
  - {kind: burst_loss, start_s: 3.0, end_s: 9.0, good_to_bad_pct: 3, bad_to_good_pct: 40, loss_bad_pct: 100}
  - {kind: partition, host: k2, start_s: 4.0, end_s: 5.0}
  - {kind: clock_step, host: k1, at_s: 5.0, step_ms: -1000}
  - {kind: client_crash, host: k3, start_s: 6.0, end_s: 7.0}
  - {kind: sensor_outage, host: k1, start_s: 7.5, end_s: 8.0}
  - {kind: frequency_jump, host: k2, at_s: 8.0, drift_ppm: 300}

checks:
  - {name: back to full fusion within 2 cycles of the last fault, metric: faults.0.recovered_after_cycles, min: 0, max: 2}
  - {name: k1 sent nothing out of sync after its step, metric: faults.2.max_send_clock_error_ms, max: 2.0}
  - {name: nothing from k2 while cut off, metric: faults.1.accepted_during, max: 0}
  - {name: nothing from k3 while it was down, metric: faults.3.accepted_during, max: 0}
  - {name: k1 saw its step, metric: clients.k1.clock_steps, min: 1, max: 1}
  - {name: "accuracy as without faults (6.4 mm, from the frames of free-running sensors up to 33 ms apart)", metric: accuracy.trilateration.rmse_mm, max: 10.0}
