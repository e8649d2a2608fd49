# slamfd default label rule: a frame is -1 (SLAM failure) when ANY label signal exceeds its threshold.
# Calibrated on the Figure 1 scenario tests (tests/scenarios/); see slamfd/core/labelrule.py (LabelRule).
# Unchanged by dataset revision 4, whose speed-independent signals keep every Figure 1 reading (docs/labels.md).
crb_sigma_xy: 0.05        # m, worst translational Cramer-Rao sigma (3 sigma within the 15 cm tolerance)
crb_sigma_yaw_deg: 0.33   # deg, yaw Cramer-Rao sigma (3 sigma within the 1 deg tolerance)
ambiguity: 0.9            # exp(-E / 10): E = scan cells (0.3 m) by which the truth beats the best second mode
match_translation: 0.15   # m, small-gicp translation error (paper Table IV)
match_rotation_deg: 1.0   # deg, small-gicp rotation error (paper Table IV)
