# Held-out car scene, second set (benchmarks/heldout_car.py --scenes benchmarks/heldout_scenes_b): never
# used to train, tune or choose anything.
# Traffic on an open road, failure (Figure 1d: mobile objects): cars and trucks ahead, behind and on
# three other lanes, some oncoming, and nothing static, at 12 m/s.
name: heldout-b-open-road-traffic
mobile:
- {type: box, kind: car, size: [4.6, 1.9], pose: [-44.1, -3.5, 0.0], velocity: [13.44, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-32.6, -3.5, 0.0], velocity: [13.6, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-23.6, -3.5, 0.0], velocity: [13.48, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-9.4, -3.5, 0.0], velocity: [12.65, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [16.3, -3.5, 0.0], velocity: [13.09, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [36.2, -3.5, 0.0], velocity: [13.2, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [56.1, -3.5, 0.0], velocity: [12.46, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [71.8, -3.5, 0.0], velocity: [12.26, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [86.5, -3.5, 0.0], velocity: [13.67, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [102.4, -3.5, 0.0], velocity: [12.99, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [114.1, -3.5, 0.0], velocity: [12.51, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [130.7, -3.5, 0.0], velocity: [12.79, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [139.8, -3.5, 0.0], velocity: [12.45, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [151.7, -3.5, 0.0], velocity: [13.02, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [170.0, -3.5, 0.0], velocity: [13.39, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-50.0, 3.5, 0.0], velocity: [12.51, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-31.4, 3.5, 0.0], velocity: [12.66, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-21.8, 3.5, 0.0], velocity: [12.22, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-11.1, 3.5, 0.0], velocity: [12.31, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [8.7, 3.5, 0.0], velocity: [12.67, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [24.7, 3.5, 0.0], velocity: [11.94, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [38.5, 3.5, 0.0], velocity: [12.34, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [48.6, 3.5, 0.0], velocity: [12.04, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [65.0, 3.5, 0.0], velocity: [13.1, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [81.3, 3.5, 0.0], velocity: [13.05, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [100.7, 3.5, 0.0], velocity: [12.61, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [111.3, 3.5, 0.0], velocity: [13.18, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [126.3, 3.5, 0.0], velocity: [13.11, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [142.4, 3.5, 0.0], velocity: [12.3, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [155.9, 3.5, 0.0], velocity: [11.76, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [174.5, 3.5, 0.0], velocity: [12.58, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-47.5, 7.0, 3.14159], velocity: [-13.76, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [-34.4, 7.0, 3.14159], velocity: [-13.6, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-14.7, 7.0, 3.14159], velocity: [-13.11, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [0.0, 7.0, 3.14159], velocity: [-13.25, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [15.5, 7.0, 3.14159], velocity: [-13.23, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [30.2, 7.0, 3.14159], velocity: [-12.35, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [40.9, 7.0, 3.14159], velocity: [-13.79, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [58.2, 7.0, 3.14159], velocity: [-13.58, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [71.8, 7.0, 3.14159], velocity: [-13.78, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [87.7, 7.0, 3.14159], velocity: [-12.98, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [104.7, 7.0, 3.14159], velocity: [-13.48, 0.0]}
- {type: box, kind: truck, size: [12.0, 2.5], pose: [117.7, 7.0, 3.14159], velocity: [-13.25, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [137.1, 7.0, 3.14159], velocity: [-13.26, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [149.1, 7.0, 3.14159], velocity: [-13.09, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [168.9, 7.0, 3.14159], velocity: [-12.97, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [14.0, 0.0, 0.0], velocity: [12.0, 0.0]}
- {type: box, kind: car, size: [4.6, 1.9], pose: [-12.0, 0.0, 0.0], velocity: [12.0, 0.0]}
trajectory: {type: line, start: [0, 0, 0], speed: 12.0, frames: 40}
