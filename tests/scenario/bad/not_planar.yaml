name: bad_not_planar
rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1.0]}
    - {name: k2, position_m: [4, 0, 1.2]}
    - {name: k3, position_m: [2, 4, 1.0]}
