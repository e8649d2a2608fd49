# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1e, favorable: lamp posts every 15 m on both sides, far wider than the motion prior's window.
name: heldout-wide-poles
static:
  - {type: circle, center: [-52, 5.5], radius: 0.2}
  - {type: circle, center: [-37, 5.5], radius: 0.2}
  - {type: circle, center: [-22, 5.5], radius: 0.2}
  - {type: circle, center: [-7, 5.5], radius: 0.2}
  - {type: circle, center: [8, 5.5], radius: 0.2}
  - {type: circle, center: [23, 5.5], radius: 0.2}
  - {type: circle, center: [38, 5.5], radius: 0.2}
  - {type: circle, center: [53, 5.5], radius: 0.2}
  - {type: circle, center: [68, 5.5], radius: 0.2}
  - {type: circle, center: [83, 5.5], radius: 0.2}
  - {type: circle, center: [-45, -6.0], radius: 0.2}
  - {type: circle, center: [-30, -6.0], radius: 0.2}
  - {type: circle, center: [-15, -6.0], radius: 0.2}
  - {type: circle, center: [0, -6.0], radius: 0.2}
  - {type: circle, center: [15, -6.0], radius: 0.2}
  - {type: circle, center: [30, -6.0], radius: 0.2}
  - {type: circle, center: [45, -6.0], radius: 0.2}
  - {type: circle, center: [60, -6.0], radius: 0.2}
  - {type: circle, center: [75, -6.0], radius: 0.2}
  - {type: circle, center: [90, -6.0], radius: 0.2}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 40}
