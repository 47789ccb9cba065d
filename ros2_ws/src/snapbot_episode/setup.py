from glob import glob

from setuptools import find_packages, setup

package_name = 'snapbot_episode'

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
    description='One Snapbot episode: the episode runner, the reward profiles of Table I, and the reward node that runs and scores an episode for the learner.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'reward_node = snapbot_episode.reward_node:main',
        ],
    },
)
