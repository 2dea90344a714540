# PARMG preset: the nuScenes vehicle (Renault Zoe) with five Continental ARS 408-21 radars.
# Every key is optional; a missing key takes the built-in default, which is the thesis's model
# (config/thesis.yaml lists it). The keys marked [Q] differ from it: chosen with
# `parmg bench --quality` on simulator seeds 1-8 and reported on seeds 101-108 (docs/radar-ism.md,
# "Map quality"). Units are in the key names.
# Sources: [DS] Continental ARS 408-21 Premium Long Range Radar Sensor 77 GHz, technical data
# sheet (table "Measuring performance"); [ISM] shared/docs/RADAR_ISM.md; [T] the thesis, ch. 4-5.

grid:
  resolution_m: 0.25        # cell edge [T: 1, 0.5, 0.25, 0.166, 0.125 m studied]
  edge_m: 100.0             # ego-view edge; round(edge/resolution) + 1 cells per side [T 5.3]
  memory_limit_mb: 512      # refuse a grid whose layers would need more memory
  window_margin_cells: 2    # extra world-window cells beyond what the ego view needs at any heading, each side
  scroll_step_cells: 16     # the window re-centres once the reference view is this many cells off its centre

layers:
  log_odds_limit: 7.0       # clamp to [-7, 7], i.e. p in [9e-4, 0.9991] [T 4.3.1]
  dynamic_tau_s: 0.1        # dynamic layer forgets by exp(-dt/tau): 10 % after three 13 Hz cycles [T fig 4.4]
  dynamic_forget_below: 0.001  # |L_d| below this becomes exactly unknown
  hit_priority_s: 0.0       # a cell a detection hit less than this ago gets no free update from another scan (0: off; measured, no gain)
  shield_above_log_odds: 0.0     # static cells at least this sure lose at most ... (0: off; measured, no gain)
  shield_max_drop_log_odds: 0.0  # ... this much to the free evidence of one scan
  occlusion_above_log_odds: 3.0  # [Q] drop detections behind a cell at least this sure (ghosts, through-car returns; 0: off)
  occlusion_margin_m: 1.5        # ... unless that cell lies within this of the detection (its own surface)
  evidence: evidential           # [Q] bayes: one log-odds layer [T 4.3]; evidential: occupied and free evidence summed apart
  free_discount_log_odds: 2.0    # evidential: a cell's free evidence counts exp(-O / this) for its occupied evidence O
  negative_stop_above_log_odds: 1.0  # [Q] free evidence past line of sight stops at a static cell at least this sure (0: off)
  negative_stop_margin_m: 0.5    # ... this short of it

spinning_radar:                  # spinning radars' power images (Oxford format, RADIATE); docs/spinning-radar.md, config/navtech.yaml
  detector: k_strongest          # ca_cfar | os_cfar | k_strongest, measured on the Oxford sample
  guard_bins: 4                  # CFAR: bins either side of the cell under test left out of the noise
  training_bins: 20              # CFAR: bins either side beyond the guard that estimate the noise
  threshold: 90.0                # k_strongest: the least power kept, in the image's counts; CFAR: counts over the noise
  os_rank: 0.75                  # OS-CFAR: the noise is this quantile of the training bins
  k_strongest: 12                # bins kept per azimuth (CFEAR's k)
  peaks_only: true               # the strongest bin of each run of adjacent detected bins
  min_range_m: 2.0               # the bright near-range band (~1.5 m on the Oxford scans)
  sector_deg: 22.5               # virtual sensors of this span, each at its own time and pose
  range_step_m: 0.0              # metres per range bin (0: the format's own)

split:
  method: velocity          # velocity: |v_comp| > v_dynamic_mps is dynamic; dyn_prop: by class [ISM 2]
  v_dynamic_mps: 1.0
  moving_dyn_props: [0, 2, 6]  # ARS 408 dyn_prop: 0 moving, 2 oncoming, 6 crossing moving

filter:                     # nuScenes devkit defaults plus the thesis's 50 m range gate [ISM 1]
  quality_filters: true
  invalid_states: [0]
  dyn_props: [0, 1, 2, 3, 4, 5, 6]
  ambig_states: [3]
  max_pdh0: 7               # keep pdh0 <= this (1: <25 %, 3: 75 %, 6: 99.9 % false-alarm probability)
  max_range_m: 50.0

vehicle:
  # Reference view in the ego frame (rear axle, x forward, y left, z up): top centre of the
  # Renault Zoe (length 4.08 m, height 1.56 m; centre about 1.3 m ahead of the rear axle).
  reference_view: [1.3, 0.0, 1.56]

sensor_model:
  name: radar_ism           # found as libparmg_radar_ism.so on the plugin search path
  params:
    sigma_range_near_m: 0.10          # [DS] distance accuracy, near range: +-0.10 m
    sigma_range_far_m: 0.40           # [DS] distance accuracy, far range: +-0.40 m
    sigma_azimuth_near_at_deg: [0.0, 45.0, 60.0]
    sigma_azimuth_near_deg: [0.3, 1.0, 5.0]   # [DS] azimuth accuracy near: +-0.3 deg @0, +-1 deg @45, +-5 deg @60
    sigma_azimuth_far_deg: 0.1        # [DS] azimuth accuracy, far range: +-0.1 deg
    near_half_fov_deg: 60.0           # [DS] azimuth field of view, near range: -60 ... +60 deg
    near_range_at_deg: [0.0, 45.0, 60.0]
    near_range_m: [70.0, 70.0, 20.0]  # [DS] near range: 0.20-70 m within +-45 deg, 0.20-20 m at +-60 deg
    far_half_fov_deg: 9.0             # [DS] azimuth field of view, far range: -9 ... +9 deg
    far_range_m: 250.0                # [DS] far range: 0.20-250 m
    max_range_m: 100.0                # evidence raster reach (detections beyond filter.max_range_m are gated anyway)
    k_sigma: 2.5                      # truncation of the Gaussian, > 95 % of its mass [T 4.3.1]
    p_hit: 0.8                        # [Q] peak occupancy of a unit-weight target (thesis reading 0.7 [ISM 3])
    rcs_0_dbsm: 0.0                   # RCS weight 0.5 + sigmoid((rcs - rcs_0) / rcs_scale) in (0.5, 1.5) [T, ISM 3]
    rcs_scale_db: 5.0
    p_free_near: 0.45                 # [Q] p_free(r) = 0.5 - (0.5 - p_free_near) exp(-r / free_range_scale) (0.35 [ISM 3])
    free_range_scale_m: 25.0
    max_cone_gap_deg: 2.0             # [Q] widest cone between azimuth neighbours (30 [ISM 3]; thesis fig 4.3 has 23 deg)
    free_beam_k_sigma: 0.5            # [Q] half-width of a free beam in sigma_azimuth (k_sigma, 2.5, in the thesis)
    occupied_k_sigma: 1.0             # [Q] truncation of the occupied area (<= k_sigma)
    spread_sigma_azimuth_deg: 0.7     # [Q] occupied evidence x min(1, this / sigma_azimuth): wide footprints hold less (.inf: off)
    accuracy: datasheet               # datasheet | rms_codes (sigma from x_rms/y_rms; measured, rejected)
    penetration: 1.0                  # weight of free evidence past a nearer target: 1 thesis, 0 LiDAR-style
    empty_area: line_of_sight         # [Q] penetrating (the thesis) | line_of_sight (LiDAR-style, forces penetration 0)
    detection_probability: 0.3333     # [Q] negative information: P_d of a surface in view, no detection -> log(1 - P_d(r)) free (0: off; needs line_of_sight)
    detection_range_m: 70.0           # ... P_d(r) = detection_probability * logistic(40 log10(this / r) / detection_slope_db) [DS near range 70 m]
    detection_slope_db: 3.0
    negative_window_deg: 2.0          # ... a detection within max(this, negative_window_m / r) of a direction ends its negative information
    negative_window_m: 1.0
    negative_margin_m: 1.0            # ... this short of the detection
    block_rcs_dbsm: .inf              # with penetrating: targets at least this strong block the wave (measured, rejected)
    beam_min_rcs_dbsm: -.inf          # targets weaker than this free nothing (no beam, no cone; measured, rejected)
    p_min: 0.0009                     # per-scan probability clamp [T 4.3.1]
    p_max: 0.9991
    azimuth_step_deg: 0.1             # azimuth bin of the free-space raster
    range_step_m: 0.05                # range bin of the free-evidence table
    patch_bins_per_sigma: 4           # occupied patch bins per sigma, both axes

# Mounts used when the data brings none (the benchmark and the simulator); nuScenes scenes use
# their own calibrated_sensor records. Approximate nuScenes calibration, ego frame, yaw in degrees.
sensors:
  - {name: RADAR_FRONT,       translation: [3.41, 0.00, 0.50], yaw_deg: 0.0}
  - {name: RADAR_FRONT_LEFT,  translation: [2.42, 0.80, 0.78], yaw_deg: 88.0}
  - {name: RADAR_FRONT_RIGHT, translation: [2.42, -0.80, 0.77], yaw_deg: -91.0}
  - {name: RADAR_BACK_LEFT,   translation: [-0.56, 0.63, 0.53], yaw_deg: 174.0}
  - {name: RADAR_BACK_RIGHT,  translation: [-0.56, -0.62, 0.53], yaw_deg: -176.0}
