# Two UMRR-type corner radars (model umrr_ism) on a vehicle driving 3 s at 5 m/s: a wall 6 m to
# the left, a parked car and a pole to the right, an overhead sign 5 m up across the road at x = 30.
name: umrr
sensors:
  - {name: CORNER_LEFT, translation: [3.5, 0.8, 0.5], rotation: [0.9238795325112867, 0, 0, 0.3826834323650898], model: umrr_ism}
  - {name: CORNER_RIGHT, translation: [3.5, -0.8, 0.5], rotation: [0.9238795325112867, 0, 0, -0.3826834323650898], model: umrr_ism}
