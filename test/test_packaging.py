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
Packaging: package.xml files, setup.py/setup.cfg, pinned requirements, installed files.

ROS-free: reads files with catkin_pkg and the standard library; rclpy is never imported.
"""

import ast
import configparser
from importlib import metadata
import os
from pathlib import Path
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]

CONSOLE_SCRIPTS = {
    'insalign': 'insalign_ros.cli.main:main',
    'imu_sim': 'sim_node.imu_sim_node:main',
    'fine_alignment': 'insalign_ros.node.fine_alignment:main',
}
EXEC_DEPENDS = {
    'rclpy', 'sensor_msgs', 'geometry_msgs', 'std_msgs', 'std_srvs', 'diagnostic_msgs',
    'rosgraph_msgs', 'builtin_interfaces', 'insalign_interfaces', 'python3-numpy',
    'python3-scipy', 'python3-matplotlib', 'ament_index_python', 'rcl_interfaces',
    'python3-yaml',
}
INTERFACE_FILES = ('srv/SetHeading.srv', 'msg/AlignmentStatus.msg')


def _parse_package(path):
    package = pytest.importorskip('catkin_pkg.package')
    pkg = package.parse_package(str(path))
    pkg.validate()
    return pkg


def _in_venv():
    return sys.prefix != sys.base_prefix


def test_package_xml():
    pkg = _parse_package(ROOT / 'package.xml')
    assert pkg.package_format == 3
    assert pkg.name == 'insalign_ros'
    assert pkg.version == '0.1.0'
    assert [str(lic) for lic in pkg.licenses] == ['Apache-2.0']
    assert pkg.get_build_type() == 'ament_python'
    exec_depends = {dep.name for dep in pkg.exec_depends}
    assert EXEC_DEPENDS <= exec_depends, EXEC_DEPENDS - exec_depends
    assert 'python3-pytest' in {dep.name for dep in pkg.test_depends}


def test_interfaces_package_xml():
    pkg = _parse_package(ROOT / 'insalign_interfaces' / 'package.xml')
    assert pkg.package_format == 3
    assert pkg.name == 'insalign_interfaces'
    assert pkg.get_build_type() == 'ament_cmake'
    assert 'rosidl_interface_packages' in {group.name for group in pkg.member_of_groups}
    assert {'rosidl_default_generators', 'ament_cmake'} <= {
        dep.name for dep in pkg.buildtool_depends}
    assert {'std_msgs', 'builtin_interfaces', 'geometry_msgs'} <= {
        dep.name for dep in pkg.build_depends}
    assert 'rosidl_default_runtime' in {dep.name for dep in pkg.exec_depends}
    cmake = (ROOT / 'insalign_interfaces' / 'CMakeLists.txt').read_text()
    for name in INTERFACE_FILES:
        assert (ROOT / 'insalign_interfaces' / name).is_file()
        assert f'"{name}"' in cmake


def _setup_py_console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return ast.literal_eval(value)
    raise AssertionError('no console_scripts in setup.py')


def _as_dict(specs):
    pairs = (spec.split('=', 1) for spec in specs)
    return {name.strip(): target.strip() for name, target in pairs}


def test_setup_py_console_scripts():
    assert _as_dict(_setup_py_console_scripts()) == CONSOLE_SCRIPTS


def test_setup_cfg():
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(ROOT / 'setup.cfg')
    assert cfg['develop']['script_dir'] == '$base/lib/insalign_ros'
    assert cfg['install']['install_scripts'] == '$base/lib/insalign_ros'
    assert cfg['flake8']['max-line-length'] == '99'
    assert cfg['flake8']['import-order-style'] == 'google'


def test_requirements_are_pinned():
    files = sorted((ROOT / 'requirements').glob('*.txt'))
    assert files
    for path in files:
        for line in path.read_text().splitlines():
            line = line.split('#', 1)[0].strip()
            if line:
                assert '==' in line, f'{path.name}: {line!r} is not pinned'


def test_installed_distribution_entry_points():
    try:
        dist = metadata.distribution('insalign_ros')
    except metadata.PackageNotFoundError:
        pytest.fail('insalign_ros is not installed: run `make setup`')
    scripts = {ep.name: ep.value for ep in dist.entry_points if ep.group == 'console_scripts'}
    assert scripts == CONSOLE_SCRIPTS


@pytest.mark.skipif(not _in_venv(), reason='console scripts are checked in a venv install')
def test_console_scripts_in_venv_bin():
    for name in CONSOLE_SCRIPTS:
        script = Path(sys.prefix) / 'bin' / name
        assert script.is_file(), f'{script} missing: run `make setup`'
        assert os.access(script, os.X_OK)


def _share_directory(package_name):
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return Path(sys.prefix) / 'share' / package_name
    return Path(get_package_share_directory(package_name))


def test_interfaces_installed():
    share = _share_directory('insalign_interfaces')
    for name in INTERFACE_FILES:
        installed = share / name
        assert installed.is_file(), f'{installed} missing: run `make setup`'
        source = ROOT / 'insalign_interfaces' / name
        assert installed.read_text() == source.read_text(), f'{installed} is stale'


def test_package_share_installed():
    share = _share_directory('insalign_ros')
    assert (share / 'package.xml').is_file()
    for config in (ROOT / 'config').glob('*.yaml'):
        assert (share / 'config' / config.name).is_file(), f'{config.name} not installed'
