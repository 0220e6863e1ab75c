"""Build script of the follower_drivers ament_python package."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'follower_drivers'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='follower developers',
    maintainer_email='follower@example.com',
    description=('Camera, ultrasonic, motor and encoder-odometry driver nodes, with simulated '
                 '(mock) hardware backends.'),
    license='MIT',
    entry_points={
        'console_scripts': [
            'camera = follower_drivers.camera_node:main',
            'ultrasonic = follower_drivers.ultrasonic_node:main',
            'motor_driver = follower_drivers.motor_driver_node:main',
            'odometry = follower_drivers.odometry_node:main',
            'sim_world = follower_drivers.sim_world_node:main',
        ],
    },
)
