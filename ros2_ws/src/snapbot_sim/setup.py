from glob import glob

from setuptools import find_packages, setup

package_name = 'snapbot_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/mjcf', glob('mjcf/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Snapbot DLPG team',
    maintainer_email='snapbot-dlpg@example.com',
    description='MuJoCo simulation of Snapbot standing in for the driver and the ceiling camera.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim_node = snapbot_sim.sim_node:main',
        ],
    },
)
