# PARMG config for a Navtech CTS350-X spinning radar (Oxford Radar RobotCar, RADIATE; Boreas and
# MulRan use the same radar family) read as it ships: parmg map <folder> --config navtech.
# docs/spinning-radar.md gives the reasons; [DS] marks a value from the radar's published figures,
# [Q] one chosen on the data (Oxford sample), [T] the thesis's model.
extends: nuscenes.yaml

grid:
  resolution_m: 0.25
  edge_m: 100.0

vehicle:
  reference_view: [0.0, 0.0, 0.0]   # the radar is the reference: the view's centre

filter:
  max_range_m: 50.0                 # the view's half edge: nothing beyond it is drawn

spinning_radar:                     # as config/nuscenes.yaml: k_strongest, 12 bins of at least 90 counts, 22.5 deg sectors
  sector_deg: 22.5                  # 16 virtual sensors: at 10 m/s a sector's azimuths lie within 8 cm of its pose

sensor_model:
  name: radar_ism
  params:
    near_half_fov_deg: 11.25        # one sector, half of sector_deg
    near_range_at_deg: [0.0, 11.25]
    near_range_m: [163.0, 163.0]    # [DS] 163 m instrumented range (3768 bins of 4.32 cm)
    far_half_fov_deg: 11.25
    far_range_m: 163.0
    max_range_m: 100.0
    sigma_range_near_m: 0.3         # a few 4.3 cm bins, and the motion within a sweep
    sigma_range_far_m: 0.3
    sigma_azimuth_near_at_deg: [0.0, 11.25]
    sigma_azimuth_near_deg: [1.0, 1.0]   # [DS] 1.8 deg beam (two-sided), 0.9 deg azimuth step
    sigma_azimuth_far_deg: 1.0
    detection_range_m: 100.0
