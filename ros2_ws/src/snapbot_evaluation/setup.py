from glob import glob

from setuptools import find_packages, setup

package_name = 'snapbot_evaluation'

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
    description="Plays a run's gaits in the simulation: the evaluator, renders, learning curves and in-process training, for the sim computer.",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'evaluate = snapbot_evaluation.evaluate_cli:main',
            'render_gait = snapbot_evaluation.render_gait:main',
            'plot_runs = snapbot_evaluation.plot_runs:main',
            'train_inproc = snapbot_evaluation.train_inproc:main',
        ],
    },
)
