# random-indoor: domain randomization for the indoor robot platform.
# 40 random worlds of the indoor variant (docs/families.md#random-world), 60 frames each: every world
# draws its own primitives, route, sensor noise, scan rate and subsampling, odometry model and local-map
# length from its seed. The last 8 form the test split. Seeds derive from 92.
name: random-indoor
description: 'Domain randomization, indoor variant: 40 random worlds of 60 frames, objective labels only'
seed: 92
sequences:
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-0
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-1
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-2
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-3
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-4
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-5
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-6
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-7
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-8
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-9
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-10
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-11
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-12
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-13
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-14
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-15
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-16
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-17
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-18
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-19
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-20
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-21
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-22
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-23
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-24
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-25
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-26
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-27
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-28
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-29
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-30
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: train
  name: random-indoor-31
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-32
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-33
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-34
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-35
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-36
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-37
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-38
  params: {variant: indoor}
- scene: random-world
  frames: 60
  split: test
  name: random-indoor-39
  params: {variant: indoor}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
