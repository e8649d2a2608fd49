# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# A long straight tunnel, failure: walls 4.2 m and 3.0 m from the route, no openings in sensor range.
name: heldout-tunnel
static:
  - {type: polyline, points: [[-320, 4.2], [320, 4.2]], kind: wall, reflectivity: 0.8}
  - {type: polyline, points: [[-320, -3.0], [320, -3.0]], kind: wall, reflectivity: 0.8}
trajectory: {type: line, start: [0, 0, 0], speed: 11.0, frames: 40}
