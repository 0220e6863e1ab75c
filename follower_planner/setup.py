"""Build script of the follower_planner ament_python package."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'follower_planner'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('share/' + PACKAGE + '/models', glob('models/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='follower developers',
    maintainer_email='follower@example.com',
    description=('Planner node: the two MLPs of Tables 1 and 2 turn ball and sonar readings into '
                 '/cmd_vel; teleop, recorder and training tools.'),
    license='MIT',
    entry_points={
        'console_scripts': [
            'planner = follower_planner.planner_node:main',
            'teleop_keyboard = follower_planner.teleop_keyboard_node:main',
            'recorder = follower_planner.recorder_node:main',
            'generate_dataset = follower_planner.generate_dataset:main',
            'train_planner = follower_planner.train_planner:main',
            'train_lstm = follower_planner.train_lstm:main',
            'benchmark = follower_planner.benchmark:main',
        ],
    },
)
