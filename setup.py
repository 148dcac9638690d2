from glob import glob
import os
import sys

from setuptools import find_packages, setup

package_name = 'phobos_elevator_ros'

# ROS node console scripts are added here, one line each, as
# 'name = module:main'.
NODE_EXECUTABLES = [
    'elevator_dynamics = phobos_elevator_ros.nodes.dynamics_node:main',
    'climber_controller = phobos_elevator_ros.nodes.climber_controller:main',
    'separation = phobos_elevator_ros.nodes.separation:main',
    'probe_propagator = phobos_elevator_ros.nodes.probe_node:main',
    'recorder = phobos_elevator_ros.nodes.recorder:main',
]

# A ROS build (colcon, bloom: `setup.py install` or `develop`) installs every
# script to lib/<package>/ (setup.cfg). A wheel (pip, `pip install -e .`
# too) can only put scripts in bin/, where the node names would shadow
# other programs: it gets the CLI alone, and `make install` writes the nodes
# to <prefix>/lib/<package>/ (tools/ament_install.py).
WHEEL_COMMANDS = {'bdist_wheel', 'editable_wheel', 'dist_info'}
building_wheel = not WHEEL_COMMANDS.isdisjoint(sys.argv[1:])

setup(
    name=package_name,
    version='0.1.0',
    # the package alone: test/, bench/ and validation/ run from the source tree
    packages=find_packages(include=[package_name, package_name + '.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config',
         sorted(f for f in glob('config/*') if os.path.isfile(f))),
        ('share/' + package_name + '/launch', sorted(glob('launch/*.launch.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,   # Numba caches its compiled kernels next to the modules
    maintainer='Phobos Elevator Team',
    maintainer_email='phobos-elevator@example.com',
    description='ROS 2 Jazzy simulation and telemetry stack for a Phobos-anchored space elevator.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'phobos-elevator = phobos_elevator_ros.cli:main',
        ] + ([] if building_wheel else NODE_EXECUTABLES),
    },
)
