# Held-out car scene, second set (benchmarks/heldout_car.py --scenes benchmarks/heldout_scenes_b): never
# used to train, tune or choose anything.
# A motorway between noise barriers, failure (Figure 1: parallel walls): straight barriers 14 m to the
# left and 16 m to the right, nothing else, at 24 m/s.
name: heldout-b-noise-barriers
static:
- {type: polyline, kind: wall, reflectivity: 0.35, points: [[-180, 14.0], [500, 14.0]]}
- {type: polyline, kind: wall, reflectivity: 0.35, points: [[-180, -16.0], [500, -16.0]]}
trajectory: {type: line, start: [0, 0, 0], speed: 24.0, frames: 40}
