# Copyright 2026 insalign_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'insalign_ros'
share_dir = os.path.join('share', package_name)


def bag_data_files():
    """Return data_files entries for the sample bags, keeping bags/<folder>/ layouts."""
    entries = []
    top = sorted(glob('bags/paper_*.mcap') + glob('bags/README.md'))  # not demo output
    if top:
        entries.append((os.path.join(share_dir, 'bags'), top))
    for folder in sorted(glob('bags/*/')):
        files = sorted(f for f in glob(os.path.join(folder, '*')) if os.path.isfile(f))
        if files:
            entries.append((os.path.join(share_dir, os.path.normpath(folder)), files))
    return entries


data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    (share_dir, ['package.xml']),
]
config_files = sorted(glob('config/*.yaml') + glob('config/*.json'))  # + the Foxglove layout
if config_files:
    data_files.append((os.path.join(share_dir, 'config'), config_files))
launch_files = sorted(glob('launch/*.launch.py'))
if launch_files:
    data_files.append((os.path.join(share_dir, 'launch'), launch_files))
data_files += bag_data_files()

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=data_files,
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='insalign_ros maintainers',
    maintainer_email='maintainers@users.noreply.insalignros.example',
    description='Static fine alignment of a strapdown INS for ROS 2.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'insalign = insalign_ros.cli.main:main',
            'imu_sim = sim_node.imu_sim_node:main',
            'fine_alignment = insalign_ros.node.fine_alignment:main',
        ],
    },
)
