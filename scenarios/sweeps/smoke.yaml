# smoke: a 6-point sweep for CI (seconds): paper_walk's rig at three sensor heights and two
# tilts, 5 s each, results.json only. The tilt of -95 deg is one the loader refuses (pitch must
# be within +/-89 deg): those three points are recorded with their error, and the sweep goes on.
base: ../paper_walk.yaml
duration_s: 5
metrics: [accuracy.multiview.rmse_mm, accuracy.trilateration.rmse_mm, fused.min, timing.within_1ms_pct]
parameters:
  - name: height_m
    values: [1.8, 2.2, 2.6]
    set: ["rig.sensors[0].position_m=[0.0, 0.0, {}]", "rig.sensors[1].position_m=[3.6, 0.0, {}]",
          "rig.sensors[2].position_m=[1.8, 4.6, {}]"]
  - name: pitch_deg
    values: [-28, -95]
    set: ["rig.sensors[0].pitch_deg={}", "rig.sensors[1].pitch_deg={}", "rig.sensors[2].pitch_deg={}"]
