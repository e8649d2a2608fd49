# kitti01: KITTI odometry sequence 01-like: highway with exits and traffic.
# 1101 frames in one sequence, as in Table I.
name: kitti01
description: 'KITTI odometry sequence 01-like: highway with exits and traffic'
sequences:
- {scene: kitti01-like, frames: 1101, split: test, name: kitti01}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
