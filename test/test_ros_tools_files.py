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
The Foxglove layout and the launch file, checked without Foxglove and without ``launch``.

The layout must be JSON naming only topics the node publishes and fields their messages have;
the launch file (parsed with ``ast``: launch is not on PyPI) may start only console scripts
of the package and set only declared parameters.
"""

import ast
import json
import pathlib

import pytest

from insalign_ros.node import params as node_params
from insalign_ros.options import sim as sim_options

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAYOUT = ROOT / 'config' / 'foxglove_layout.json'
LAUNCH = ROOT / 'launch' / 'fine_alignment.launch.py'
NODE_TOPICS = {'/fine_alignment/status': 'insalign_interfaces/msg/AlignmentStatus',
               '/imu/data': 'sensor_msgs/msg/Imu',
               '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
               '/tf': 'tf2_msgs/msg/TFMessage'}
"""What the node publishes under its default name (``~/status``, ``publish_tf``)."""
RCLPY_PARAMETERS = {'use_sim_time'}
"""Parameters every rclpy node declares itself."""


def _layout():
    return json.loads(LAYOUT.read_text())


def _message_paths(layout):
    """Every Foxglove message path of the layout (plot series, raw messages)."""
    for panel_id, config in layout['configById'].items():
        for series in config.get('paths', []):
            yield panel_id, series['value']
        if 'topicPath' in config:
            yield panel_id, config['topicPath']


def _field_type(type_name, field):
    """Return the type of one field of a ROS message type (rosidl introspection)."""
    import importlib
    package, name = type_name.split('/')[0], type_name.split('/')[-1]  # pkg/Name, pkg/msg/Name
    cls = getattr(importlib.import_module(f'{package}.msg'), name)
    return cls.get_fields_and_field_types()[field]


def test_layout_is_json_with_a_valid_mosaic():
    layout = _layout()
    ids = set(layout['configById'])

    def leaves(node):
        if isinstance(node, str):
            return [node]
        assert node['direction'] in ('row', 'column')
        return leaves(node['first']) + leaves(node['second'])
    shown = leaves(layout['layout'])
    assert sorted(shown) == sorted(ids)  # every panel placed once, none missing
    kinds = {panel_id.split('!')[0] for panel_id in ids}
    assert {'Plot', '3D', 'DiagnosticSummary'} <= kinds


def test_layout_names_only_topics_and_fields_the_node_publishes():
    pytest.importorskip('insalign_interfaces.msg')
    layout = _layout()
    paths = list(_message_paths(layout))
    status_fields = {p.split('.', 1)[1] for _, p in paths
                     if p.startswith('/fine_alignment/status.')}
    for angle in ('heading', 'roll', 'pitch'):  # values and sigmas are plotted
        assert {f'{angle}_deg', f'{angle}_sigma_deg'} <= status_fields
    for panel_id, path in paths:
        topic, _, fields = path.partition('.')
        assert topic in NODE_TOPICS, (panel_id, topic)
        type_name = NODE_TOPICS[topic]
        for field in fields.split('.'):
            field_type = _field_type(type_name, field)  # KeyError: no such field
            type_name = field_type if '/' in field_type else ''
    configs = layout['configById']
    assert configs['DiagnosticSummary!diagnostics']['topicToRender'] == '/diagnostics'
    three_d = [c for k, c in configs.items() if k.startswith('3D!')]
    assert three_d and all(set(c['topics']) <= set(NODE_TOPICS) for c in three_d)
    assert '/imu/data' in three_d[0]['topics']


def _console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return {ast.literal_eval(e).split('=')[0].strip() for e in value.elts}
    raise AssertionError('no console_scripts in setup.py')


def _launched_nodes():
    """(package, executable, parameter names) of every launch_ros Node(...) call."""
    tree = ast.parse(LAUNCH.read_text())
    assigned = {}  # name -> every value assigned to it (if/else branches too)
    for n in ast.walk(tree):
        if isinstance(n, ast.Assign):
            for t in n.targets:
                if isinstance(t, ast.Name):
                    assigned.setdefault(t.id, []).append(n.value)
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and getattr(call.func, 'id', '') == 'Node'):
            continue
        kw = {k.arg: k.value for k in call.keywords}
        names, todo, seen = set(), [kw.get('parameters')], set()
        while todo:
            expr = todo.pop()
            for sub in ast.walk(expr) if expr is not None else ():
                if isinstance(sub, ast.Dict):
                    names |= {k.value for k in sub.keys if isinstance(k, ast.Constant)}
                elif isinstance(sub, ast.Name) and sub.id in assigned and sub.id not in seen:
                    seen.add(sub.id)
                    todo += assigned[sub.id]
        yield ast.literal_eval(kw['package']), ast.literal_eval(kw['executable']), names


def test_launch_file_starts_console_scripts_with_declared_parameters():
    scripts = _console_scripts()
    declared = {'fine_alignment': {o.name for o in node_params.ALL_OPTIONS},
                'imu_sim': {o.name for o in sim_options.OPTIONS if o.in_node}}
    nodes = list(_launched_nodes())
    assert sorted(e for _, e, _ in nodes) == ['fine_alignment', 'imu_sim']
    for package, executable, names in nodes:
        assert package == 'insalign_ros' and executable in scripts
        assert names, executable
        assert names - RCLPY_PARAMETERS <= declared[executable], (executable, names)
    (fine,) = [names for _, e, names in nodes if e == 'fine_alignment']
    assert {'record_path', 'latitude_deg', 'use_sim_time'} <= fine


def test_launch_arguments_and_the_installed_files():
    tree = ast.parse(LAUNCH.read_text())
    text = LAUNCH.read_text()
    for argument in ('use_sim', 'params_file', 'record_path'):
        assert f"'{argument}'" in text
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    setup = (ROOT / 'setup.py').read_text()
    assert "glob('launch/*.launch.py')" in setup and "glob('config/*.json')" in setup
    package_xml = (ROOT / 'package.xml').read_text()
    for dep in ('launch', 'launch_ros'):
        assert f'<exec_depend>{dep}</exec_depend>' in package_xml
