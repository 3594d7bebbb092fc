# faults/attack_plain: the same spoofing attack on a rig without keys (the review's finding,
# kept as a scenario so the difference stays measured): an attacker sends measurements in k1's
# name for the next two cycles at 150/s, and the first datagram per cycle and sensor wins, so
# k1's genuine ones are rejected as duplicates; and a flood of NTP requests at 5000/s from one
# source is rate-limited (no reflector). The checks state what happens, not what should.
name: faults_attack_plain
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
  - {kind: spoof, host: k1, start_s: 4.0, end_s: 8.0, rate_hz: 150}
  - {kind: sync_flood, start_s: 4.0, end_s: 8.0, rate_hz: 5000}

checks:
  - {name: "forgeries were taken as k1's (their stamps 100 ms and more off the arrival)", metric: faults.0.max_send_clock_error_ms, min: 50}
  - {name: the forgeries took k1's slots (the later ones and the genuine rejected as duplicates), metric: server.rejected_duplicate, min: 500}
  - {name: the forged ranges broke the fusion, metric: server.fusion_failures, min: 100}
  - {name: the flood beyond 200/s is not answered, metric: server.sync_rate_limited, min: 15000}
  - {name: back to full fusion within 2 cycles of the attack's end, metric: faults.0.recovered_after_cycles, min: 0, max: 2}
