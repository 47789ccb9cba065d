from glob import glob

from setuptools import find_packages, setup

package_name = 'dlpg_learner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/policies/snapbot_gaits', glob('policies/snapbot_gaits/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Snapbot DLPG team',
    maintainer_email='snapbot-dlpg@example.com',
    description='The DLPG learner on Snapbot: the run directory (checkpoints, episode log, lock) and the learner node that trains and deploys.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'learner_node = dlpg_learner.learner_node:main',
            'send_command = dlpg_learner.command_node:main',
        ],
    },
)
