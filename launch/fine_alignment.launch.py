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
"""
Launch ``fine_alignment`` (and, with ``use_sim:=true``, ``imu_sim``) on a ROS 2 install.

``ros2 launch insalign_ros fine_alignment.launch.py [latitude_deg:=45.0] [use_sim:=true]
[record_path:=/tmp/bags/] [params_file:=my.yaml] [use_sim_time:=true]``

The parameters come from ``config/fine_alignment.yaml`` (and ``config/imu_sim.yaml``) in the
package's share directory unless other files are given. Without ``latitude_deg`` (here or in
the file) the node takes its site from the first valid ``sensor_msgs/NavSatFix`` on ``fix``;
the simulator publishes none, so ``use_sim:=true`` passes the simulator's latitude, longitude
and height to the node unless ``latitude_deg`` is given.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
import yaml

PACKAGE = 'insalign_ros'


def _true(text):
    return text.strip().lower() in ('true', '1', 'yes', 'on')


def _sim_site(path):
    """Latitude, longitude and height of the simulator's parameters file."""
    with open(path) as stream:
        params = yaml.safe_load(stream)['imu_sim']['ros__parameters']
    return [{'latitude_deg': float(params['latitude_deg']),
             'longitude_deg': float(params['longitude_deg']),
             'height_m': float(params['height_m'])}]


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in (
        'use_sim', 'use_sim_time', 'params_file', 'sim_params_file', 'record_path',
        'latitude_deg')}
    use_sim_time = _true(arg['use_sim_time'])
    if arg['latitude_deg']:
        site = [{'latitude_deg': float(arg['latitude_deg'])}]
    elif _true(arg['use_sim']):
        site = _sim_site(arg['sim_params_file'])
    else:
        site = []  # the params file's, or the first valid fix
    nodes = [Node(package='insalign_ros', executable='fine_alignment', name='fine_alignment',
                  output='screen', parameters=[
                      arg['params_file'], *site,
                      {'record_path': arg['record_path'], 'use_sim_time': use_sim_time}])]
    if _true(arg['use_sim']):
        nodes.append(Node(package='insalign_ros', executable='imu_sim', name='imu_sim',
                          output='screen', parameters=[
                              arg['sim_params_file'], *site[:1],
                              {'publish_clock': use_sim_time}]))
    return nodes


def generate_launch_description():
    """Return the launch description: the arguments, then the nodes they configure."""
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    arguments = [
        ('use_sim', 'false', 'also start imu_sim, a simulated static IMU on imu/data_raw'),
        ('use_sim_time', 'false', 'run on /clock (a bag played with --clock, or imu_sim)'),
        ('params_file', os.path.join(config, 'fine_alignment.yaml'),
         'parameters of fine_alignment'),
        ('sim_params_file', os.path.join(config, 'imu_sim.yaml'), 'parameters of imu_sim'),
        ('record_path', '', 'record to this .mcap file or directory/ (empty: off)'),
        ('latitude_deg', '', 'site latitude [deg] (empty: params_file, else the first valid '
         'NavSatFix on fix)'),
    ]
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=value, description=text)
         for name, value, text in arguments] + [OpaqueFunction(function=_nodes)])
