# Held-out car scene, second set (benchmarks/heldout_car.py --scenes benchmarks/heldout_scenes_b): never
# used to train, tune or choose anything.
# A T-junction, favorable: a facade on the left opened by a 12 m side street (with a kiosk in it),
# buildings with corners on the right, at 10 m/s.
name: heldout-b-t-junction
static:
- {type: polyline, kind: wall, reflectivity: 0.5, points: [[-80, 7.5], [12, 7.5], [12, 40]]}
- {type: polyline, kind: wall, reflectivity: 0.5, points: [[24, 40], [24, 7.5], [120, 7.5]]}
- {type: polygon, kind: building, points: [[-60, -8], [-20, -8], [-20, -26], [-60, -26]]}
- {type: polygon, kind: building, points: [[-14, -9.5], [18, -9.5], [18, -22], [-14, -22]]}
- {type: polygon, kind: building, points: [[26, -8], [70, -8], [70, -30], [26, -30]]}
- {type: polygon, kind: building, points: [[16.0, 20.0], [19.0, 20.0], [19.0, 23.0], [16.0, 23.0]]}
- {type: circle, kind: pole, center: [30.0, -6.0], radius: 0.15}
trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 40}
