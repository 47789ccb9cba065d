from glob import glob

from setuptools import find_packages, setup

package_name = 'snapbot_driver'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Snapbot DLPG team',
    maintainer_email='snapbot-dlpg@example.com',
    description='Open-loop joint trajectory player over a Dynamixel servo bus.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'driver_node = snapbot_driver.driver_node:main',
        ],
    },
)
