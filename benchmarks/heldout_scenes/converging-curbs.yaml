# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1b, favorable: a straight curb on the right, a wall on the left closing in at 9 degrees.
name: heldout-converging-curbs
static:
  - {type: polyline, points: [[-160, -4.0], [260, -4.0]], kind: curb, reflectivity: 0.5}
  - {type: polyline, points: [[-90, 25.0], [70, 0.0]], kind: wall, reflectivity: 0.7}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 40}
