name: bad_too_far
rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1]}
    - {name: k2, position_m: [12, 0, 1]}
    - {name: k3, position_m: [6, 4, 1]}
