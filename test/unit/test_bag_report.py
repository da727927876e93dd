"""bag_report's geometry, on a hand-made trial (no bag)."""

import numpy as np

from formation_control.bag_report import trial_cylinders


def test_cylinders_are_placed_with_the_robots_pose_of_the_same_stamp():
    trial = {
        "followers": {10: {0: (1.0, 2.0), 1: (5.0, 5.0)}, 20: {0: (3.0, 2.0)}},
        "yaw": {10: {0: np.pi / 2, 1: 0.0}, 20: {0: np.pi}},
        # (stamp, robot, x, y, r) in base_link; stamp 30 has no odometry
        "cylinders": [(10, 0, 1.0, 0.0, 0.3), (10, 1, 0.5, -0.5, 0.2), (20, 0, 1.0, 1.0, 0.1)]
        + [(30, 0, 1.0, 0.0, 0.3)],
    }
    expected = [(1.0, 3.0, 0.3, 0), (5.5, 4.5, 0.2, 1), (2.0, 1.0, 0.1, 0)]
    np.testing.assert_allclose(trial_cylinders(trial), expected, atol=1e-12)
