# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1c, failure: two parallel guardrails, 7 m and 5 m from the route.
name: heldout-parallel-guardrails
static:
  - {type: polyline, points: [[-160, 7.0], [260, 7.0]], kind: guardrail, reflectivity: 0.5}
  - {type: polyline, points: [[-160, -5.0], [260, -5.0]], kind: guardrail, reflectivity: 0.7}
trajectory: {type: line, start: [0, 0, 0], speed: 15.0, frames: 40}
