"""Build script of the follower_perception ament_python package."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'follower_perception'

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
    description=('Ball detector node: HSV threshold, filters and HoughCircles on the camera '
                 'stream (paper section 3.2).'),
    license='MIT',
    entry_points={
        'console_scripts': [
            'ball_detector = follower_perception.ball_detector_node:main',
            'calibrate_color = follower_perception.calibrate_color:main',
        ],
    },
)
