# mixed: the recommended training mix for slamfd's default model.
# Every Figure 1 family (the ten kinds of environment of the fd preset, plus open and guard-railed traffic
# from the mobile-objects family) in 8 environments each, and 4 environments of each circuit
# (plaisir-like, amsterdam-like, kitti01-like: mixed sections with traffic, roundabouts, dust). Every
# environment is its own family instance with its own seed, derived from this spec's seed (2026), so none
# of them is an environment of the fd, plaisir, amsterdam or kitti01 presets (which derive theirs from 0).
# Environments 3 and 7 of each kind and environment 3 of each circuit form the test split.
# 24800 frames: 18600 train, 6200 test.
name: mixed
description: 'Recommended training mix: every Figure 1 family with traffic, and circuit sections; split by environment'
seed: 2026
sequences:
- scene: roadside
  frames: 150
  split: train
  name: roadside-0
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: train
  name: roadside-boulder-0
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: train, name: converging-roadsides-0}
- {scene: parallel-walls, frames: 150, split: train, name: parallel-walls-0}
- {scene: tunnel, frames: 150, split: train, name: tunnel-0}
- {scene: concentric-arcs, frames: 150, split: train, name: concentric-arcs-0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-close-0
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-wide-0
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: train, name: vegetation-0}
- {scene: urban, frames: 150, split: train, name: urban-0}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-open-0
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-guardrails-0
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: train
  name: roadside-1
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: train
  name: roadside-boulder-1
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: train, name: converging-roadsides-1}
- {scene: parallel-walls, frames: 150, split: train, name: parallel-walls-1}
- {scene: tunnel, frames: 150, split: train, name: tunnel-1}
- {scene: concentric-arcs, frames: 150, split: train, name: concentric-arcs-1}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-close-1
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-wide-1
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: train, name: vegetation-1}
- {scene: urban, frames: 150, split: train, name: urban-1}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-open-1
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-guardrails-1
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: train
  name: roadside-2
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: train
  name: roadside-boulder-2
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: train, name: converging-roadsides-2}
- {scene: parallel-walls, frames: 150, split: train, name: parallel-walls-2}
- {scene: tunnel, frames: 150, split: train, name: tunnel-2}
- {scene: concentric-arcs, frames: 150, split: train, name: concentric-arcs-2}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-close-2
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-wide-2
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: train, name: vegetation-2}
- {scene: urban, frames: 150, split: train, name: urban-2}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-open-2
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-guardrails-2
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: test
  name: roadside-3
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: test
  name: roadside-boulder-3
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: test, name: converging-roadsides-3}
- {scene: parallel-walls, frames: 150, split: test, name: parallel-walls-3}
- {scene: tunnel, frames: 150, split: test, name: tunnel-3}
- {scene: concentric-arcs, frames: 150, split: test, name: concentric-arcs-3}
- scene: repetitive-poles
  frames: 150
  split: test
  name: poles-close-3
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: test
  name: poles-wide-3
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: test, name: vegetation-3}
- {scene: urban, frames: 150, split: test, name: urban-3}
- scene: mobile-objects
  frames: 150
  split: test
  name: traffic-open-3
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: test
  name: traffic-guardrails-3
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: train
  name: roadside-4
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: train
  name: roadside-boulder-4
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: train, name: converging-roadsides-4}
- {scene: parallel-walls, frames: 150, split: train, name: parallel-walls-4}
- {scene: tunnel, frames: 150, split: train, name: tunnel-4}
- {scene: concentric-arcs, frames: 150, split: train, name: concentric-arcs-4}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-close-4
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-wide-4
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: train, name: vegetation-4}
- {scene: urban, frames: 150, split: train, name: urban-4}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-open-4
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-guardrails-4
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: train
  name: roadside-5
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: train
  name: roadside-boulder-5
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: train, name: converging-roadsides-5}
- {scene: parallel-walls, frames: 150, split: train, name: parallel-walls-5}
- {scene: tunnel, frames: 150, split: train, name: tunnel-5}
- {scene: concentric-arcs, frames: 150, split: train, name: concentric-arcs-5}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-close-5
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-wide-5
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: train, name: vegetation-5}
- {scene: urban, frames: 150, split: train, name: urban-5}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-open-5
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-guardrails-5
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: train
  name: roadside-6
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: train
  name: roadside-boulder-6
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: train, name: converging-roadsides-6}
- {scene: parallel-walls, frames: 150, split: train, name: parallel-walls-6}
- {scene: tunnel, frames: 150, split: train, name: tunnel-6}
- {scene: concentric-arcs, frames: 150, split: train, name: concentric-arcs-6}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-close-6
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: train
  name: poles-wide-6
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: train, name: vegetation-6}
- {scene: urban, frames: 150, split: train, name: urban-6}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-open-6
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: train
  name: traffic-guardrails-6
  params: {static_in_range: true}
- scene: roadside
  frames: 150
  split: test
  name: roadside-7
  params: {boulder: false}
- scene: roadside
  frames: 150
  split: test
  name: roadside-boulder-7
  params: {boulder: true}
- {scene: converging-roadsides, frames: 150, split: test, name: converging-roadsides-7}
- {scene: parallel-walls, frames: 150, split: test, name: parallel-walls-7}
- {scene: tunnel, frames: 150, split: test, name: tunnel-7}
- {scene: concentric-arcs, frames: 150, split: test, name: concentric-arcs-7}
- scene: repetitive-poles
  frames: 150
  split: test
  name: poles-close-7
  params: {spacing: 2.0}
- scene: repetitive-poles
  frames: 150
  split: test
  name: poles-wide-7
  params: {spacing: 12.0}
- {scene: vegetation, frames: 150, split: test, name: vegetation-7}
- {scene: urban, frames: 150, split: test, name: urban-7}
- scene: mobile-objects
  frames: 150
  split: test
  name: traffic-open-7
  params: {static_in_range: false}
- scene: mobile-objects
  frames: 150
  split: test
  name: traffic-guardrails-7
  params: {static_in_range: true}
- {scene: plaisir-like, frames: 1000, split: train, name: plaisir-circuit-0}
- {scene: amsterdam-like, frames: 1000, split: train, name: amsterdam-circuit-0}
- {scene: kitti01-like, frames: 600, split: train, name: kitti01-circuit-0}
- {scene: plaisir-like, frames: 1000, split: train, name: plaisir-circuit-1}
- {scene: amsterdam-like, frames: 1000, split: train, name: amsterdam-circuit-1}
- {scene: kitti01-like, frames: 600, split: train, name: kitti01-circuit-1}
- {scene: plaisir-like, frames: 1000, split: train, name: plaisir-circuit-2}
- {scene: amsterdam-like, frames: 1000, split: train, name: amsterdam-circuit-2}
- {scene: kitti01-like, frames: 600, split: train, name: kitti01-circuit-2}
- {scene: plaisir-like, frames: 1000, split: test, name: plaisir-circuit-3}
- {scene: amsterdam-like, frames: 1000, split: test, name: amsterdam-circuit-3}
- {scene: kitti01-like, frames: 600, split: test, name: kitti01-circuit-3}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
