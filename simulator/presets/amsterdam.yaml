# amsterdam: Amsterdam circuit (Table I): mainly highway with traffic; mobile objects kept.
# 15911 frames in one sequence, as in Table I.
name: amsterdam
description: 'Amsterdam circuit (Table I): mainly highway with traffic; mobile objects kept'
sequences:
- {scene: amsterdam-like, frames: 15911, split: test, name: amsterdam}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
