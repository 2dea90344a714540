extends: nuscenes.yaml
? [grid]
: {resolution_m: 1}
