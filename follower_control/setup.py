"""Build script of the follower_control ament_python package."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'follower_control'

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
    description=('PI velocity controller node (eqs. 5-9) and differential-drive wheel commands '
                 '(eq. 14).'),
    license='MIT',
    entry_points={
        'console_scripts': [
            'pi_controller = follower_control.pi_controller_node:main',
        ],
    },
)
