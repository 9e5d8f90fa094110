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
What ``insalign characterize`` reports of an identified IMU: table, JSON, Kalibr and ROS files.

The figures come from :func:`insalign_ros.core.noise.allan.identify_noise`. Two files are derived:

- ``imu.yaml`` in Kalibr's format (its wiki, "IMU Noise Model"): continuous-time noise
  densities ``accelerometer_noise_density`` [m/s^2/sqrt(Hz)] and ``gyroscope_noise_density``
  [rad/s/sqrt(Hz)], bias random walks ``accelerometer_random_walk`` [m/s^3/sqrt(Hz)] and
  ``gyroscope_random_walk`` [rad/s^2/sqrt(Hz)], ``rostopic`` and ``update_rate`` [Hz].
  Convention (allan_variance_ros's): the worst axis. Of each axis the density is the larger of
  the -1/2 line at 1 s and the equivalent density at the IMU interval (Kalibr discretizes it
  with the update rate, so vibration white at the sample rate belongs in it); the random walk
  is the +1/2 line at 3 s, or its 2-sigma bound where the record shows none. Not inflated:
  users of Kalibr / OpenVINS often multiply densities by 5-10 and walks by 10 for unmodelled
  effects; do that by hand if wanted.
- a ``fine_alignment`` parameter file (``--ros-args --params-file``) with only names of
  :data:`insalign_ros.options.align.OPTIONS`: the white noise the filter sees at its period
  (worst axis, the larger of that and the -1/2 line), and the turn-on bias priors of the noise
  class, which static data cannot give (an assumption, stated in the file).
"""

import math
import textwrap

from insalign_ros.core.nav import units
from insalign_ros.core.noise import classes as noise_classes
from insalign_ros.options.align import OPTIONS_BY_NAME

AXES = ('x', 'y', 'z')

# (key, attribute, gyro unit scale and name, accel unit scale and name) of the table rows.
_ROWS = (
    ('white noise (-1/2 at 1 s)', 'white_noise',
     (units.DEG_PER_SQRT_HOUR, 'deg/sqrt(h)'), (units.MPS_PER_SQRT_HOUR, 'm/s/sqrt(h)')),
    ('density at IMU interval', 'density_at_sample',
     (units.DEG_PER_SQRT_HOUR, 'deg/sqrt(h)'), (units.MPS_PER_SQRT_HOUR, 'm/s/sqrt(h)')),
    ('density at filter period', 'density_at_filter_period',
     (units.DEG_PER_SQRT_HOUR, 'deg/sqrt(h)'), (units.MPS_PER_SQRT_HOUR, 'm/s/sqrt(h)')),
    ('bias instability', 'bias_instability',
     (units.DEG_PER_HOUR, 'deg/h'), (units.MICRO_G, 'ug')),
    ('rate random walk (+1/2 at 3 s)', 'rate_random_walk',
     (units.DEG_PER_HOUR / math.sqrt(units.HOUR), 'deg/h/sqrt(h)'),
     (units.MICRO_G / math.sqrt(units.HOUR), 'ug/sqrt(h)')),
)
_RESOLVED = {'white_noise': 'white_noise_resolved',
             'bias_instability': 'bias_instability_resolved',
             'rate_random_walk': 'rate_random_walk_resolved'}


def yaml_float(value: float) -> str:
    """Format a float so that YAML 1.1 (PyYAML) and ROS 2 read it back as a float."""
    text = f'{float(value):.7g}'
    mantissa, e, exponent = text.partition('e')
    if '.' not in mantissa and mantissa.lstrip('-').isdigit():
        mantissa += '.0'  # '1e-05' and '100' are a string and an int to YAML 1.1
    return mantissa + e + exponent


def _worst(axes, *names) -> float:
    return max(max(getattr(axis, name) for name in names) for axis in axes)


def kalibr_imu(noise, topic: str) -> dict:
    """Return the Kalibr ``imu.yaml`` values (SI, continuous time; see the module notes)."""
    return {
        'accelerometer_noise_density': _worst(noise.accel, 'white_noise', 'density_at_sample'),
        'accelerometer_random_walk': _worst(noise.accel, 'rate_random_walk'),
        'gyroscope_noise_density': _worst(noise.gyro, 'white_noise', 'density_at_sample'),
        'gyroscope_random_walk': _worst(noise.gyro, 'rate_random_walk'),
        'rostopic': topic,
        'update_rate': float(noise.rate_hz),
    }


def kalibr_yaml(noise, topic: str) -> str:
    """Return the text of Kalibr's ``imu.yaml``."""
    values = kalibr_imu(noise, topic)
    return '\n'.join([
        '# IMU noise for Kalibr, identified by `insalign characterize` from '
        f'{noise.duration_s:.0f} s at rest.',
        '# Worst axis; densities include what is white at the IMU interval; not inflated.',
        '#Accelerometers',
        f'accelerometer_noise_density: {yaml_float(values["accelerometer_noise_density"])}'
        '  # [m/s^2/sqrt(Hz)] (continuous time)',
        f'accelerometer_random_walk: {yaml_float(values["accelerometer_random_walk"])}'
        '  # [m/s^3/sqrt(Hz)] (bias random walk)',
        '#Gyroscopes',
        f'gyroscope_noise_density: {yaml_float(values["gyroscope_noise_density"])}'
        '  # [rad/s/sqrt(Hz)] (continuous time)',
        f'gyroscope_random_walk: {yaml_float(values["gyroscope_random_walk"])}'
        '  # [rad/s^2/sqrt(Hz)] (bias random walk)',
        f'rostopic: {topic}  # the IMU ROS topic',
        f'update_rate: {yaml_float(values["update_rate"])}  # [Hz] (discretizes the densities)',
        ''])


def fine_alignment_params(noise) -> dict:
    """Return the ``fine_alignment`` parameters the identification gives (option units)."""
    priors = noise_classes.priors(noise.noise_class())
    params = {
        'grade': '',  # explicit figures below, not a grade
        'filter_period_s': float(noise.filter_period_s),
        'accel_vrw_mps_sqrth': _worst(noise.accel, 'white_noise', 'density_at_filter_period')
        / units.MPS_PER_SQRT_HOUR,
        'gyro_arw_dpsh': _worst(noise.gyro, 'white_noise', 'density_at_filter_period')
        / units.DEG_PER_SQRT_HOUR,
        'accel_bias_sigma_ug': priors['accel_bias_sigma_ug'],
        'gyro_bias_sigma_dph': priors['gyro_bias_sigma_dph'],
    }
    unknown = set(params) - set(OPTIONS_BY_NAME)
    if unknown:  # a renamed option must fail here, not in the node
        raise KeyError(f'not fine_alignment parameters: {sorted(unknown)}')
    return params


def params_yaml(noise, bag_name: str) -> str:
    """Return the text of the ``fine_alignment`` parameter file."""
    params = fine_alignment_params(noise)
    noise_class = noise.noise_class()
    lines = [
        f'# fine_alignment noise parameters identified by `insalign characterize` from {bag_name}',
        f'# ({noise.duration_s:.0f} s at rest, {noise.rate_hz:g} Hz). Use:',
        '#   fine_alignment --ros-args --params-file THIS_FILE -p latitude_deg:=LAT',
        '# The white noise is what the filter sees at its period (worst axis). The turn-on bias',
        '# sigmas cannot be identified at rest: they are the assumed priors of the',
        f'# "{noise_class.name}" noise class ({noise_class.source}).',
        '# Override them if the datasheet says otherwise.',
        'fine_alignment:',
        '  ros__parameters:',
    ]
    for name, value in params.items():
        option = OPTIONS_BY_NAME[name]
        unit = f' [{option.unit}]' if option.unit else ''
        lines += textwrap.wrap(f'{option.help}{unit}', 95, initial_indent='    # ',
                               subsequent_indent='    # ')
        text = f"'{value}'" if isinstance(value, str) else yaml_float(value)
        lines.append(f'    {name}: {text}')
    return '\n'.join(lines) + '\n'


def summary(noise) -> dict:
    """Return a JSON-ready summary: per-axis figures (SI), the class and its priors."""
    noise_class = noise.noise_class()
    return {
        'rate_hz': noise.rate_hz, 'duration_s': noise.duration_s, 'samples': noise.samples,
        'filter_period_s': noise.filter_period_s,
        'units': {'gyro': {'white_noise': 'rad/sqrt(s)', 'bias_instability': 'rad/s',
                           'rate_random_walk': 'rad/s/sqrt(s)'},
                  'accel': {'white_noise': 'm/s/sqrt(s)', 'bias_instability': 'm/s^2',
                            'rate_random_walk': 'm/s^2/sqrt(s)'}},
        'gyro': {name: axis.figures() for name, axis in zip(AXES, noise.gyro)},
        'accel': {name: axis.figures() for name, axis in zip(AXES, noise.accel)},
        'noise_class': noise_class.name,
        'assumptions': noise_classes.priors(noise_class),
    }


def _cell(axis, attribute, scale) -> str:
    value = getattr(axis, attribute) / scale
    sigma = getattr(axis, attribute + '_sigma') / scale
    resolved = getattr(axis, _RESOLVED[attribute]) if attribute in _RESOLVED else True
    if not math.isfinite(value):
        return f'{"-":>21}'
    if not resolved:
        return f'{"< " + format(value, ".3g"):>12} (bound)'
    return f'{value:10.4g} +-{sigma:<8.2g}'


def format_table(noise) -> str:
    """Return the per-axis figures with their 1-sigma, in datasheet units."""
    lines = []
    for sensor, axes, column in (('gyro', noise.gyro, 2), ('accel', noise.accel, 3)):
        lines.append(f'{sensor:31s}' + ''.join(f'{axis:>22s}' for axis in AXES))
        for label, attribute, *scales in _ROWS:
            scale, unit = scales[column - 2]
            lines.append(f'  {label:29s}' + ''.join(
                f' {_cell(axis, attribute, scale)}' for axis in axes) + f'  {unit}')
    noise_class = noise.noise_class()
    priors = noise_classes.priors(noise_class)
    lines.append(f'noise class  {noise_class.name} (nearest in gyro white noise; '
                 f'{noise_class.source})')
    lines.append(f'assumed turn-on biases (not identifiable at rest): gyro '
                 f'{priors["gyro_bias_sigma_dph"]:g} deg/h, accel '
                 f'{priors["accel_bias_sigma_ug"]:g} ug (1-sigma)')
    return '\n'.join(lines)
