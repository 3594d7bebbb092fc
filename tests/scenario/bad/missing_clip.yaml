name: bad_missing_clip
duration_s: 1.0
rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1.35], yaw_deg: 43.73}
    - {name: k2, position_m: [4.6, 0, 1.35], yaw_deg: 136.27}
    - {name: k3, position_m: [2.3, 4.6, 1.35], yaw_deg: 270}
scene:
  kind: walk
  walk: {clip: motion/no_such_clip.bvh, line_start_m: [0.8, 2.2, 0], line_end_m: [3.8, 2.2, 0]}
