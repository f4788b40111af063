import numpy as np

from agents.scanner import rot_z, sector_views


def test_turning_the_table_turns_the_camera_the_other_way_in_the_object_frame():
    target = np.zeros(3)
    still = sector_views([90.0], [45.0], [0.6], [0.0], np.eye(4), target)[0].T_object_camera
    turned = sector_views([90.0], [45.0], [0.6], [30.0], np.eye(4), target)[0].T_object_camera
    np.testing.assert_allclose(turned, rot_z(-30.0) @ still, atol=1e-12)
