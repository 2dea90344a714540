# The thesis's model with the LiDAR-style empty area: beams and cones end at the first target in
# their direction (penetration 0). The demo's "line of sight" column.
extends: thesis.yaml

sensor_model:
  params:
    empty_area: line_of_sight
