# Held-out car scene, second set (benchmarks/heldout_car.py --scenes benchmarks/heldout_scenes_b): never
# used to train, tune or choose anything.
# A street with parked cars, favorable: facades with setbacks of 8.5-10.5 m and cross-street gaps on
# both sides, cars parked along both curbs, at 9 m/s.
name: heldout-b-parked-street
static:
- {type: polygon, kind: building, points: [[-70, 9.0], [-45, 9.0], [-45, 23.0], [-70, 23.0]]}
- {type: polygon, kind: building, points: [[-38, 10.5], [-10, 10.5], [-10, 24.5], [-38, 24.5]]}
- {type: polygon, kind: building, points: [[-2, 8.5], [30, 8.5], [30, 22.5], [-2, 22.5]]}
- {type: polygon, kind: building, points: [[38, 9.5], [70, 9.5], [70, 23.5], [38, 23.5]]}
- {type: polygon, kind: building, points: [[78, 8.8], [110, 8.8], [110, 22.8], [78, 22.8]]}
- {type: polygon, kind: building, points: [[-65, -9.5], [-30, -9.5], [-30, -25.5], [-65, -25.5]]}
- {type: polygon, kind: building, points: [[-24, -8.5], [4, -8.5], [4, -24.5], [-24, -24.5]]}
- {type: polygon, kind: building, points: [[12, -10.0], [50, -10.0], [50, -26.0], [12, -26.0]]}
- {type: polygon, kind: building, points: [[57, -9.0], [95, -9.0], [95, -25.0], [57, -25.0]]}
- {type: polygon, kind: parked-car, points: [[-52, -5.2], [-47.6, -5.2], [-47.6, -7.0], [-52, -7.0]]}
- {type: polygon, kind: parked-car, points: [[-46.5, 5.0], [-42.1, 5.0], [-42.1, 6.8], [-46.5, 6.8]]}
- {type: polygon, kind: parked-car, points: [[-30, -5.2], [-25.6, -5.2], [-25.6, -7.0], [-30, -7.0]]}
- {type: polygon, kind: parked-car, points: [[-12, 5.0], [-7.6, 5.0], [-7.6, 6.8], [-12, 6.8]]}
- {type: polygon, kind: parked-car, points: [[-6.5, -5.2], [-2.0999999999999996, -5.2], [-2.0999999999999996, -7.0], [-6.5, -7.0]]}
- {type: polygon, kind: parked-car, points: [[8, 5.0], [12.4, 5.0], [12.4, 6.8], [8, 6.8]]}
- {type: polygon, kind: parked-car, points: [[25, -5.2], [29.4, -5.2], [29.4, -7.0], [25, -7.0]]}
- {type: polygon, kind: parked-car, points: [[41, 5.0], [45.4, 5.0], [45.4, 6.8], [41, 6.8]]}
- {type: polygon, kind: parked-car, points: [[60, -5.2], [64.4, -5.2], [64.4, -7.0], [60, -7.0]]}
- {type: polygon, kind: parked-car, points: [[66, 5.0], [70.4, 5.0], [70.4, 6.8], [66, 6.8]]}
- {type: polygon, kind: parked-car, points: [[88, -5.2], [92.4, -5.2], [92.4, -7.0], [88, -7.0]]}
trajectory: {type: line, start: [0, 0, 0], speed: 9.0, frames: 40}
