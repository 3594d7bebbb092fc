# ideal: the paper_walk rig with every error source off: no depth noise or edge effects (the
# factory lens stays: the client undoes it exactly), an ideal body tracker
# that reports the exact joint centres, the tracker's depth instead of the surface patch, no
# network delay or loss, perfect clocks, and the three Kinects triggered in phase. The
# trilateration must then recover the true joint centres (a test of the production code path,
# not of the sensors).
name: ideal
seed: 1
duration_s: 10.0

rig:
  point_side: below
  sensors:
    - {name: k1, position_m: [0.0, 0.0, 1.35], yaw_deg: 43.73, device: {frame_phase_ms: 0.5}}
    - {name: k2, position_m: [4.6, 0.0, 1.35], yaw_deg: 136.27, device: {frame_phase_ms: 0.5}}
    - {name: k3, position_m: [2.3, 4.6, 1.35], yaw_deg: 270.0, device: {frame_phase_ms: 0.5}}

server:
  address: "127.0.0.1:7630"

network:
  link: {delay_ms_mean: 0.0, delay_ms_jitter: 0.0, loss_pct: 0.0}

measurement: {patch_px: 20, depth_source: tracker_joint}

scene:
  kind: walk
  walk:
    line_start_m: [0.8, 2.2, 0.0]
    line_end_m: [3.8, 2.2, 0.0]

sensor_model:
  depth_noise: false
  flying_pixels: {enabled: false}
  edge_filter: {enabled: false}
  tracker: ideal            # exact joint centres, no tracker errors

checks:
  - {name: trilateration recovers the joint centres, metric: accuracy.trilateration.rmse_mm, max: 0.01}
  - {name: fused positions per joint, metric: fused.min, min: 150}
  - {name: sync error max, metric: timing.sync_error_ms.max, max: 0.001}
