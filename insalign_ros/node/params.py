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
ROS parameters of the ``fine_alignment`` node: every aligner option plus the node's own.

The aligner options are :data:`insalign_ros.options.align.OPTIONS` (the ``insalign align`` flags
in snake_case, unit in the name); :data:`NODE_OPTIONS` adds output, recording and diagnostics
settings. Each parameter gets a descriptor with its unit and range, and every change is checked
as a whole configuration before rclpy accepts it.

Run-time changes: aligner options may change while the node runs; the alignment then restarts
from coarse alignment with the new values (a heading reference given before is re-applied).
Options marked ``live`` here apply at once without a restart; the rest are read-only.
Numbers may be given as integers (``latitude_deg:=45``): float parameters are dynamically typed
and converted, and anything that is not a number is refused.
"""

import dataclasses

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor

from insalign_ros.core.config import AlignmentConfig
from insalign_ros.options import align as align_config
from insalign_ros.options import ConfigError, Option

WORLD_FRAMES = ('enu', 'ned')
EXECUTORS = ('events', 'single')

NODE_OPTIONS = (
    Option('world_frame', str, 'enu', '', 'world frame of imu/data orientations: enu (REP-103) '
           'or ned (FRD sensor frame `<frame_id>_ned` w.r.t. NED)'),
    Option('publish_tf', bool, False, '', 'publish fixed_frame -> IMU frame on /tf at the '
           'filter rate (needs tf2_msgs)', live=True),
    Option('fixed_frame', str, '', '', 'parent frame of the TF (empty = world_frame: enu or '
           'ned)', live=True),
    Option('record_path', str, '', '', 'record outputs and input to this .mcap file, or to a '
           "new file in this directory if it ends with '/' or is one (empty = off)"),
    Option('record_input', bool, True, '', 'also record the IMU (and heading) input'),
    Option('heading_topic_sigma_floor_deg', float, 0.0, 'deg', 'smallest 1-sigma accepted '
           'from the heading topic; smaller ones are raised to it (0 = none)', 0.0, 180.0,
           live=True),
    Option('heading_force', bool, False, '', '~/set_heading applies a reference even when it '
           'contradicts the gyrocompass by more than 5 sigma (false: not applied, the response '
           'says why)', live=True),
    Option('expected_rate_hz', float, 0.0, 'Hz', 'IMU rate the input diagnostics expect '
           '(0 = estimated from the stamps)', 0.0, 1e5, live=True),
    Option('wait_for_fix', bool, True, '', 'without latitude_deg: wait for the first valid '
           'sensor_msgs/NavSatFix on `fix` and align at its latitude, longitude and height '
           '(false: latitude_deg is required)'),
    Option('executor', str, 'events', '', "events: rclpy's EventsExecutor (about 10x the "
           'message rate), single: SingleThreadedExecutor'),
    Option('no_data_timeout_s', float, 5.0, 's', 'input diagnostics turn ERROR after this long '
           'without an IMU message (wall time)', 0.0, 3600.0, exclusive_minimum=True,
           live=True),
)
ALL_OPTIONS = align_config.OPTIONS + NODE_OPTIONS
_BY_NAME = {option.name: option for option in ALL_OPTIONS}
ALIGNER_NAMES = frozenset(option.name for option in align_config.OPTIONS)


@dataclasses.dataclass(frozen=True)
class Settings:
    """The checked values of every parameter, and the aligner configuration they give."""

    values: dict
    config: AlignmentConfig

    def __getattr__(self, name):
        try:
            return self.__dict__['values'][name]
        except KeyError:
            raise AttributeError(name) from None

    @property
    def tf_parent(self) -> str:
        """Return the TF parent frame: fixed_frame, or the world frame's name."""
        return self.values['fixed_frame'] or self.values['world_frame']


def check(values: dict) -> Settings:
    """Check parameter values into Settings (``ConfigError`` naming the first bad one)."""
    checked = {o.name: o.check(values.get(o.name, o.default)) for o in NODE_OPTIONS}
    if checked['world_frame'] not in WORLD_FRAMES:
        raise ConfigError(_BY_NAME['world_frame'], f"must be 'enu' or 'ned', got "
                                                   f"{checked['world_frame']!r}")
    if checked['executor'] not in EXECUTORS:
        raise ConfigError(_BY_NAME['executor'], f"must be 'events' or 'single', got "
                                                f"{checked['executor']!r}")
    aligner_values = {name: values.get(name) for name in ALIGNER_NAMES
                      if values.get(name) is not None}
    config = align_config.alignment_config(aligner_values)
    checked.update(align_config.check_values(aligner_values))
    return Settings(checked, config)


def descriptor(option: Option) -> ParameterDescriptor:
    """Descriptor of one parameter: description with unit and range, read-only flag."""
    live = option.live or option.name in ALIGNER_NAMES
    text = option.describe()
    if option.name in ALIGNER_NAMES:
        text += ' (a change restarts the alignment)'
    desc = ParameterDescriptor(description=text, read_only=not live)
    if option.kind is float:
        desc.dynamic_typing = True  # accept 45 for 45.0; check() converts and validates
    if option.minimum is not None:
        desc.additional_constraints = f'within {option.range_text()}'
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(option.minimum), to_value=float(option.maximum), step=0.0)]
    return desc


def declare(node) -> dict:
    """Declare every parameter on ``node``; returns their values (None = not set)."""
    values = {}
    for option in ALL_OPTIONS:
        parameter = node.declare_parameter(option.name, option.default, descriptor(option))
        values[option.name] = parameter.value
    return values


def changed(settings: Settings, parameters) -> Settings:
    """Return the settings after a change of ``parameters`` (rclpy Parameters); ConfigError."""
    values = dict(settings.values)
    for parameter in parameters:
        if parameter.name in _BY_NAME:
            values[parameter.name] = parameter.value
    return check(values)


def restart_needed(old: Settings, new: Settings) -> list:
    """Names of changed aligner options (the alignment restarts if any)."""
    return sorted(name for name in ALIGNER_NAMES if old.values[name] != new.values[name])


_YAML_HEADER = """\
# Parameters of the fine_alignment node (insalign_ros/node/fine_alignment.py), with their
# defaults. Generated by `python -m insalign_ros.node.params > config/fine_alignment.yaml`
# from the aligner options of `insalign align` (insalign_ros/options/align.py OPTIONS) and the
# node's own (insalign_ros/node/params.py NODE_OPTIONS); the unit is in each name. Angles
# follow the aerospace convention (FRD body in NED): heading clockwise from TRUE north.
# Defaults are the paper's (Table 1, eq. 33-36).
# Run: fine_alignment --ros-args --params-file config/fine_alignment.yaml -p latitude_deg:=45.0
# Changing an aligner option at run time restarts the alignment (logged); (live) node options
# apply at once; (read-only) ones are fixed at start-up.
fine_alignment:
  ros__parameters:
"""


def yaml_text() -> str:
    """``config/fine_alignment.yaml``: every parameter with its default, unit and range."""
    import textwrap
    lines = []
    for option in ALL_OPTIONS:
        text = option.describe()
        if option.minimum is not None:
            text += f' {option.range_text()}'
        if option.name not in ALIGNER_NAMES:
            text += ' (live)' if option.live else ' (read-only)'
        lines += ['    # ' + line for line in textwrap.wrap(text, 91)]
        value = option.default
        if value is None and option.name in align_config.PAPER_FIGURES:
            lines.append(f'    # {option.name}: {align_config.PAPER_FIGURES[option.name]:.6g}'
                         '  # unset: noise auto, see above')
        elif value is None:
            lines.append(f'    # {option.name}: 45.0  # unset: the first valid NavSatFix on '
                         '`fix` gives the site (wait_for_fix)')
        elif isinstance(value, bool):
            lines.append(f'    {option.name}: {str(value).lower()}')
        elif isinstance(value, str):
            lines.append(f"    {option.name}: '{value}'")
        else:
            lines.append(f'    {option.name}: {float(value)!r}')
    return _YAML_HEADER + '\n'.join(lines) + '\n'


if __name__ == '__main__':
    print(yaml_text(), end='')
