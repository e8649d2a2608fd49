# fd: the Failure Detection dataset of the paper's Table I (18,971 frames), simulated.
# Clear sub-sequences WITHOUT mobile objects, in 100 environments: 10 kinds of environment (six expected
# to be SLAM failures, four favorable, as in Figure 1) x 10 environments each, every one a family
# instance with its own seed (derived from the dataset seed and its position). Environments 4 and 9 of
# each kind form the test split (one fifth: 3,285 frames), the other eight the training split (four
# fifths: 15,686 frames), so no environment is in both. Frame budgets follow Table I: training 8,337
# frames in failure-type and 7,349 in favorable-type environments, test 1,708 and 1,577. The labels
# themselves are objective, from the label signals and the label rule.
name: fd
description: 'Failure Detection dataset (Table I): clear sub-sequences without mobile objects'
sequences:
- scene: roadside
  frames: 174
  split: train
  name: roadside-0
  params: {boulder: false}
- {scene: parallel-walls, frames: 174, split: train, name: parallel-walls-0}
- {scene: tunnel, frames: 174, split: train, name: tunnel-0}
- {scene: concentric-arcs, frames: 174, split: train, name: concentric-arcs-0}
- scene: repetitive-poles
  frames: 174
  split: train
  name: poles-close-0
  params: {spacing: 2.0}
- {scene: vegetation, frames: 174, split: train, name: vegetation-0}
- scene: roadside
  frames: 230
  split: train
  name: roadside-boulder-0
  params: {boulder: true}
- {scene: converging-roadsides, frames: 230, split: train, name: converging-roadsides-0}
- scene: repetitive-poles
  frames: 230
  split: train
  name: poles-wide-0
  params: {spacing: 12.0}
- {scene: urban, frames: 230, split: train, name: urban-0}
- scene: roadside
  frames: 174
  split: train
  name: roadside-1
  params: {boulder: false}
- {scene: parallel-walls, frames: 174, split: train, name: parallel-walls-1}
- {scene: tunnel, frames: 174, split: train, name: tunnel-1}
- {scene: concentric-arcs, frames: 174, split: train, name: concentric-arcs-1}
- scene: repetitive-poles
  frames: 174
  split: train
  name: poles-close-1
  params: {spacing: 2.0}
- {scene: vegetation, frames: 174, split: train, name: vegetation-1}
- scene: roadside
  frames: 230
  split: train
  name: roadside-boulder-1
  params: {boulder: true}
- {scene: converging-roadsides, frames: 230, split: train, name: converging-roadsides-1}
- scene: repetitive-poles
  frames: 230
  split: train
  name: poles-wide-1
  params: {spacing: 12.0}
- {scene: urban, frames: 230, split: train, name: urban-1}
- scene: roadside
  frames: 174
  split: train
  name: roadside-2
  params: {boulder: false}
- {scene: parallel-walls, frames: 174, split: train, name: parallel-walls-2}
- {scene: tunnel, frames: 174, split: train, name: tunnel-2}
- {scene: concentric-arcs, frames: 174, split: train, name: concentric-arcs-2}
- scene: repetitive-poles
  frames: 174
  split: train
  name: poles-close-2
  params: {spacing: 2.0}
- {scene: vegetation, frames: 174, split: train, name: vegetation-2}
- scene: roadside
  frames: 230
  split: train
  name: roadside-boulder-2
  params: {boulder: true}
- {scene: converging-roadsides, frames: 230, split: train, name: converging-roadsides-2}
- scene: repetitive-poles
  frames: 230
  split: train
  name: poles-wide-2
  params: {spacing: 12.0}
- {scene: urban, frames: 230, split: train, name: urban-2}
- scene: roadside
  frames: 174
  split: train
  name: roadside-3
  params: {boulder: false}
- {scene: parallel-walls, frames: 174, split: train, name: parallel-walls-3}
- {scene: tunnel, frames: 174, split: train, name: tunnel-3}
- {scene: concentric-arcs, frames: 174, split: train, name: concentric-arcs-3}
- scene: repetitive-poles
  frames: 174
  split: train
  name: poles-close-3
  params: {spacing: 2.0}
- {scene: vegetation, frames: 174, split: train, name: vegetation-3}
- scene: roadside
  frames: 230
  split: train
  name: roadside-boulder-3
  params: {boulder: true}
- {scene: converging-roadsides, frames: 230, split: train, name: converging-roadsides-3}
- scene: repetitive-poles
  frames: 230
  split: train
  name: poles-wide-3
  params: {spacing: 12.0}
- {scene: urban, frames: 230, split: train, name: urban-3}
- scene: roadside
  frames: 143
  split: test
  name: roadside-4
  params: {boulder: false}
- {scene: parallel-walls, frames: 143, split: test, name: parallel-walls-4}
- {scene: tunnel, frames: 143, split: test, name: tunnel-4}
- {scene: concentric-arcs, frames: 143, split: test, name: concentric-arcs-4}
- scene: repetitive-poles
  frames: 142
  split: test
  name: poles-close-4
  params: {spacing: 2.0}
- {scene: vegetation, frames: 142, split: test, name: vegetation-4}
- scene: roadside
  frames: 198
  split: test
  name: roadside-boulder-4
  params: {boulder: true}
- {scene: converging-roadsides, frames: 197, split: test, name: converging-roadsides-4}
- scene: repetitive-poles
  frames: 197
  split: test
  name: poles-wide-4
  params: {spacing: 12.0}
- {scene: urban, frames: 197, split: test, name: urban-4}
- scene: roadside
  frames: 174
  split: train
  name: roadside-5
  params: {boulder: false}
- {scene: parallel-walls, frames: 174, split: train, name: parallel-walls-5}
- {scene: tunnel, frames: 174, split: train, name: tunnel-5}
- {scene: concentric-arcs, frames: 174, split: train, name: concentric-arcs-5}
- scene: repetitive-poles
  frames: 174
  split: train
  name: poles-close-5
  params: {spacing: 2.0}
- {scene: vegetation, frames: 174, split: train, name: vegetation-5}
- scene: roadside
  frames: 230
  split: train
  name: roadside-boulder-5
  params: {boulder: true}
- {scene: converging-roadsides, frames: 230, split: train, name: converging-roadsides-5}
- scene: repetitive-poles
  frames: 230
  split: train
  name: poles-wide-5
  params: {spacing: 12.0}
- {scene: urban, frames: 230, split: train, name: urban-5}
- scene: roadside
  frames: 174
  split: train
  name: roadside-6
  params: {boulder: false}
- {scene: parallel-walls, frames: 174, split: train, name: parallel-walls-6}
- {scene: tunnel, frames: 174, split: train, name: tunnel-6}
- {scene: concentric-arcs, frames: 173, split: train, name: concentric-arcs-6}
- scene: repetitive-poles
  frames: 173
  split: train
  name: poles-close-6
  params: {spacing: 2.0}
- {scene: vegetation, frames: 173, split: train, name: vegetation-6}
- scene: roadside
  frames: 230
  split: train
  name: roadside-boulder-6
  params: {boulder: true}
- {scene: converging-roadsides, frames: 229, split: train, name: converging-roadsides-6}
- scene: repetitive-poles
  frames: 229
  split: train
  name: poles-wide-6
  params: {spacing: 12.0}
- {scene: urban, frames: 229, split: train, name: urban-6}
- scene: roadside
  frames: 173
  split: train
  name: roadside-7
  params: {boulder: false}
- {scene: parallel-walls, frames: 173, split: train, name: parallel-walls-7}
- {scene: tunnel, frames: 173, split: train, name: tunnel-7}
- {scene: concentric-arcs, frames: 173, split: train, name: concentric-arcs-7}
- scene: repetitive-poles
  frames: 173
  split: train
  name: poles-close-7
  params: {spacing: 2.0}
- {scene: vegetation, frames: 173, split: train, name: vegetation-7}
- scene: roadside
  frames: 229
  split: train
  name: roadside-boulder-7
  params: {boulder: true}
- {scene: converging-roadsides, frames: 229, split: train, name: converging-roadsides-7}
- scene: repetitive-poles
  frames: 229
  split: train
  name: poles-wide-7
  params: {spacing: 12.0}
- {scene: urban, frames: 229, split: train, name: urban-7}
- scene: roadside
  frames: 173
  split: train
  name: roadside-8
  params: {boulder: false}
- {scene: parallel-walls, frames: 173, split: train, name: parallel-walls-8}
- {scene: tunnel, frames: 173, split: train, name: tunnel-8}
- {scene: concentric-arcs, frames: 173, split: train, name: concentric-arcs-8}
- scene: repetitive-poles
  frames: 173
  split: train
  name: poles-close-8
  params: {spacing: 2.0}
- {scene: vegetation, frames: 173, split: train, name: vegetation-8}
- scene: roadside
  frames: 229
  split: train
  name: roadside-boulder-8
  params: {boulder: true}
- {scene: converging-roadsides, frames: 229, split: train, name: converging-roadsides-8}
- scene: repetitive-poles
  frames: 229
  split: train
  name: poles-wide-8
  params: {spacing: 12.0}
- {scene: urban, frames: 229, split: train, name: urban-8}
- scene: roadside
  frames: 142
  split: test
  name: roadside-9
  params: {boulder: false}
- {scene: parallel-walls, frames: 142, split: test, name: parallel-walls-9}
- {scene: tunnel, frames: 142, split: test, name: tunnel-9}
- {scene: concentric-arcs, frames: 142, split: test, name: concentric-arcs-9}
- scene: repetitive-poles
  frames: 142
  split: test
  name: poles-close-9
  params: {spacing: 2.0}
- {scene: vegetation, frames: 142, split: test, name: vegetation-9}
- scene: roadside
  frames: 197
  split: test
  name: roadside-boulder-9
  params: {boulder: true}
- {scene: converging-roadsides, frames: 197, split: test, name: converging-roadsides-9}
- scene: repetitive-poles
  frames: 197
  split: test
  name: poles-wide-9
  params: {spacing: 12.0}
- {scene: urban, frames: 197, split: test, name: urban-9}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
