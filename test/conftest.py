import os
import random

import pytest


@pytest.fixture(scope='session', autouse=True)
def ros_test_environment():
    """Isolate ROS traffic of this test run: random domain, Fast DDS, localhost only.

    Set before any rclpy.init(); subprocesses inherit os.environ.
    """
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    yield
