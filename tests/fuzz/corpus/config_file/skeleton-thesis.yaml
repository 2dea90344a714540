extends: nuscenes.yaml
layers:
  hit_priority_s: 0.0
  shield_above_log_odds: 0.0
sensor_model:
  params:
    p_hit: 0.7
    spread_sigma_azimuth_deg: .inf
    empty_area: penetrating
    nested: {a: 1, b: [2, 3], c: text}
