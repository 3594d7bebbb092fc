# paper_timing: the paper's timing table (Yang et al., Sec. IV; PAPER.md "Time schedule"):
# 67.725 s, 4518 frames, 98.37 % within 1 ms of the schedule, largest errors 8 / 1 / 4 ms for
# k1 / k2 / k3, frames 45 ms apart. paper_walk's rig, sensors, network and sync, with what the
# paper's PCs did to the timing (docs/timing.md says which parameter gives which figure):
# - Windows timers at 1 ms (timeBeginPeriod(1)): every host's timers fire on a 1 ms tick, late
#   by the wake-up latency (timer_tick_us);
# - the 45 ms iteration: 3 send slots of 15 ms, no fusion slot (fusion_slots 0);
# - the server's user-space receive stamps and its output file, written after a fusion: now and
#   then (4 % of cycles) it blocks the loop 2-7 ms, and the next datagram (k1's) waits.
name: paper_timing
seed: 1
duration_s: 67.725   # the paper's session: 67.725 s, 4518 frames

rig:
  point_side: below
  sensors:
    - name: k1
      position_m: [0.0, 0.0, 2.2]
      yaw_deg: 48.01
      pitch_deg: -28.0
      clock: {offset_ms: 37.5, drift_ppm: 42.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300, timer_tick_us: 1000}
      device: {drift_ppm: 25.0, clock_offset_s: 1.2, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7611"
    - name: k2
      position_m: [3.6, 0.0, 2.2]
      yaw_deg: 131.99
      pitch_deg: -28.0
      clock: {offset_ms: -120.25, drift_ppm: -18.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300, timer_tick_us: 1000}
      device: {drift_ppm: -40.0, clock_offset_s: 4.1, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7612"
    - name: k3
      position_m: [1.8, 4.6, 2.2]
      yaw_deg: 270.0
      pitch_deg: -28.0
      clock: {offset_ms: 250.0, drift_ppm: 75.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300, timer_tick_us: 1000}
      device: {drift_ppm: 60.0, clock_offset_s: 7.4, transfer_latency_ms: 0.0}
      address: "127.0.0.1:7613"

server:
  address: "127.0.0.1:7610"
  # A user-space receive stamp (no kernel timestamps), and the output file written after a
  # fusion, blocking the loop 2-7 ms in 4 % of the cycles (a buffered write that flushes).
  clock: {offset_ms: 0.0, drift_ppm: 0.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300, timer_tick_us: 1000,
          receive_stamp_in_loop: true}
  output_write_ms: {min: 2, max: 7, pct: 4}

network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 0.0}   # a quiet switched LAN

schedule: {fusion_slots: 0}   # the paper's timing run: 3 client slots of 15 ms = 45 ms, the fusion at the next cycle's start
# The clock sync (NTPv4, docs/timing.md): on the LAN, 20 exchanges a second per client (48-byte
# packets, ~2 KB/s) after a 1 s burst of 100, and a 512-exchange window (~25 s): sync error p99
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

# The paper's figures, printed next to this run's.
reference:
  timing.frames: 4518
  timing.within_1ms_pct: 98.37
  timing.per_sensor.k1.max_error_ms: 8
  timing.per_sensor.k2.max_error_ms: 1
  timing.per_sensor.k3.max_error_ms: 4

# Issue 10's targets: within 1 ms for 97.4-99.4 % of frames, 4518 frames within 1 %, each
# client's largest error 1-15 ms. Measured (seed 1): 98.31 %, 4509 frames, 7.06 / 1.52 / 2.09 ms
# (seeds 2 and 3: 98.83 and 98.62 %, 7.3 / 2.9 / 10.3 and 7.6 / 4.2 / 3.5 ms).
checks:
  - {name: frames within 1 ms (the paper 98.37 %), metric: timing.within_1ms_pct, min: 97.4, max: 99.4}
  - {name: frames (the paper 4518), metric: timing.frames, min: 4473, max: 4563}
  - {name: k1 largest timing error (the paper 8 ms), metric: timing.per_sensor.k1.max_error_ms, min: 1, max: 15}
  - {name: k2 largest timing error (the paper 1 ms), metric: timing.per_sensor.k2.max_error_ms, min: 1, max: 15}
  - {name: k3 largest timing error (the paper 4 ms), metric: timing.per_sensor.k3.max_error_ms, min: 1, max: 15}
  - {name: no rejected datagrams, metric: rejected_datagrams, max: 0}
