# faults/partition: k2's PC drops off the network for 2 s (a pulled cable, a switch port that
# resets), on paper_walk's rig, LAN and clocks, with the render-free sensor (exact tracker
# joints: the fault, not the sensor, is under test). The rules (docs/reliability.md): the server
# keeps fusing k1 and k3 and counts k2's measurements missing; k2 keeps its clock model and is
# back to full fusion within 2 cycles of the cable coming back; nothing is fused from k2
# meanwhile.
name: faults_partition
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
  - {kind: partition, host: k2, start_s: 5.0, end_s: 7.0}

checks:
  - {name: back to full fusion within 2 cycles, metric: faults.0.recovered_after_cycles, min: 0, max: 2}
  - {name: nothing from k2 while cut off, metric: faults.0.accepted_during, max: 0}
  - {name: "the partition dropped k2's traffic (measurements, sync)", metric: faults.0.datagrams.dropped, min: 70}
  - {name: k2's stamps stayed in sync, metric: faults.0.max_send_clock_error_ms, max: 2.0}
  - {name: its missing measurements are counted, metric: server.measurements_missing, min: 33}
  - {name: k1 and k3 kept fusing, metric: fused.min, min: 150}
  - {name: "accuracy as without faults (6.4 mm, from the frames of free-running sensors up to 33 ms apart)", metric: accuracy.trilateration.rmse_mm, max: 10.0}
