# sensor_count: 3 vs 4 vs 5 sensors: paper_walk's triangle, then rig5_walk's k4 and k5 added
# (beside the line's ends, turned toward its centre), over three seeds each.
base: ../paper_walk.yaml
figures_only: true
seeds: [1, 2, 3]
metrics: [accuracy.multiview.rmse_mm, accuracy.filtered.rmse_mm, accuracy.least_squares.rmse_mm, fused.min]
parameters:
  - name: sensors
    choices:
      - value: 3
      - value: 4
        set: ["rig.sensors[3]={name: k4, position_m: [-0.4, 3.0, 2.2], yaw_deg: 335.56, pitch_deg: -28.0, clock: {offset_ms: -64.0, drift_ppm: -55.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}, device: {drift_ppm: 15.0, clock_offset_s: 2.9, transfer_latency_ms: 0.0}, address: '127.0.0.1:7614'}"]
      - value: 5
        set: ["rig.sensors[3]={name: k4, position_m: [-0.4, 3.0, 2.2], yaw_deg: 335.56, pitch_deg: -28.0, clock: {offset_ms: -64.0, drift_ppm: -55.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}, device: {drift_ppm: 15.0, clock_offset_s: 2.9, transfer_latency_ms: 0.0}, address: '127.0.0.1:7614'}",
              "rig.sensors[4]={name: k5, position_m: [4.0, 3.0, 2.2], yaw_deg: 204.44, pitch_deg: -28.0, clock: {offset_ms: 180.0, drift_ppm: 30.0, wakeup_latency_us_mean: 150, wakeup_latency_us_std: 300}, device: {drift_ppm: -22.0, clock_offset_s: 5.6, transfer_latency_ms: 0.0}, address: '127.0.0.1:7615'}"]
