# height_tilt: paper_walk's rig with every sensor at heights 1.8-2.6 m and tilts -16 to -40 deg
# (25 points, full-length runs): where the paper's method and the multi-view fusion are best.
base: ../paper_walk.yaml
figures_only: true
metrics: [accuracy.multiview.rmse_mm, accuracy.filtered.rmse_mm, accuracy.trilateration.rmse_mm, fused.min,
          geometry_preview.points.ankle_left.in_view_of_all_three_pct]
parameters:
  - name: height_m
    grid: {from: 1.8, to: 2.6, steps: 5}
    set: ["rig.sensors[0].position_m=[0.0, 0.0, {}]", "rig.sensors[1].position_m=[3.6, 0.0, {}]",
          "rig.sensors[2].position_m=[1.8, 4.6, {}]"]
  - name: pitch_deg
    grid: {from: -16, to: -40, steps: 5}
    set: ["rig.sensors[0].pitch_deg={}", "rig.sensors[1].pitch_deg={}", "rig.sensors[2].pitch_deg={}"]
