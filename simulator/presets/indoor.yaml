# indoor: a training set for indoor robots, seen by the robot's own sensor.
# The indoor families (corridor with flush and with recessed doors, office, hall with and without pillars,
# warehouse aisles) and six car families driven at robot speed (1 m/s), in 6 environments each, 60 frames
# each (4,320 frames). Every sequence is seen by one SICK LMS-style scanner (sensor profile sick-lms, 180
# degrees at 1 degree, run at 5 Hz like the classic CARMEN logs) on the indoor-robot platform (motion prior
# 1.5 m/s, robot odometry noise). Environment 5 of each kind forms the test split. Seeds derive from 77, so
# no environment is one of the other presets'. docs/real-logs.md reports how detectors trained on it fare on
# real indoor logs.
# The corridor, office and warehouse-aisles sequences drive a route planned through the free space
# (route: planned, docs/families.md), which turns; the indoor-robot odometry errs 5 % of the angle turned.
name: indoor
description: 'Indoor robot training set: indoor families and six car families at 1 m/s, seen by one SICK LMS-style scanner'
seed: 77
sequences:
- scene: corridor
  frames: 60
  split: train
  name: corridor-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: corridor
  frames: 60
  split: train
  name: corridor-recessed-doors-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {door_depth: 0.05, route: planned}
- scene: office
  frames: 60
  split: train
  name: office-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: hall
  frames: 60
  split: train
  name: hall-pillars-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: true}
- scene: hall
  frames: 60
  split: train
  name: hall-open-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: false}
- scene: warehouse-aisles
  frames: 60
  split: train
  name: warehouse-aisles-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: parallel-walls
  frames: 60
  split: train
  name: parallel-walls-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: urban
  frames: 60
  split: train
  name: urban-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: roadside
  frames: 60
  split: train
  name: roadside-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: converging-roadsides
  frames: 60
  split: train
  name: converging-roadsides-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: repetitive-poles
  frames: 60
  split: train
  name: repetitive-poles-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: concentric-arcs
  frames: 60
  split: train
  name: concentric-arcs-0
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: corridor
  frames: 60
  split: train
  name: corridor-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: corridor
  frames: 60
  split: train
  name: corridor-recessed-doors-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {door_depth: 0.05, route: planned}
- scene: office
  frames: 60
  split: train
  name: office-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: hall
  frames: 60
  split: train
  name: hall-pillars-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: true}
- scene: hall
  frames: 60
  split: train
  name: hall-open-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: false}
- scene: warehouse-aisles
  frames: 60
  split: train
  name: warehouse-aisles-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: parallel-walls
  frames: 60
  split: train
  name: parallel-walls-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: urban
  frames: 60
  split: train
  name: urban-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: roadside
  frames: 60
  split: train
  name: roadside-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: converging-roadsides
  frames: 60
  split: train
  name: converging-roadsides-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: repetitive-poles
  frames: 60
  split: train
  name: repetitive-poles-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: concentric-arcs
  frames: 60
  split: train
  name: concentric-arcs-1
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: corridor
  frames: 60
  split: train
  name: corridor-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: corridor
  frames: 60
  split: train
  name: corridor-recessed-doors-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {door_depth: 0.05, route: planned}
- scene: office
  frames: 60
  split: train
  name: office-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: hall
  frames: 60
  split: train
  name: hall-pillars-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: true}
- scene: hall
  frames: 60
  split: train
  name: hall-open-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: false}
- scene: warehouse-aisles
  frames: 60
  split: train
  name: warehouse-aisles-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: parallel-walls
  frames: 60
  split: train
  name: parallel-walls-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: urban
  frames: 60
  split: train
  name: urban-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: roadside
  frames: 60
  split: train
  name: roadside-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: converging-roadsides
  frames: 60
  split: train
  name: converging-roadsides-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: repetitive-poles
  frames: 60
  split: train
  name: repetitive-poles-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: concentric-arcs
  frames: 60
  split: train
  name: concentric-arcs-2
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: corridor
  frames: 60
  split: train
  name: corridor-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: corridor
  frames: 60
  split: train
  name: corridor-recessed-doors-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {door_depth: 0.05, route: planned}
- scene: office
  frames: 60
  split: train
  name: office-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: hall
  frames: 60
  split: train
  name: hall-pillars-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: true}
- scene: hall
  frames: 60
  split: train
  name: hall-open-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: false}
- scene: warehouse-aisles
  frames: 60
  split: train
  name: warehouse-aisles-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: parallel-walls
  frames: 60
  split: train
  name: parallel-walls-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: urban
  frames: 60
  split: train
  name: urban-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: roadside
  frames: 60
  split: train
  name: roadside-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: converging-roadsides
  frames: 60
  split: train
  name: converging-roadsides-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: repetitive-poles
  frames: 60
  split: train
  name: repetitive-poles-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: concentric-arcs
  frames: 60
  split: train
  name: concentric-arcs-3
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: corridor
  frames: 60
  split: train
  name: corridor-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: corridor
  frames: 60
  split: train
  name: corridor-recessed-doors-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {door_depth: 0.05, route: planned}
- scene: office
  frames: 60
  split: train
  name: office-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: hall
  frames: 60
  split: train
  name: hall-pillars-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: true}
- scene: hall
  frames: 60
  split: train
  name: hall-open-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: false}
- scene: warehouse-aisles
  frames: 60
  split: train
  name: warehouse-aisles-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: parallel-walls
  frames: 60
  split: train
  name: parallel-walls-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: urban
  frames: 60
  split: train
  name: urban-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: roadside
  frames: 60
  split: train
  name: roadside-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: converging-roadsides
  frames: 60
  split: train
  name: converging-roadsides-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: repetitive-poles
  frames: 60
  split: train
  name: repetitive-poles-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: concentric-arcs
  frames: 60
  split: train
  name: concentric-arcs-4
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: corridor
  frames: 60
  split: test
  name: corridor-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: corridor
  frames: 60
  split: test
  name: corridor-recessed-doors-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {door_depth: 0.05, route: planned}
- scene: office
  frames: 60
  split: test
  name: office-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: hall
  frames: 60
  split: test
  name: hall-pillars-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: true}
- scene: hall
  frames: 60
  split: test
  name: hall-open-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {pillars: false}
- scene: warehouse-aisles
  frames: 60
  split: test
  name: warehouse-aisles-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {route: planned}
- scene: parallel-walls
  frames: 60
  split: test
  name: parallel-walls-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: urban
  frames: 60
  split: test
  name: urban-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: roadside
  frames: 60
  split: test
  name: roadside-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: converging-roadsides
  frames: 60
  split: test
  name: converging-roadsides-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: repetitive-poles
  frames: 60
  split: test
  name: repetitive-poles-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
- scene: concentric-arcs
  frames: 60
  split: test
  name: concentric-arcs-5
  sensor: {profile: sick-lms, rate: 5}
  platform: indoor-robot
  params: {speed: 1.0}
