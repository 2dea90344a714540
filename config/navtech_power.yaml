# PARMG config for a Navtech spinning radar with the power row as evidence: no detection step, each
# bin's power straight into the map (plugins/power_row; docs/spinning-radar.md, "The power row as
# evidence"): parmg map <folder> --config navtech_power. [Q] marks a value chosen on the Oxford sample.
extends: navtech.yaml

spinning_radar:
  detector: power                   # every bin of at least the threshold, with its power
  threshold: 60                     # [Q] = power_floor: weaker bins would carry no evidence

sensor_model:
  name: power_row
  params:
    half_fov_deg: 11.25             # one sector, half of spinning_radar.sector_deg
    max_range_m: 100.0
    azimuth_width_deg: 0.9          # 400 azimuths a turn
    range_width_m: 0.25             # a 4.3 cm bin, smeared by the motion within a sweep
    power_floor: 60                 # [Q] counts: no evidence at or below
    power_full: 180                 # [Q] counts: p_max at or above
    power_surface: 110              # [Q] the first bin this strong ends the free area
    p_max: 0.8
    p_free: 0.45
