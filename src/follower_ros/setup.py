"""Build script of follower_ros, the rclpy helpers shared by the follower nodes."""
from setuptools import find_packages, setup

PACKAGE = 'follower_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='follower developers',
    maintainer_email='follower@example.com',
    description=('rclpy helpers of the follower nodes: parameters from tables, the one main(), '
                 'QoS profiles, final stop command, quaternions.'),
    license='MIT',
    entry_points={'console_scripts': []},
)
