# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# A plain street, favorable: facades with gaps at the cross streets, a few parked cars and trees.
name: heldout-plain-street
static:
  - {type: polygon, kind: building, points: [[-60, 8], [-32, 8], [-32, 30], [-60, 30]]}
  - {type: polygon, kind: building, points: [[-22, 8.5], [6, 8.5], [6, 26], [-22, 26]]}
  - {type: polygon, kind: building, points: [[18, 8], [44, 8], [44, 34], [18, 34]]}
  - {type: polygon, kind: building, points: [[56, 9], [90, 9], [90, 28], [56, 28]]}
  - {type: polygon, kind: building, points: [[-50, -9], [-18, -9], [-18, -30], [-50, -30]]}
  - {type: polygon, kind: building, points: [[-6, -8.5], [20, -8.5], [20, -24], [-6, -24]]}
  - {type: polygon, kind: building, points: [[33, -9], [70, -9], [70, -36], [33, -36]]}
  - {type: polygon, kind: parked-car, points: [[2, -5.2], [6.5, -5.2], [6.5, -7.0], [2, -7.0]]}
  - {type: polygon, kind: parked-car, points: [[26, 5.2], [30.5, 5.2], [30.5, 7.0], [26, 7.0]]}
  - {type: circle, center: [12, 6.5], radius: 0.3, kind: tree}
  - {type: circle, center: [48, -6.5], radius: 0.35, kind: tree}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 40}
