# Held-out car scene, second set (benchmarks/heldout_car.py --scenes benchmarks/heldout_scenes_b): never
# used to train, tune or choose anything.
# An industrial yard, favorable: two halls and shipping containers at several orientations on both sides,
# at 6 m/s.
name: heldout-b-industrial-yard
static:
- {type: polygon, kind: building, points: [[-50, 14], [10, 14], [10, 40], [-50, 40]]}
- {type: polygon, kind: building, points: [[30, -12], [80, -12], [80, -45], [30, -45]]}
- {type: polygon, kind: building, points: [[-26.1, -10.22], [-13.9, -10.22], [-13.9, -7.78], [-26.1, -7.78]]}
- {type: polygon, kind: building, points: [[-11.31, -14.24], [0.15, -10.06], [-0.69, -7.76], [-12.15, -11.94]]}
- {type: polygon, kind: building, points: [[6.93, 2.87], [11.35, 14.24], [9.07, 15.13], [4.65, 3.76]]}
- {type: polygon, kind: building, points: [[15.9, 8.78], [28.1, 8.78], [28.1, 11.22], [15.9, 11.22]]}
- {type: polygon, kind: building, points: [[15.9, 11.58], [28.1, 11.58], [28.1, 14.03], [15.9, 14.03]]}
- {type: polygon, kind: building, points: [[34.27, 10.43], [44.34, 3.54], [45.73, 5.57], [35.66, 12.46]]}
- {type: polygon, kind: building, points: [[49.15, 8.88], [61.21, 10.7], [60.85, 13.12], [48.79, 11.3]]}
- {type: polygon, kind: building, points: [[71.22, 1.4], [71.23, 13.6], [68.78, 13.6], [68.77, 1.4]]}
trajectory: {type: line, start: [0, 0, 0], speed: 6.0, frames: 40}
