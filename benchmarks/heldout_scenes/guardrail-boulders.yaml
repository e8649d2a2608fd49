# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1a, favorable: a guardrail on the left and three salient boulders on the right.
name: heldout-guardrail-boulders
static:
  - {type: polyline, points: [[-160, 4.5], [260, 4.5]], kind: guardrail, reflectivity: 0.6}
  - {type: polygon, kind: boulder, reflectivity: 0.4, points: [[-6.2, -6.0], [-5.0, -7.3], [-3.4, -7.0], [-2.9, -5.6], [-4.1, -4.6], [-5.6, -4.8]]}
  - {type: polygon, kind: boulder, reflectivity: 0.5, points: [[16.0, -5.4], [17.6, -6.6], [19.3, -6.1], [19.6, -4.7], [18.1, -3.9], [16.6, -4.2]]}
  - {type: polygon, kind: boulder, reflectivity: 0.4, points: [[38.5, -7.0], [40.2, -8.4], [42.4, -7.9], [42.8, -6.2], [41.0, -5.2], [39.2, -5.6]]}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 40}
