# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""ament_python package placing: the runtime (nodes, cores, adapters, tools) and its evaluation."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'placing'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
        ('share/' + package_name + '/bags', [p for p in glob('bags/*') if os.path.isfile(p)]),
    ] + [('share/' + package_name + '/' + folder, glob(folder + '/*'))
         for folder in sorted(glob('bags/*'))
         if os.path.isdir(folder) and os.path.basename(folder) != 'generated'],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='placing maintainers',
    maintainer_email='placing@example.com',
    description='Placing a grasped box into a partly filled container seen by a D435.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'perception_node = placing_perception.node:main',
            'planner_node = placing_planner.node:main',
            'bag_player = placing_tools.bag_player:main',
            'place_client = placing_tools.place_client:main',
            'compile_kernels = placing_tools.compile_kernels:main',
            'demo = placing_eval.tools.demo:main',
        ],
    },
)
