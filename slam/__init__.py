"""SLAM with and without the failure detector (the paper's experiment 3, Table IV, Figure 3)."""
