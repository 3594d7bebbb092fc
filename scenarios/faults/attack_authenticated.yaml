# faults/attack_authenticated: the rig authenticates its datagrams (security.authenticate: a
# key made from the seed; live runs name a key file) and is attacked from the LAN (docs/
# reliability.md): an attacker without the key sends measurements in k1's name for the next two
# cycles at 150/s (the review's attack, which took every cycle from the genuine k1 without
# keys), floods the server with NTP requests at 5000/s, a middlebox flips a bit in a fifth of
# k2's datagrams, and a tenth of k3's are replayed 5 ms later. The rules: each is rejected
# by its reason (unauthenticated, replayed), k1's genuine measurements still win every cycle,
# and nothing fused changes but what the tampering costs k2.
name: faults_attack_authenticated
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

security: {authenticate: true}

faults:
  - {kind: spoof, host: k1, start_s: 4.0, end_s: 8.0, rate_hz: 150}
  - {kind: sync_flood, start_s: 4.0, end_s: 8.0, rate_hz: 5000}
  - {kind: tamper, host: k2, start_s: 4.0, end_s: 8.0, tamper_pct: 20}
  - {kind: replay, host: k3, start_s: 4.0, end_s: 8.0, replay_pct: 10, replay_delay_ms: 5}

checks:
  - {name: the forgeries and the flood are rejected as unauthenticated, metric: server.rejected_unauthenticated, min: 20000}
  - {name: the replays are rejected as replayed, metric: server.rejected_replayed, min: 10}
  - {name: the flood got no answer, metric: server.sync_answered, max: 3000}
  - {name: k1's genuine measurements won every cycle (4 s at 60 ms), metric: faults.0.accepted_during, min: 66}
  - {name: no duplicate (a forgery never took a genuine slot), metric: server.rejected_duplicate, max: 0}
  - {name: back to full fusion within 2 cycles, metric: faults.2.recovered_after_cycles, min: 0, max: 2}
  - {name: k3 threw away replayed answers, metric: clients.k3.rejected_replayed, min: 5}
  - {name: "accuracy as without faults (6.4 mm, from the frames of free-running sensors up to 33 ms apart)", metric: accuracy.trilateration.rmse_mm, max: 10.0}
