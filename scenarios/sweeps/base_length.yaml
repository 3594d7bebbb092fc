# base_length: paper_walk's isosceles rig with its base (k1 to k2) from 3.0 to 4.8 m, k3 at the apex
# 4.6 m from the base, the 3 m walking line centred between k1 and k2 at y = 2.0 m, every sensor
# turned toward the line's centre (k1's yaw atan2(2.0, B/2), k2's 180 deg minus it, k3's 270 deg;
# the values below are computed so). Full-length runs.
base: ../paper_walk.yaml
figures_only: true
metrics: [accuracy.multiview.rmse_mm, accuracy.filtered.rmse_mm, accuracy.trilateration.rmse_mm, fused.min,
          gait.cadence_steps_per_min.error_pct, gait.step_length_m.error]
parameters:
  - name: base_m
    choices:
      - value: 3.0
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=53.13", "rig.sensors[1].position_m=[3.00, 0.0, 2.2]", "rig.sensors[1].yaw_deg=126.87", "rig.sensors[2].position_m=[1.50, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.00, 2.0, 0.0]", "scene.walk.line_end_m=[3.00, 2.0, 0.0]"]
      - value: 3.6
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=48.01", "rig.sensors[1].position_m=[3.60, 0.0, 2.2]", "rig.sensors[1].yaw_deg=131.99", "rig.sensors[2].position_m=[1.80, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.30, 2.0, 0.0]", "scene.walk.line_end_m=[3.30, 2.0, 0.0]"]
      - value: 4.2
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=43.60", "rig.sensors[1].position_m=[4.20, 0.0, 2.2]", "rig.sensors[1].yaw_deg=136.40", "rig.sensors[2].position_m=[2.10, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.60, 2.0, 0.0]", "scene.walk.line_end_m=[3.60, 2.0, 0.0]"]
      - value: 4.8
        set: ["rig.sensors[0].position_m=[0.0, 0.0, 2.2]", "rig.sensors[0].yaw_deg=39.81", "rig.sensors[1].position_m=[4.80, 0.0, 2.2]", "rig.sensors[1].yaw_deg=140.19", "rig.sensors[2].position_m=[2.40, 4.6, 2.2]", "rig.sensors[2].yaw_deg=270.0", "scene.walk.line_start_m=[0.90, 2.0, 0.0]", "scene.walk.line_end_m=[3.90, 2.0, 0.0]"]
