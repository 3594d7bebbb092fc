# A run too short (0.1 s) for the clients to synchronize: nothing is fused, so a check on the
# trilateration's RMSE has no value and fails (exit 1), while results.json is still written.
name: unmeasured_metric
duration_s: 0.1
rig:
  sensors:
    - {name: k1, position_m: [0.0, 0.0, 1.35], yaw_deg: 43.73}
    - {name: k2, position_m: [4.6, 0.0, 1.35], yaw_deg: 136.27}
    - {name: k3, position_m: [2.3, 4.6, 1.35], yaw_deg: 270.0}
scene:
  kind: walk
  walk: {line_start_m: [0.8, 2.2, 0], line_end_m: [3.8, 2.2, 0]}
checks:
  - {name: trilateration accuracy, metric: accuracy.trilateration.rmse_mm, max: 50}
