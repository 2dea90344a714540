name: umrr
sensors:
  - {name: CORNER_LEFT, translation: [3.5, 0.8, 0.5], rotation: [0.9238795325112867, 0, 0, 0.3826834323650898], model: umrr_ism}
  - {name: CORNER_RIGHT, translation: [3.5, -0.8, 0.5], rotation: [0.9238795325112867, 0, 0, -0.3826834323650898]}
