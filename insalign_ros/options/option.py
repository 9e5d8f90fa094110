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
A typed, ranged option with its unit in its name.

The one definition behind a CLI flag and a ROS parameter (used by :mod:`insalign_ros.options.sim`
and :mod:`insalign_ros.options.align`). ROS-free and light to import.
"""

import dataclasses
import math

import numpy as np

_INHERIT = object()  # node_default: same as default


@dataclasses.dataclass(frozen=True)
class Option:
    """One simulator option: its name (with unit), type, default, range and description."""

    name: str
    """snake_case name: the ROS parameter, and the CLI flag with '-' for '_'."""
    kind: type
    """float, int, str or bool."""
    default: object
    """Default value in the option's unit; None means 'taken from the grade'."""
    unit: str
    """Unit as people write it ('' if none)."""
    help: str  # noqa: A003 (the argparse word)
    """One-line description, without the unit."""
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    exclusive_maximum: bool = False
    live: bool = False
    """True if the running node accepts a change (otherwise the parameter is read-only)."""
    where: str = 'both'
    """'both', 'cli' (insalign sim only) or 'node' (imu_sim only)."""
    cli_aliases: tuple = ()
    """Extra CLI spellings, e.g. ('--rate',)."""
    node_default: object = _INHERIT
    """Default of the ROS parameter when it differs from ``default``."""
    unset_means: str = 'from --grade / grade (or --preset / preset)'
    """What a ``None`` default stands for, in ``describe()`` ('' = say nothing)."""
    flag_unset_is_none: bool = False
    """What a CLI flag left out gives: ``default`` (False), or None for 'not given', so that
    the caller resolves it later (from a grade, or from other options) (True)."""

    @property
    def flag(self) -> str:
        """Return the CLI flag, e.g. ``--latitude-deg``."""
        return '--' + self.name.replace('_', '-')

    @property
    def in_cli(self) -> bool:
        """Return True if ``insalign sim`` has this option."""
        return self.where in ('both', 'cli')

    @property
    def in_node(self) -> bool:
        """Return True if the ``imu_sim`` node has this parameter."""
        return self.where in ('both', 'node')

    def default_for(self, target: str):
        """Return the default for 'cli' or 'node'."""
        if target == 'node' and self.node_default is not _INHERIT:
            return self.node_default
        return self.default

    def describe(self) -> str:
        """Return the description with the unit and the range (--help and descriptors)."""
        text = self.help + (f' [{self.unit}]' if self.unit else '')
        if self.default is None and self.unset_means:
            text += f'; default: {self.unset_means}'
        return text

    def add_argument(self, parser) -> None:
        """
        Add this option's flag to an argparse parser (dest = the option name).

        Types are not range-checked here: :meth:`check` does it, with one clear message.
        """
        default = None if self.flag_unset_is_none else self.default
        help_text = self.describe()
        if self.default not in (None, ''):
            help_text += (f' (default: {self.default:.10g})' if self.kind is float
                          else f' (default: {self.default})')
        kwargs = {'dest': self.name, 'default': default, 'help': help_text}
        if self.kind is bool:
            kwargs['action'] = 'store_true'
        else:
            kwargs['type'] = self.kind
            kwargs['metavar'] = (self.unit.upper().replace('/', '_').replace('^', '')
                                 .replace('(', '_').replace(')', '')
                                 if self.unit else self.name.upper())
        parser.add_argument(self.flag, *self.cli_aliases, **kwargs)

    def range_text(self) -> str:
        """Return the accepted interval, e.g. '(0, 10000]'."""
        lo = '(' if self.exclusive_minimum else '['
        hi = ')' if self.exclusive_maximum else ']'
        return f'{lo}{_fmt(self.minimum)}, {_fmt(self.maximum)}{hi}'

    def check(self, value):
        """Return ``value`` converted to the option type; raise ConfigError if invalid."""
        if value is None:
            if self.default is None:
                return None
            raise ConfigError(self, 'must be given')
        if self.kind is bool:
            if not isinstance(value, (bool, np.bool_)):
                raise ConfigError(self, f'must be true or false, got {value!r}')
            return bool(value)
        if self.kind is str:
            if not isinstance(value, str):
                raise ConfigError(self, f'must be a string, got {value!r}')
            return value
        if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, (int, float, np.integer, np.floating)):
            raise ConfigError(self, f'must be a number, got {value!r}')
        if self.kind is int:
            if int(value) != value:
                raise ConfigError(self, f'must be an integer, got {value!r}')
            value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ConfigError(self, f'must be a finite number (not NaN or inf), got {value}')
        if self.minimum is None:
            return value
        below = value <= self.minimum if self.exclusive_minimum else value < self.minimum
        above = value >= self.maximum if self.exclusive_maximum else value > self.maximum
        if below or above:
            raise ConfigError(self, f'must be within {self.range_text()}{self._unit_suffix()}, '
                                    f'got {_fmt(value)}')
        return value

    def _unit_suffix(self):
        return f' {self.unit}' if self.unit else ''


def _fmt(value) -> str:
    """Short text of a number: integers as integers, floats with up to 10 digits."""
    if isinstance(value, int):
        return str(value)
    return f'{value:.10g}'


class ConfigError(ValueError):
    """An invalid option value; ``option`` is the offending :class:`Option` (or None)."""

    def __init__(self, option: Option | None, message: str):
        self.option = option
        name = f'`{option.name}` ' if option is not None else ''
        super().__init__(name + message)
