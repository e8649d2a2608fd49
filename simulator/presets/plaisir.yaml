# plaisir: Plaisir circuit (Table I): car park, roundabouts, dusty roads, rural roads with one roadside; mobile objects kept.
# 20501 frames in one sequence, as in Table I.
name: plaisir
description: 'Plaisir circuit (Table I): car park, roundabouts, dusty roads, rural roads with one roadside; mobile objects kept'
sequences:
- {scene: plaisir-like, frames: 20501, split: test, name: plaisir}
label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}
