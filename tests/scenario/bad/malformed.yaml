name: bad_malformed
rig:
  sensors: [ {name: k1, position_m: [0, 0, 1]
