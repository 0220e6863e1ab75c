"""Build script of the follower_bringup ament_python package."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'follower_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.json')),
        ('share/' + PACKAGE + '/config/boards', glob('config/boards/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='follower developers',
    maintainer_email='follower@example.com',
    description='Launcher scripts and shared robot description for the follower graph.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'sim = follower_bringup.sim:main',
            'robot = follower_bringup.robot:main',
            'launch_nodes = follower_bringup.launch_nodes:main',
            'compose = follower_bringup.compose:main',
            'record = follower_bringup.record:main',
            'play = follower_bringup.play:main',
            'foxglove_bridge = follower_bringup.foxglove_bridge:main',
            'bag_snapshot = follower_bringup.bag_snapshot:main',
        ],
    },
)
