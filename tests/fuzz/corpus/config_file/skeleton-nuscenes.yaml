grid:
  resolution_m: 0.25
  edge_m: 100.0
  memory_limit_mb: 512
  window_margin_cells: 2
  scroll_step_cells: 16
layers:
  log_odds_limit: 7.0
  dynamic_tau_s: 0.1
  dynamic_forget_below: 0.001
  hit_priority_s: 0.1
  shield_above_log_odds: 3.0
  shield_max_drop_log_odds: 0.5
  occlusion_above_log_odds: 1.0
  occlusion_margin_m: 1.5
split:
  method: velocity
  v_dynamic_mps: 1.0
  moving_dyn_props: [0, 2, 6]
filter:
  quality_filters: true
  invalid_states: [0]
  dyn_props: [0, 1, 2, 3, 4, 5, 6]
  ambig_states: [3]
  max_pdh0: 7
  max_range_m: 50.0
vehicle:
  reference_view: [1.3, 0.0, 1.56]
sensor_model:
  name: radar_ism
  plugin: ''
  params:
    sigma_azimuth_near_at_deg: [0.0, 45.0, 60.0]
    p_hit: 0.6
    accuracy: datasheet
    block_rcs_dbsm: .inf
sensors:
  - {name: RADAR_FRONT, translation: [3.41, 0.00, 0.50], yaw_deg: 0.0}
  - {name: RADAR_FRONT_LEFT, translation: [2.42, 0.80, 0.78], yaw_deg: 88.0}
