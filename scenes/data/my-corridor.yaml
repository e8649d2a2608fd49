# The corridor of DESIGN.md section 3: one wall, a pole, a building, a hedge and a car overtaking.
name: my-corridor
static:
  - {type: polyline, points: [[-100, 4], [300, 4]], reflectivity: 0.5, kind: wall}
  - {type: circle, center: [40, -3], radius: 0.15, kind: pole}
  - {type: polygon, points: [[20, -6], [24, -6], [24, -9], [20, -9]], kind: building}
volumes:
  - {type: vegetation, points: [[0, 6], [50, 6], [50, 9], [0, 9]], density: 3.0}
mobile:
  - {type: box, size: [4.5, 1.8], pose: [30, 1.5, 0.0], velocity: [12.0, 0.0]}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 50}
sensor: {range_noise: 0.04, dropout: 0.01}
