rig:
  sensors:
    - {name: k1, position_m: [0, 0, 2.2], pitch_deg: -28, device: {frame_period_ms: 33.333, frame_phase_ms: 1}}
    - {name: k2, position_m: [3.6, 0, 2.2], pitch_deg: -28, device: {frame_period_ms: 33.333}}
    - {name: k3, position_m: [1.8, 4.6, 2.2], pitch_deg: -28, device: {frame_period_ms: 33.333}}
schedule: {fusion_slots: 1}
fusion:
  rate: frame
  multiview: {min_views: 2, gate_z: 3.09, time_align: true, swap_repair: false}
  filter: {acceleration_sd_m_s2: 2, gate_chi2: 16.27, max_rejections: 3, max_gap_s: 0.5}
measurement:
  depth_source: patch_band_median
  band_reference: densest_cluster
  band_half_width_mm: 150
  centre_offset_mm: {hip: 125, knee: 81, ankle: 39, target: 5}
sync: {burst_count: 8, burst_interval_ms: 20, poll_interval_s: 1, window_size: 16}
