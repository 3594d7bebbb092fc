name: board
duration_s: 2
rig:
  point_side: below
  sensors:
    - {name: a, position_m: [0, 0, 1], yaw_deg: 60, intrinsics: {k1: 0, k2: 0, k3: 0, p1: 0, p2: 0}}
    - {name: b, position_m: [3, 0, 1], yaw_deg: 120, mounting_error: {position_m: [0.01, 0, 0], yaw_deg: 1}}
    - {name: c, position_m: [1.5, 4.6, 1], yaw_deg: -90, pitch_deg: -10, roll_deg: 2}
scene:
  kind: static_board
  board: {center_m: [1.5, 2.0, 0.5], width_m: 0.6, height_m: 0.6, thickness_m: 0.01, yaw_deg: 10}
sensor_model:
  tracker_errors: {enabled: true, outliers: false, hip: {common_offset_mm: 5}}
  multipath: {enabled: true, bias_mm: 10}
reference:
  accuracy.trilateration.rmse_mm: 12.2
checks:
  - {name: fused, metric: fused.min, min: 10}
  - {metric: accuracy.single_a.rmse_mm, max: 50}
