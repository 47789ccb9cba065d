from setuptools import find_packages, setup

package_name = 'snapbot_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Snapbot DLPG team',
    maintainer_email='snapbot-dlpg@example.com',
    description="The ROS glue every Snapbot node shares: node main, the trajectory action server and client, floor-pose messages, parameter loading.",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'topic_echo = snapbot_ros.topic_echo:main',
        ],
    },
)
