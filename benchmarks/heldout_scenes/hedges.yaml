# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1f, failure: hedges on both sides, nothing solid.
name: heldout-hedges
volumes:
  - {type: vegetation, points: [[-150, 3.5], [60, 3.5], [60, 6.0], [-150, 6.0]], density: 3.0, reflectivity: 0.3}
  - {type: vegetation, points: [[64, 3.8], [220, 3.8], [220, 6.5], [64, 6.5]], density: 2.5, reflectivity: 0.3}
  - {type: vegetation, points: [[-150, -7.5], [220, -7.5], [220, -5.0], [-150, -5.0]], density: 4.0, reflectivity: 0.25}
trajectory: {type: line, start: [0, 0, 0], speed: 9.0, frames: 40}
