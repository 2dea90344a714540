	sync:
  lidar: 0.25
radar_calib:
  range_res: 0.5
