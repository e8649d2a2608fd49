# Held-out car scene (benchmarks/heldout_car.py): never used to train, tune or choose anything.
# Figure 1d on a highway, failure: guardrails along both carriageways (nothing else static), a truck
# ahead in the vehicle's lane and dense traffic in the lanes beside and oncoming, at 22 m/s.
name: heldout-traffic-guardrails
static:
  - {type: polyline, points: [[-300, 6.0], [500, 6.0]], kind: guardrail, reflectivity: 0.5}
  - {type: polyline, points: [[-300, -6.3], [500, -6.3]], kind: guardrail, reflectivity: 0.5}
  - {type: polyline, points: [[-300, -16.5], [500, -16.5]], kind: guardrail, reflectivity: 0.5}
mobile:
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-79.1, -3.5, 0.0], velocity: [20.6, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-54.8, -3.5, 0.0], velocity: [20.9, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-33.8, -3.5, 0.0], velocity: [21.4, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-19.6, -3.5, 0.0], velocity: [21.4, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [5.7, -3.5, 0.0], velocity: [20.2, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [24.2, -3.5, 0.0], velocity: [20.3, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [42.5, -3.5, 0.0], velocity: [21.4, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [57.9, -3.5, 0.0], velocity: [21.5, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [71.3, -3.5, 0.0], velocity: [20.6, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [86.4, -3.5, 0.0], velocity: [20.6, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [102.4, -3.5, 0.0], velocity: [21.8, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [118.5, -3.5, 0.0], velocity: [22.0, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [132.4, -3.5, 0.0], velocity: [20.6, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [155.3, -3.5, 0.0], velocity: [21.8, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-78.5, 3.5, 0.0], velocity: [22.1, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-63.1, 3.5, 0.0], velocity: [23.1, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-42.8, 3.5, 0.0], velocity: [23.5, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-21.6, 3.5, 0.0], velocity: [22.5, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-2.8, 3.5, 0.0], velocity: [22.2, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [21.4, 3.5, 0.0], velocity: [22.3, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [40.1, 3.5, 0.0], velocity: [22.9, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [56.3, 3.5, 0.0], velocity: [23.2, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [72.6, 3.5, 0.0], velocity: [23.3, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [89.7, 3.5, 0.0], velocity: [23.8, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [109.8, 3.5, 0.0], velocity: [23.4, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [127.4, 3.5, 0.0], velocity: [23.8, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [142.7, 3.5, 0.0], velocity: [22.0, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [159.8, 3.5, 0.0], velocity: [23.1, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-72.6, -9.5, 3.14159], velocity: [-22.4, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-49.1, -9.5, 3.14159], velocity: [-21.7, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-31.8, -9.5, 3.14159], velocity: [-21.9, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-8.7, -9.5, 3.14159], velocity: [-22.0, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [9.1, -9.5, 3.14159], velocity: [-21.2, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [26.3, -9.5, 3.14159], velocity: [-22.2, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [49.7, -9.5, 3.14159], velocity: [-21.8, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [74.2, -9.5, 3.14159], velocity: [-21.7, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [97.3, -9.5, 3.14159], velocity: [-21.9, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [115.6, -9.5, 3.14159], velocity: [-22.8, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [129.0, -9.5, 3.14159], velocity: [-22.1, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [153.4, -9.5, 3.14159], velocity: [-21.6, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [-79.3, -13.0, 3.14159], velocity: [-20.9, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-55.5, -13.0, 3.14159], velocity: [-20.9, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-39.3, -13.0, 3.14159], velocity: [-19.6, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-24.2, -13.0, 3.14159], velocity: [-21.0, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [-8.4, -13.0, 3.14159], velocity: [-19.5, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [7.8, -13.0, 3.14159], velocity: [-19.8, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [25.3, -13.0, 3.14159], velocity: [-20.1, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [40.8, -13.0, 3.14159], velocity: [-19.2, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [61.7, -13.0, 3.14159], velocity: [-20.5, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [79.5, -13.0, 3.14159], velocity: [-21.0, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [92.7, -13.0, 3.14159], velocity: [-20.0, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [109.0, -13.0, 3.14159], velocity: [-20.8, 0.0]}
  - {type: box, kind: car, size: [4.7, 1.9], pose: [133.9, -13.0, 3.14159], velocity: [-19.2, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [152.4, -13.0, 3.14159], velocity: [-19.8, 0.0]}
  - {type: box, kind: truck, size: [13.0, 2.5], pose: [22.0, 0.0, 0.0], velocity: [22.0, 0.0]}
trajectory: {type: line, start: [0, 0, 0], speed: 22.0, frames: 40}
