rig:
  sensors:
    - {name: k1, position_m: [0, 0, 2.2], clock: {offset_ms: 10, drift_ppm: 20, timer_tick_us: 1000, receive_stamp_in_loop: true}}
    - {name: k2, position_m: [3.6, 0, 2.2], address: "127.0.0.1:7612"}
    - {name: k3, position_m: [1.8, 4.6, 2.2]}
server:
  address: "127.0.0.1:7610"
  clock: {stall_pct: 1, stall_ms_mean: 3, stall_ms_std: 5}
  output_write_ms: {min: 2, max: 7, pct: 50}
network:
  link: {delay_ms_mean: 0.35, delay_ms_jitter: 0.15, loss_pct: 1}
scene:
  walk:
    clip: motion/opensim_gait2354/subject01_walk1.trc
    static_trial: motion/opensim_gait2354/subject01_static.trc
    markers: {r_heel: RCAL, l_wrist: [LWRA, LWRB]}
    script_steps: [3, -4]
    fit_script_to_line: false
