name: bad_wrong_type
duration_s: ten
rig:
  sensors:
    - {name: k1, position_m: [0, 0, 1]}
    - {name: k2, position_m: [4, 0, 1]}
    - {name: k3, position_m: [2, 4, 1]}
