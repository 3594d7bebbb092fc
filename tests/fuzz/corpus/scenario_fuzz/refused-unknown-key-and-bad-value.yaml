rig:
  sensors:
    - {name: k1, position_m: [0, 0, 2], pitch_deg: 95}
    - {name: k2, position_m: [3, 0, 2]}
    - {name: k3, position_m: [1.5, 4, 2]}
  calibration: no-such-calibration.json
schedule: {slot_ms: 15, fusoin_slots: 1}
