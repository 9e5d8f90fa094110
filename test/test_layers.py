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
The package tree is the architecture: imports only point down the layers.

Layer of a module = the layer of its subpackage below insalign_ros (or sim_node). A
module may import its own layer and the ones below; the core imports nothing of the package
outside itself. Function-level (lazy) imports count too.
"""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAYERS = {
    'core': 1,
    'bag': 2,
    'options': 3,
    'messages': 4,
    'reporting': 4,
    'node': 5,
    'sim_node': 5,
    'cli': 6,
    'tools': 6,
}
"""Subpackage -> layer; the top-level insalign_ros/__init__.py is layer 0."""


def _layer_of(module: str) -> int:
    parts = module.split('.')
    if parts[0] == 'sim_node':
        return LAYERS['sim_node']
    if parts[0] != 'insalign_ros':
        raise ValueError(module)
    if len(parts) == 1:
        return 0
    return LAYERS[parts[1]]


def _package_imports(path: pathlib.Path):
    """(line, imported module) for every import of insalign_ros / sim_node in a file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
            if node.module == 'insalign_ros':  # from insalign_ros import core
                names = [f'insalign_ros.{alias.name}' for alias in node.names]
        else:
            continue
        for name in names:
            if name.split('.')[0] in ('insalign_ros', 'sim_node'):
                yield node.lineno, name


def _sources():
    for top in ('insalign_ros', 'sim_node'):
        for path in sorted((ROOT / top).rglob('*.py')):
            rel = path.relative_to(ROOT).with_suffix('')
            parts = list(rel.parts)
            if parts[-1] == '__init__':
                parts = parts[:-1]
            yield path, '.'.join(parts)


def test_every_subpackage_has_a_layer():
    subpackages = {p.name for p in (ROOT / 'insalign_ros').iterdir()
                   if p.is_dir() and (p / '__init__.py').exists()}
    assert subpackages == set(LAYERS) - {'sim_node'}


@pytest.mark.parametrize('path, module', list(_sources()), ids=lambda v: str(v))
def test_imports_point_down_the_layers(path, module):
    own = _layer_of(module)
    upward = [f'{path.name}:{line}: {name} (layer {_layer_of(name)} > {own})'
              for line, name in _package_imports(path) if _layer_of(name) > own]
    assert upward == []


CORE_LAYERS = {
    'nav': 1,
    'config': 2,
    'ekf': 3,
    'motion': 3,
    'noise': 3,
    'sim': 3,
    'alignment': 4,
    'studies': 5,
}
"""Core sub-package (or root module) -> sub-layer; the four layer-3 groups are independent."""


def _core_group(module: str):
    """Return the core sub-package of a module (None for ``insalign_ros.core`` itself)."""
    parts = module.split('.')
    return parts[2] if len(parts) > 2 else None


def _core_sources():
    return [(path, module) for path, module in _sources()
            if module.startswith('insalign_ros.core.')]


def test_every_core_module_has_a_sub_layer():
    core = ROOT / 'insalign_ros' / 'core'
    groups = {p.name for p in core.iterdir() if p.is_dir() and (p / '__init__.py').exists()}
    groups |= {p.stem for p in core.glob('*.py') if p.stem != '__init__'}
    assert groups == set(CORE_LAYERS)


@pytest.mark.parametrize('path, module', _core_sources(), ids=lambda v: str(v))
def test_core_imports_point_down_the_sub_layers(path, module):
    """Import only lower sub-layers or the own group; layer-3 groups never import each other."""
    own = _core_group(module)
    wrong = []
    for line, name in _package_imports(path):
        group = _core_group(name)
        if group is None or group == own or not name.startswith('insalign_ros.core'):
            continue
        if CORE_LAYERS[group] >= CORE_LAYERS[own]:
            wrong.append(f'{path.name}:{line}: {name} ({group} {CORE_LAYERS[group]} '
                         f'>= {own} {CORE_LAYERS[own]})')
    assert wrong == []


def test_core_root_holds_at_most_three_modules():
    core = ROOT / 'insalign_ros' / 'core'
    assert len([p for p in core.glob('*.py') if p.stem != '__init__']) <= 3


def test_the_core_imports_only_the_core():
    core = ROOT / 'insalign_ros' / 'core'
    outside = [f'{path.name}:{line}: {name}' for path in sorted(core.rglob('*.py'))
               for line, name in _package_imports(path)
               if not name.startswith('insalign_ros.core')]
    assert outside == []
