name: bad_unknown_key
rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1], yaw_deg: 45}
    - {name: k2, position_m: [4, 0, 1], yaw_deg: 135}
    - {name: k3, position_m: [2, 4, 1], yaw_deg: 270}
network:
  link: {delay_ms_mean: 0.3, dealy_ms_jitter: 0.1}
