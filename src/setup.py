"""Build script of follower_core, the ROS-free library (an ament_python package without rclpy)."""
from setuptools import find_packages, setup

PACKAGE = 'follower_core'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=['follower_core', 'follower_core.*']),
    package_data={PACKAGE: ['scenarios/*.yaml', 'data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools', 'numpy', 'opencv-python-headless', 'pyyaml'],
    extras_require={'train': ['torch', 'matplotlib', 'tqdm']},
    zip_safe=False,
    maintainer='follower developers',
    maintainer_email='follower@example.com',
    description=('ROS-free library of the follower robot: the paper\'s algorithms and a '
                 'simulated world.'),
    license='MIT',
    entry_points={'console_scripts': []},
)
