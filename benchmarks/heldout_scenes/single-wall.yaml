# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1a without the boulder, failure: one long wall on the right, open land on the left.
name: heldout-single-wall
static:
  - {type: polyline, points: [[-160, -6.5], [260, -6.5]], kind: wall, reflectivity: 0.6}
trajectory: {type: line, start: [0, 0, 0], speed: 12.0, frames: 40}
