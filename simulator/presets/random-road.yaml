# random-road: domain randomization for the car platform.
# 40 random worlds of the road variant (docs/families.md#random-world), 60 frames each: every world
# draws its own primitives, route, sensor noise, scan rate and subsampling, odometry model and local-map
# length from its seed. The last 8 form the test split. Seeds derive from 91.
name: random-road
description: 'Domain randomization, road variant: 40 random worlds of 60 frames, objective labels only'
seed: 91
sequences:
- scene: random-world
  frames: 60
  split: train
  name: random-road-0
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-1
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-2
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-3
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-4
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-5
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-6
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-7
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-8
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-9
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-10
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-11
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-12
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-13
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-14
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-15
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-16
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-17
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-18
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-19
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-20
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-21
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-22
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-23
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-24
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-25
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-26
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-27
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-28
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-29
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-30
  params: {variant: road}
- scene: random-world
  frames: 60
  split: train
  name: random-road-31
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-32
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-33
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-34
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-35
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-36
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-37
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-38
  params: {variant: road}
- scene: random-world
  frames: 60
  split: test
  name: random-road-39
  params: {variant: road}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
