# indoor-logs: the indoor preset as the classic robot logs record it. The same kinds and environments' layout
# as `indoor` (indoor families and six car families at 1 m/s, 6 environments each, environment 5 the test
# split), 40 frames each (2,880 frames), but one scan every 0.67 m: the SICK LMS-style scanner (180 degrees
# at 1 degree) is logged at 1.5 Hz, with the 6.7 ms sweep of a 75 Hz scanner, and the robot's odometry errs
# like the Intel log's (6.6 % of the distance, 0.086 rad a metre: 2.6 degrees median per 0.67 m step).
# Seeds derive from 78, apart from every other preset's. For real logs, label it as one:
# The corridor, office and warehouse-aisles sequences drive a route planned through the free space
# (route: planned, docs/families.md), which turns; the indoor-robot odometry errs 5 % of the angle turned.
#   slamfd generate indoor-logs --out indoor-logs.h5
#   slamfd label-as-log indoor-logs.h5 --out indoor-logs-aslog.h5
# docs/real-logs.md measures detectors trained on it against the real logs.
name: indoor-logs
description: Indoor robot training set at the scan spacing and odometry error of logged robot runs, labeled for
  label-as-log
seed: 78
sequences:
- scene: corridor
  frames: 40
  split: train
  name: corridor-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: corridor
  frames: 40
  split: train
  name: corridor-recessed-doors-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    route: planned
    door_depth: 0.05
- scene: office
  frames: 40
  split: train
  name: office-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: hall
  frames: 40
  split: train
  name: hall-pillars-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: true
- scene: hall
  frames: 40
  split: train
  name: hall-open-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: false
- scene: warehouse-aisles
  frames: 40
  split: train
  name: warehouse-aisles-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: parallel-walls
  frames: 40
  split: train
  name: parallel-walls-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: urban
  frames: 40
  split: train
  name: urban-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: roadside
  frames: 40
  split: train
  name: roadside-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: converging-roadsides
  frames: 40
  split: train
  name: converging-roadsides-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: repetitive-poles
  frames: 40
  split: train
  name: repetitive-poles-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: concentric-arcs
  frames: 40
  split: train
  name: concentric-arcs-0
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: corridor
  frames: 40
  split: train
  name: corridor-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: corridor
  frames: 40
  split: train
  name: corridor-recessed-doors-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    route: planned
    door_depth: 0.05
- scene: office
  frames: 40
  split: train
  name: office-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: hall
  frames: 40
  split: train
  name: hall-pillars-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: true
- scene: hall
  frames: 40
  split: train
  name: hall-open-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: false
- scene: warehouse-aisles
  frames: 40
  split: train
  name: warehouse-aisles-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: parallel-walls
  frames: 40
  split: train
  name: parallel-walls-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: urban
  frames: 40
  split: train
  name: urban-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: roadside
  frames: 40
  split: train
  name: roadside-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: converging-roadsides
  frames: 40
  split: train
  name: converging-roadsides-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: repetitive-poles
  frames: 40
  split: train
  name: repetitive-poles-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: concentric-arcs
  frames: 40
  split: train
  name: concentric-arcs-1
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: corridor
  frames: 40
  split: train
  name: corridor-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: corridor
  frames: 40
  split: train
  name: corridor-recessed-doors-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    route: planned
    door_depth: 0.05
- scene: office
  frames: 40
  split: train
  name: office-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: hall
  frames: 40
  split: train
  name: hall-pillars-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: true
- scene: hall
  frames: 40
  split: train
  name: hall-open-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: false
- scene: warehouse-aisles
  frames: 40
  split: train
  name: warehouse-aisles-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: parallel-walls
  frames: 40
  split: train
  name: parallel-walls-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: urban
  frames: 40
  split: train
  name: urban-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: roadside
  frames: 40
  split: train
  name: roadside-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: converging-roadsides
  frames: 40
  split: train
  name: converging-roadsides-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: repetitive-poles
  frames: 40
  split: train
  name: repetitive-poles-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: concentric-arcs
  frames: 40
  split: train
  name: concentric-arcs-2
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: corridor
  frames: 40
  split: train
  name: corridor-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: corridor
  frames: 40
  split: train
  name: corridor-recessed-doors-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    route: planned
    door_depth: 0.05
- scene: office
  frames: 40
  split: train
  name: office-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: hall
  frames: 40
  split: train
  name: hall-pillars-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: true
- scene: hall
  frames: 40
  split: train
  name: hall-open-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: false
- scene: warehouse-aisles
  frames: 40
  split: train
  name: warehouse-aisles-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: parallel-walls
  frames: 40
  split: train
  name: parallel-walls-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: urban
  frames: 40
  split: train
  name: urban-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: roadside
  frames: 40
  split: train
  name: roadside-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: converging-roadsides
  frames: 40
  split: train
  name: converging-roadsides-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: repetitive-poles
  frames: 40
  split: train
  name: repetitive-poles-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: concentric-arcs
  frames: 40
  split: train
  name: concentric-arcs-3
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: corridor
  frames: 40
  split: train
  name: corridor-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: corridor
  frames: 40
  split: train
  name: corridor-recessed-doors-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    route: planned
    door_depth: 0.05
- scene: office
  frames: 40
  split: train
  name: office-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: hall
  frames: 40
  split: train
  name: hall-pillars-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: true
- scene: hall
  frames: 40
  split: train
  name: hall-open-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: false
- scene: warehouse-aisles
  frames: 40
  split: train
  name: warehouse-aisles-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: parallel-walls
  frames: 40
  split: train
  name: parallel-walls-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: urban
  frames: 40
  split: train
  name: urban-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: roadside
  frames: 40
  split: train
  name: roadside-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: converging-roadsides
  frames: 40
  split: train
  name: converging-roadsides-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: repetitive-poles
  frames: 40
  split: train
  name: repetitive-poles-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: concentric-arcs
  frames: 40
  split: train
  name: concentric-arcs-4
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: corridor
  frames: 40
  split: test
  name: corridor-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: corridor
  frames: 40
  split: test
  name: corridor-recessed-doors-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    route: planned
    door_depth: 0.05
- scene: office
  frames: 40
  split: test
  name: office-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: hall
  frames: 40
  split: test
  name: hall-pillars-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: true
- scene: hall
  frames: 40
  split: test
  name: hall-open-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    pillars: false
- scene: warehouse-aisles
  frames: 40
  split: test
  name: warehouse-aisles-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params: {route: planned}
- scene: parallel-walls
  frames: 40
  split: test
  name: parallel-walls-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: urban
  frames: 40
  split: test
  name: urban-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: roadside
  frames: 40
  split: test
  name: roadside-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: converging-roadsides
  frames: 40
  split: test
  name: converging-roadsides-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: repetitive-poles
  frames: 40
  split: test
  name: repetitive-poles-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
- scene: concentric-arcs
  frames: 40
  split: test
  name: concentric-arcs-5
  sensor:
    profile: sick-lms
    rate: 1.5
    sweep: 0.0067
  platform:
    profile: indoor-robot
    odom_noise: 0.066
    odom_yaw_noise: 0.086
  params:
    speed: 1.0
