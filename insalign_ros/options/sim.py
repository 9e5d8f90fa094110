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
The options of the IMU simulator: one definition shared by ``insalign sim`` and ``imu_sim``.

Every option is declared once in :data:`OPTIONS`, with its unit in its name. The CLI derives
its flags from it (``latitude_deg`` -> ``--latitude-deg``), the node its ROS parameters (same
snake_case names, descriptors with the unit, ranges and read-only flags), and
:class:`SimConfig` turns the values into the core's SI objects (:class:`~insalign_ros.core.
imu_sim.Site`, :class:`~insalign_ros.core.nav.imu_errors.ImuErrorSpec`, :class:`~insalign_ros.
core.imu_sim.Disturbances`). This module is ROS-free.
"""

import dataclasses
import json
import re

import numpy as np

from insalign_ros.core.nav import frames, imu_errors, units
from insalign_ros.core.sim import motion_profile, presets
from insalign_ros.core.sim.imu_sim import Disturbances, Site, StaticImuSimulator
from insalign_ros.core.sim.real_imu import RealImuSimulator
from insalign_ros.options import ConfigError, Option  # noqa: F401 (re-exported)

DEFAULT_START_TIME_S = 1_700_000_000.0
"""Default stamp of the first sample [s since the Unix epoch]: fixed, so bags are repeatable."""


_BIG = 1e9

OPTIONS = (
    # Record and timing.
    Option('duration_s', float, 600.0, 's', 'length of the simulated record (node: 0 = forever)',
           0.0, 1e7, cli_aliases=('--duration',), node_default=0.0),
    Option('rate_hz', float, 100.0, 'Hz', 'IMU sample rate', 0.0, 1e4, exclusive_minimum=True,
           live=True, cli_aliases=('--rate',)),
    Option('start_time_s', float, DEFAULT_START_TIME_S, 's',
           'stamp of the first sample, seconds since the Unix epoch (node: with publish_clock)',
           0.0, 2.1e9),
    # Truth.
    Option('roll_deg', float, 0.0, 'deg', 'true roll, right side down positive', -180.0, 180.0,
           live=True),
    Option('pitch_deg', float, 0.0, 'deg', 'true pitch, nose up positive', -90.0, 90.0,
           exclusive_minimum=True, exclusive_maximum=True, live=True),
    Option('heading_deg', float, 0.0, 'deg', 'true heading of the body x axis, clockwise from '
           'true north', -360.0, 360.0, live=True),
    Option('latitude_deg', float, 45.0, 'deg', 'geodetic latitude, north positive', -90.0, 90.0,
           live=True),
    Option('longitude_deg', float, 0.0, 'deg', 'longitude, east positive', -180.0, 180.0,
           live=True),
    Option('height_m', float, 0.0, 'm', 'height above the WGS-84 ellipsoid', -1e4, 1e5,
           exclusive_minimum=True, exclusive_maximum=True, live=True),
    # Sensor.
    Option('grade', str, 'paper', '', 'sensor grade: ' + ', '.join(sorted(imu_errors.GRADES))),
    Option('preset', str, '', '', 'a real part instead of a grade: ' + ', '.join(sorted(
        presets.PRESETS)) + ' (its datasheet figures and real errors: gyro offsets, scale '
        'errors, warm-up, engine lines, LSB steps, time-tag jitter; the figure options '
        'override its figures); empty = the grade', unset_means=''),
    Option('seed', int, 0, '', 'seed of the random errors (same seed, same data)', 0, 2 ** 32 - 1),
    Option('accel_bias_ug', float, None, 'ug', 'accelerometer turn-on bias, 1-sigma per axis',
           0.0, _BIG),
    Option('accel_vrw_mps_sqrth', float, None, 'm/s/sqrt(h)', 'velocity random walk', 0.0, _BIG),
    Option('gyro_bias_dph', float, None, 'deg/h', 'gyro turn-on bias, 1-sigma per axis', 0.0,
           _BIG),
    Option('gyro_arw_dpsh', float, None, 'deg/sqrt(h)', 'angle random walk', 0.0, _BIG),
    Option('accel_bias_instability_ug', float, None, 'ug',
           'accelerometer Gauss-Markov bias instability, steady-state 1-sigma', 0.0, _BIG),
    Option('gyro_bias_instability_dph', float, None, 'deg/h',
           'gyro Gauss-Markov bias instability, steady-state 1-sigma', 0.0, _BIG),
    Option('bias_correlation_time_s', float, None, 's',
           'correlation time of the Gauss-Markov biases', 0.0, _BIG, exclusive_minimum=True),
    # Disturbances (all off by default).
    Option('sway_roll_deg', float, 0.0, 'deg', 'wave/wind sway amplitude in roll', 0.0, 90.0,
           live=True),
    Option('sway_pitch_deg', float, 0.0, 'deg', 'wave/wind sway amplitude in pitch', 0.0, 45.0,
           live=True),
    Option('sway_heading_deg', float, 0.0, 'deg', 'wave/wind sway amplitude in heading', 0.0,
           180.0, live=True),
    Option('sway_hz', float, 0.1, 'Hz', 'sway frequency', 0.0, 1e3, exclusive_minimum=True,
           live=True),
    Option('vibration_hz', float, 25.0, 'Hz', 'engine vibration frequency', 0.0, 1e5,
           exclusive_minimum=True, live=True),
    Option('vibration_accel_mps2', float, 0.0, 'm/s^2',
           'sinusoidal engine vibration amplitude of specific force, every axis', 0.0, 1e3,
           live=True),
    Option('vibration_angular_deg', float, 0.0, 'deg',
           'sinusoidal engine vibration amplitude of attitude, every axis', 0.0, 10.0, live=True),
    Option('vibration_accel_random_mps2', float, 0.0, 'm/s^2',
           'random engine vibration of specific force, 1-sigma per sample', 0.0, 1e3, live=True),
    Option('vibration_gyro_random_dps', float, 0.0, 'deg/s',
           'random engine vibration of angular rate, 1-sigma per sample', 0.0, 1e3, live=True),
    # Motion (off by default).
    Option('motion', str, '', '',
           'motion scenario: a YAML file (*.yaml, a list of segments), or segments '
           '"kind,at=S,duration_s=S,name=value;..." with kinds rest, knock (accel_mps2, '
           'yaw_deg, axis), turn (angle_deg), drive (accel_mps2, turn_deg), shake (accel_mps2, '
           'accel_hz, axis, yaw_deg, yaw_hz); empty = at rest'),
    # Output.
    Option('frame_id', str, 'imu_link', '', 'header.frame_id of the IMU messages (FLU)',
           live=True),
    Option('topic', str, '/imu/data_raw', '', 'topic of the sensor_msgs/Imu messages',
           where='cli'),
    # Node only.
    Option('time_scale', float, 1.0, '', 'simulated seconds per wall-clock second (1 = real '
           'time)', 0.0, 1e3, exclusive_minimum=True, live=True, where='node'),
    Option('publish_clock', bool, False, '', 'publish rosgraph_msgs/Clock on /clock; stamps then '
           'run from start_time_s', where='node'),
    Option('publish_truth', bool, True, '', 'publish the ground truth on imu/truth/*',
           where='node'),
)
"""Every option of the simulator, in --help order."""

OPTIONS_BY_NAME = {option.name: option for option in OPTIONS}

# Sensor-figure overrides: option -> (ImuErrorSpec field, SI value of one option unit).
FIGURE_OVERRIDES = {
    'accel_bias_ug': ('accel_bias_sd', units.MICRO_G),
    'accel_vrw_mps_sqrth': ('accel_vrw', units.MPS_PER_SQRT_HOUR),
    'gyro_bias_dph': ('gyro_bias_sd', units.DEG_PER_HOUR),
    'gyro_arw_dpsh': ('gyro_arw', units.DEG_PER_SQRT_HOUR),
    'accel_bias_instability_ug': ('accel_bias_instability', units.MICRO_G),
    'gyro_bias_instability_dph': ('gyro_bias_instability', units.DEG_PER_HOUR),
    'bias_correlation_time_s': ('bias_correlation_time_s', 1.0),
}

DISTURBANCE_OPTIONS = ('sway_roll_deg', 'sway_pitch_deg', 'sway_heading_deg', 'sway_hz',
                       'vibration_hz', 'vibration_accel_mps2', 'vibration_angular_deg',
                       'vibration_accel_random_mps2', 'vibration_gyro_random_dps')

_NAME_RE = re.compile(r'^~?/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$')


class _OptionDefault:
    """Sentinel of a :class:`SimConfig` field left out: the option's default for the target."""

    def __repr__(self):
        return '<option default>'


OPTION_DEFAULT = _OptionDefault()


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """
    Values of the simulator options (in the options' units), checked one by one.

    Build it with ``SimConfig(target, **values)`` where ``target`` is 'cli' or 'node' (which
    options exist and their defaults); a field left out takes its option's default, a field of
    the other target stays None. Construction checks every value against its :class:`Option`;
    :meth:`validate` also checks the combination by building the core objects. Both raise
    :class:`ConfigError`. One field per entry of :data:`OPTIONS`, same name and order.
    """

    target: str = 'cli'
    duration_s: float = OPTION_DEFAULT
    rate_hz: float = OPTION_DEFAULT
    start_time_s: float = OPTION_DEFAULT
    roll_deg: float = OPTION_DEFAULT
    pitch_deg: float = OPTION_DEFAULT
    heading_deg: float = OPTION_DEFAULT
    latitude_deg: float = OPTION_DEFAULT
    longitude_deg: float = OPTION_DEFAULT
    height_m: float = OPTION_DEFAULT
    grade: str = OPTION_DEFAULT
    preset: str = OPTION_DEFAULT
    seed: int = OPTION_DEFAULT
    accel_bias_ug: float | None = OPTION_DEFAULT
    accel_vrw_mps_sqrth: float | None = OPTION_DEFAULT
    gyro_bias_dph: float | None = OPTION_DEFAULT
    gyro_arw_dpsh: float | None = OPTION_DEFAULT
    accel_bias_instability_ug: float | None = OPTION_DEFAULT
    gyro_bias_instability_dph: float | None = OPTION_DEFAULT
    bias_correlation_time_s: float | None = OPTION_DEFAULT
    sway_roll_deg: float = OPTION_DEFAULT
    sway_pitch_deg: float = OPTION_DEFAULT
    sway_heading_deg: float = OPTION_DEFAULT
    sway_hz: float = OPTION_DEFAULT
    vibration_hz: float = OPTION_DEFAULT
    vibration_accel_mps2: float = OPTION_DEFAULT
    vibration_angular_deg: float = OPTION_DEFAULT
    vibration_accel_random_mps2: float = OPTION_DEFAULT
    vibration_gyro_random_dps: float = OPTION_DEFAULT
    motion: str = OPTION_DEFAULT
    frame_id: str = OPTION_DEFAULT
    topic: str | None = OPTION_DEFAULT
    """CLI only (None in a node config)."""
    time_scale: float | None = OPTION_DEFAULT
    """Node only, like ``publish_clock`` and ``publish_truth`` (None in a CLI config)."""
    publish_clock: bool | None = OPTION_DEFAULT
    publish_truth: bool | None = OPTION_DEFAULT

    def __post_init__(self):
        if self.target not in ('cli', 'node'):
            raise ValueError(f"`target` must be 'cli' or 'node', got {self.target!r}")
        own = {o.name for o in self._options()}
        unknown = sorted(o.name for o in OPTIONS if o.name not in own
                         and getattr(self, o.name) not in (OPTION_DEFAULT, None))
        if unknown:
            raise ConfigError(None, f'unknown {self.target} option(s): {unknown}')
        for option in OPTIONS:  # frozen: fill in through object.__setattr__
            value = getattr(self, option.name)
            if option.name not in own:
                value = None
            elif value is OPTION_DEFAULT:
                value = option.check(option.default_for(self.target))
            else:
                value = option.check(value)
            object.__setattr__(self, option.name, value)
        self._check_strings()

    def _options(self):
        return [o for o in OPTIONS if (o.in_cli if self.target == 'cli' else o.in_node)]

    def _check_strings(self):
        if self.grade not in imu_errors.GRADES:
            raise ConfigError(OPTIONS_BY_NAME['grade'], f'must be one of '
                              f'{sorted(imu_errors.GRADES)}, got {self.grade!r}')
        if self.preset and self.preset not in presets.PRESETS:
            raise ConfigError(OPTIONS_BY_NAME['preset'], f'must be empty or one of '
                              f'{sorted(presets.PRESETS)}, got {self.preset!r}')
        frame_id = self.frame_id
        if not frame_id or any(c.isspace() for c in frame_id):
            raise ConfigError(OPTIONS_BY_NAME['frame_id'],
                              f'must be a non-empty name without spaces, got {frame_id!r}')
        topic = self.topic
        if topic is not None and not _NAME_RE.match(topic):
            raise ConfigError(OPTIONS_BY_NAME['topic'], f'is not a valid ROS topic name: '
                                                        f'{topic!r}')

    def as_dict(self) -> dict:
        """All option values of the target, by name (None for figures taken from the grade)."""
        return {o.name: getattr(self, o.name) for o in self._options()}

    def replace(self, **changes) -> 'SimConfig':
        """Return a copy with some values changed (checked like the constructor)."""
        return dataclasses.replace(self, **changes)

    def validate(self) -> 'SimConfig':
        """Check the combination by building the core objects; return self."""
        for build in (self.site, self.spec, self.disturbances, self.motion_profile):
            try:
                build()
            except ConfigError:
                raise
            except ValueError as err:
                raise ConfigError(None, str(err)) from None
        return self

    # ------------------------------------------------------------ core objects (SI)
    def site(self) -> Site:
        """Return the core Site (radians, metres), validated."""
        return Site(self.latitude_deg * units.DEG, self.longitude_deg * units.DEG,
                    self.height_m).validate()

    def rph_rad(self) -> np.ndarray:
        """Return the true mean roll, pitch, heading [rad], shape (3,)."""
        return np.array([self.roll_deg, self.pitch_deg, self.heading_deg]) * units.DEG

    def spec(self) -> imu_errors.ImuErrorSpec:
        """Return the grade's error figures with every given override applied (SI), validated."""
        overrides = {field: getattr(self, name) * scale
                     for name, (field, scale) in FIGURE_OVERRIDES.items()
                     if getattr(self, name) is not None}
        base = presets.preset(self.preset)[0] if self.preset else imu_errors.grade(self.grade)
        return dataclasses.replace(base, **overrides).validate()

    def error_figures(self) -> dict:
        """Return the resolved error figures in the options' units, keyed by option name."""
        spec = self.spec()
        # Rounded to 12 digits so that 0.06 reads 0.06, not 0.060000000000000005.
        return {name: float(f'{getattr(spec, field) / scale:.12g}')
                for name, (field, scale) in FIGURE_OVERRIDES.items()}

    def disturbances(self) -> Disturbances:
        """Return the core Disturbances (SI), validated (a preset's rocking included)."""
        rocking = {}
        if self.preset:  # a parked vehicle's rocking, seeded with the seed
            environment = presets.disturbances(self.preset, self.seed)
            rocking = {name: getattr(environment, name)
                       for name in ('rocking_sd_rad', 'rocking_band_hz', 'rocking_seed')}
        return Disturbances(
            sway_amplitude_rad=tuple(units.DEG * np.array(
                [self.sway_roll_deg, self.sway_pitch_deg, self.sway_heading_deg])),
            sway_frequency_hz=self.sway_hz,
            vibration_frequency_hz=self.vibration_hz,
            vibration_accel_amplitude_mps2=self.vibration_accel_mps2,
            vibration_angular_amplitude_rad=self.vibration_angular_deg * units.DEG,
            vibration_accel_random_sd_mps2=self.vibration_accel_random_mps2,
            vibration_gyro_random_sd_radps=self.vibration_gyro_random_dps * units.DEG,
            **rocking).validate()

    def motion_profile(self) -> motion_profile.MotionProfile | None:
        """Return the motion scenario of ``motion`` (None when empty)."""
        text = (self.motion or '').strip()
        if not text:
            return None
        try:
            if text.endswith(('.yaml', '.yml')):
                segments = motion_profile.load_scenario(text)
            else:
                segments = [motion_profile.parse_segment(part)
                            for part in text.split(';') if part.strip()]
            return motion_profile.MotionProfile(segments)
        except OSError as err:
            raise ConfigError(OPTIONS_BY_NAME['motion'], f'cannot read {text}: {err}') from None
        except ValueError as err:
            raise ConfigError(OPTIONS_BY_NAME['motion'], str(err)) from None

    @property
    def sensor_name(self) -> str:
        """Return what is simulated, for people: 'grade paper' or 'preset xsens-dot'."""
        return f'preset {self.preset}' if self.preset else f'grade {self.grade}'

    def simulator(self, runs: int | None = None) -> StaticImuSimulator | RealImuSimulator:
        """Return a streaming simulator seeded with ``seed`` (a preset's: one run)."""
        self.validate()
        simulator = StaticImuSimulator(self.site(), self.rph_rad(), self.rate_hz, self.spec(),
                                       np.random.default_rng(self.seed), self.disturbances(),
                                       runs, self.motion_profile())
        if not self.preset:
            return simulator
        # The real errors draw from a stream of their own: the grade's draws are the same
        # with and without them.
        return RealImuSimulator(simulator, presets.preset(self.preset)[1],
                                np.random.SeedSequence([self.seed, 1]))

    @property
    def start_time_ns(self) -> int:
        """Stamp of the first sample [ns since the Unix epoch]."""
        return int(round(self.start_time_s * 1e9))

    def stamps_ns(self, first_index: int, n: int, origin_ns: int | None = None) -> np.ndarray:
        """
        Return the stamps [ns] of samples first_index .. first_index + n - 1, int64 (n,).

        ``origin_ns`` is the stamp of sample 0 (default ``start_time_ns``). Each stamp is
        rounded on its own, so no error accumulates at rates that do not divide 1e9.
        """
        origin = self.start_time_ns if origin_ns is None else int(origin_ns)
        k = np.arange(first_index, first_index + n, dtype=np.int64)
        if 1e9 % self.rate_hz == 0:
            return origin + k * np.int64(1e9 // self.rate_hz)
        return origin + np.round(k * (1e9 / self.rate_hz)).astype(np.int64)

    # ------------------------------------------------------------ truth record
    def truth_config(self, simulator: StaticImuSimulator | None = None) -> dict:
        """
        Everything needed to score a result, JSON-ready (the /imu/truth/config payload).

        With ``simulator``, the drawn turn-on biases are included (FLU, SI).
        """
        spec = self.spec()
        truth = {
            'format': 'insalign_ros imu_sim truth 1',
            'conventions': (
                'attitude: aerospace roll/pitch/heading of the FRD body in NED, heading '
                'clockwise from true north, pitch nose-up, roll right-side-down [deg]; '
                'IMU and truth topics: REP-103/145, FLU body, ENU world, SI units'),
            'site': {'latitude_deg': self.latitude_deg, 'longitude_deg': self.longitude_deg,
                     'height_m': self.height_m},
            'attitude': {'roll_deg': self.roll_deg, 'pitch_deg': self.pitch_deg,
                         'heading_deg': self.heading_deg},
            'grade': self.grade,
            'errors': self.error_figures(),
            'errors_si': dataclasses.asdict(spec),
            'noise_per_sample': {'accel_sd_mps2': spec.accel_noise_sd(self.rate_hz),
                                 'gyro_sd_radps': spec.gyro_noise_sd(self.rate_hz)},
            'disturbances': {name: getattr(self, name) for name in DISTURBANCE_OPTIONS},
            'seed': self.seed,
            'rate_hz': self.rate_hz,
            'duration_s': self.duration_s,
            'start_time_s': self.start_time_s,
            'frame_id': self.frame_id,
            'options': self.as_dict(),
        }
        if self.motion_profile() is not None:
            truth['motion_intervals_s'] = self.motion_profile().motion_intervals()
        else:  # the static truth record stays as it was before motion existed
            del truth['options']['motion']
        if self.preset:
            truth['preset'] = self.preset
        else:  # ... and before presets existed
            truth['options'].pop('preset', None)
        if simulator is not None:
            truth['turn_on_bias_flu'] = {
                'accel_mps2': frames.flu_from_frd(simulator.accel_turn_on_bias_b).tolist(),
                'gyro_radps': frames.flu_from_frd(simulator.gyro_turn_on_bias_b).tolist()}
            if isinstance(simulator, RealImuSimulator):
                truth['real_errors'] = simulator.model.drawn()
        return truth

    def truth_json(self, simulator: StaticImuSimulator | None = None) -> str:
        """:meth:`truth_config` as deterministic JSON (sorted keys)."""
        return json.dumps(self.truth_config(simulator), sort_keys=True)


def add_arguments(parser) -> None:
    """Add one argparse flag per CLI option of :data:`OPTIONS`; a flag left out is the default."""
    for option in OPTIONS:
        if option.in_cli:
            option.add_argument(parser)


def config_from_args(args) -> SimConfig:
    """Build SimConfig('cli') from an argparse namespace filled by :func:`add_arguments`."""
    return SimConfig('cli', **{o.name: getattr(args, o.name) for o in OPTIONS if o.in_cli})


TRUTH_RATE_HZ = 1.0
"""Rate of the truth orientation and bias messages [Hz of simulated time]."""

TRUTH_TYPES = {
    'orientation': 'geometry_msgs/msg/QuaternionStamped',
    'accel_bias': 'geometry_msgs/msg/Vector3Stamped',
    'gyro_bias': 'geometry_msgs/msg/Vector3Stamped',
    'config': 'std_msgs/msg/String',
}
"""Truth topic suffix -> message type."""


def truth_topics(imu_topic: str) -> dict:
    """
    Truth topic names in the namespace of an IMU topic, by :data:`TRUTH_TYPES` key.

    ``'/imu/data_raw'`` gives ``'/imu/truth/orientation'`` etc.; a relative IMU topic gives
    relative names (``'imu/truth/orientation'``).
    """
    namespace = imu_topic.rsplit('/', 1)[0] if '/' in imu_topic else ''
    return {key: f'{namespace}/truth/{key}' if namespace else f'truth/{key}'
            for key in TRUTH_TYPES}


def truth_sample_mask(t_s, rate_hz: float, truth_rate_hz: float = TRUTH_RATE_HZ) -> np.ndarray:
    """
    Return True for the first sample at or after each whole truth period, bool shape (n,).

    ``t_s`` [s since the start of the simulation], shape (n,), sampled at ``rate_hz``.
    """
    t_s = np.asarray(t_s, dtype=float)
    eps = 1e-6 / rate_hz
    return np.floor((t_s + eps) * truth_rate_hz) > np.floor((t_s - 1.0 / rate_hz + eps)
                                                            * truth_rate_hz)
