# The thesis's model exactly (chapter 4; shared/docs/RADAR_ISM.md): the penetration-aware empty
# area with penetration weight 1 past every target, its ISM parameters, and none of the later
# options. `parmg map --config thesis`; the demo's "thesis" column. Everything else (grid, filter,
# mounts) comes from nuscenes.yaml.
extends: nuscenes.yaml

layers:
  hit_priority_s: 0.0           # off: free evidence of one scan may lower a cell another scan hit
  shield_above_log_odds: 0.0    # off: surely occupied cells get the full free update
  shield_max_drop_log_odds: 0.0
  occlusion_above_log_odds: 0.0 # off: every detection is used, whatever the map holds before it
  evidence: bayes               # one log-odds layer: free and occupied evidence in one sum
  negative_stop_above_log_odds: 0.0

sensor_model:
  params:
    p_hit: 0.7
    p_free_near: 0.35
    free_range_scale_m: 25.0
    max_cone_gap_deg: 30.0      # RADAR_ISM.md's reading (the thesis sets no limit; its figure 4.3 has 23 deg)
    free_beam_k_sigma: 2.5      # beams as wide as the occupied area (k_sigma)
    occupied_k_sigma: 2.5
    spread_sigma_azimuth_deg: .inf
    accuracy: datasheet
    penetration: 1.0            # free evidence past a nearer target at full weight
    empty_area: penetrating
    block_rcs_dbsm: .inf        # every target lets the wave through
    beam_min_rcs_dbsm: -.inf    # every target frees the space before it
    detection_probability: 0.0  # no negative information: free space only where a detection was
