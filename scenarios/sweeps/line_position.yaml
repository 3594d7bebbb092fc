# line_position: paper_walk's rig with the 3 m walking line moved from y = 1.0 to 3.0 m (k1 and k2
# on y = 0, k3 at y = 4.6), every sensor turned toward the line's centre (k1's yaw
# atan2(y, 1.8), k2's 180 deg minus it, k3's 270 deg; the values below are computed so).
base: ../paper_walk.yaml
figures_only: true
metrics: [accuracy.multiview.rmse_mm, accuracy.filtered.rmse_mm, accuracy.trilateration.rmse_mm, fused.min,
          gait.cadence_steps_per_min.error_pct, gait.step_length_m.error]
parameters:
  - name: line_y_m
    choices:
      - value: 1.0
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=29.05", "rig.sensors[1].position_m=[3.60, 0.0, 2.2]", "rig.sensors[1].yaw_deg=150.95", "rig.sensors[2].position_m=[1.80, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.30, 1.0, 0.0]", "scene.walk.line_end_m=[3.30, 1.0, 0.0]"]
      - value: 1.5
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=39.81", "rig.sensors[1].position_m=[3.60, 0.0, 2.2]", "rig.sensors[1].yaw_deg=140.19", "rig.sensors[2].position_m=[1.80, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.30, 1.5, 0.0]", "scene.walk.line_end_m=[3.30, 1.5, 0.0]"]
      - value: 2.0
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=48.01", "rig.sensors[1].position_m=[3.60, 0.0, 2.2]", "rig.sensors[1].yaw_deg=131.99", "rig.sensors[2].position_m=[1.80, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.30, 2.0, 0.0]", "scene.walk.line_end_m=[3.30, 2.0, 0.0]"]
      - value: 2.5
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=54.25", "rig.sensors[1].position_m=[3.60, 0.0, 2.2]", "rig.sensors[1].yaw_deg=125.75", "rig.sensors[2].position_m=[1.80, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.30, 2.5, 0.0]", "scene.walk.line_end_m=[3.30, 2.5, 0.0]"]
      - value: 3.0
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=59.04", "rig.sensors[1].position_m=[3.60, 0.0, 2.2]", "rig.sensors[1].yaw_deg=120.96", "rig.sensors[2].position_m=[1.80, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.30, 3.0, 0.0]", "scene.walk.line_end_m=[3.30, 3.0, 0.0]"]
