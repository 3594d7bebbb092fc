# paper_static: the paper's static accuracy test (Table II): a planar board whose centre is at
# O_o = (915, 4055, 410) mm in the paper's frame (k1 at the origin, k2 on +x, z up from the
# sensor plane), about 4 m from each of the three sensors. Single-sensor positions (Eq. 8) are
# compared with the trilaterated one. The paper: 18.88 / 17.73 / 22.74 mm for k1 / k2 / k3
# alone, 12.20 mm for the trilateration.
#
# Not stated in the paper, chosen here: k1 and k2 1.83 m apart facing +y (so O_o is 4.16 m from
# each), k3 4.0 m beyond the board facing -y; the sensor plane 1.0 m above the floor, so the
# board centre is 1.41 m high; a 0.6 x 0.6 m board, 10 mm thick, facing the sensors.
name: paper_static
seed: 1
duration_s: 10.0

rig:
  point_side: above
  sensors:
    - {name: k1, position_m: [0.0, 0.0, 1.0], yaw_deg: 90.0}
    - {name: k2, position_m: [1.83, 0.0, 1.0], yaw_deg: 90.0}
    - {name: k3, position_m: [0.915, 8.055, 1.0], yaw_deg: 270.0}

server:
  address: "127.0.0.1:7620"

network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 0.0}

measurement: {patch_px: 20, depth_source: depth_patch}

scene:
  kind: static_board
  board: {center_m: [0.915, 4.055, 1.41], width_m: 0.6, height_m: 0.6, thickness_m: 0.01}

# The simulated Kinect with every default effect (docs/sensor_model.md): depth noise, flying
# pixels and libfreenect2's edge filter, the factory lens, the body tracker's errors (the
# board's centre: offsets and jitter only).
sensor_model:
  depth_noise: true
  tracker: occlusion

# The paper's Table II, printed next to this run's figures.
reference:
  accuracy.single_k1.rmse_mm: 18.88
  accuracy.single_k2.rmse_mm: 17.73
  accuracy.single_k3.rmse_mm: 22.74
  accuracy.trilateration.rmse_mm: 12.20

# The single sensors' bounds are the calibration target of the simulated Kinect (issue 6: the
# paper's 17.73-22.74 mm, widened to 14-28 mm; seed 1 measured 21.95 / 21.24 / 19.99 mm, seeds
# 1-5 18.1-23.8 mm). The trilateration's is a regression guard, the value measured when it was
# set (seed 1: 66.6 mm) plus about a quarter. Why it is far above the paper's 12.20 mm: the
# patch reads the board's front face, 5 mm in front of its centre (the single sensors' bias
# along their axes is 4.98 mm), and z = sqrt(r1^2 - x^2 - y^2) multiplies a range error by
# r / z = 4.16 / 0.41 = 10 at 0.41 m above the sensor plane: z is 63.7 mm low. With a 1 mm
# board (--set scene.board.thickness_m=0.001) the trilateration comes to 22.2 mm (z 13.1 mm
# low); what remains is the tracker's pixel jitter across the rays, which the ranges carry
# into x and z (sd 10.5 and 13.7 mm). docs/sensor_model.md has the breakdown.
checks:
  - {name: fused positions, metric: fused.target, min: 150}
  - {name: k1 alone, metric: accuracy.single_k1.rmse_mm, min: 14, max: 28}
  - {name: k2 alone, metric: accuracy.single_k2.rmse_mm, min: 14, max: 28}
  - {name: k3 alone, metric: accuracy.single_k3.rmse_mm, min: 14, max: 28}
  - {name: trilateration, metric: accuracy.trilateration.rmse_mm, max: 83}
  - {name: no rejected datagrams, metric: rejected_datagrams, max: 0}
