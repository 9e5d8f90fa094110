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
``imu_sim``: publish a simulated static IMU live (REP-145, ``imu/data_raw``).

A thin translator: ROS parameters -> :class:`insalign_ros.options.sim.SimConfig` -> the core's
:class:`~insalign_ros.core.sim.imu_sim.StaticImuSimulator` -> :mod:`insalign_ros.messages.imu` ->
publishers. Parameters are the ``insalign sim`` options in snake_case (one definition, in
:data:`insalign_ros.options.sim.OPTIONS`), plus ``time_scale``, ``publish_clock`` and
``publish_truth``.

Topics (relative names, remappable):

- ``imu/data_raw`` (sensor_msgs/Imu, ``qos_profile_sensor_data``);
- ``imu/truth/orientation`` (geometry_msgs/QuaternionStamped), ``imu/truth/accel_bias``,
  ``imu/truth/gyro_bias`` (geometry_msgs/Vector3Stamped) at 1 Hz of simulated time, and
  ``imu/truth/config`` (std_msgs/String JSON, transient-local), if ``publish_truth``;
- ``/clock`` (rosgraph_msgs/Clock), if ``publish_clock``.

Stamps are simulated time: from ``start_time_s`` with ``publish_clock``, otherwise from the
node's clock at start-up. ``time_scale`` > 1 runs faster than real time (several samples per
timer tick); use it with ``publish_clock`` so that stamps and /clock agree.
"""

import math
import re
import sys
import time

from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from insalign_ros.core.nav import frames
from insalign_ros.messages import imu as messages
from insalign_ros.node.support import run_node, StartupError
from insalign_ros.options import sim as sim_config
from insalign_ros.options.sim import ConfigError, OPTIONS, SimConfig

NODE_NAME = 'imu_sim'
IMU_TOPIC = 'imu/data_raw'
MIN_TICK_S = 0.005
"""Shortest timer period [s]; faster sample rates publish several samples per tick."""
MAX_TICK_S = 0.05
MAX_SAMPLES_PER_TICK = 20_000

_PARAMETER_TYPES = {float: Parameter.Type.DOUBLE, int: Parameter.Type.INTEGER,
                    str: Parameter.Type.STRING, bool: Parameter.Type.BOOL}
_NODE_OPTIONS = [option for option in OPTIONS if option.in_node]


def descriptor(option: sim_config.Option) -> ParameterDescriptor:
    """Return the ParameterDescriptor of an option: description with unit, range, read-only."""
    desc = ParameterDescriptor(description=option.describe(), read_only=not option.live)
    if option.minimum is not None:
        desc.additional_constraints = f'within {option.range_text()}'
        if option.kind is float:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(option.minimum), to_value=float(option.maximum), step=0.0)]
        elif option.kind is int:
            desc.integer_range = [IntegerRange(
                from_value=int(option.minimum), to_value=int(option.maximum), step=1)]
    return desc


class ImuSimNode(Node):
    """Publish simulated IMU samples at ``rate_hz`` x ``time_scale`` per wall-clock second."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._config = self._declare_parameters()
            self._simulator = self._config.simulator()
        except (ConfigError, ParameterException) as err:
            self.get_logger().error(f'invalid parameters, not starting: {_reason(err)}')
            self.destroy_node()
            raise StartupError(str(err)) from None
        self.done = Future()
        """Completed when ``duration_s`` of simulated time has been published."""
        self._imu_pub = self.create_publisher(Imu, IMU_TOPIC, qos_profile_sensor_data)
        self._truth_pubs = {}
        if self._config.publish_truth:
            topics = sim_config.truth_topics(IMU_TOPIC)
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._truth_pubs = {
                'orientation': self.create_publisher(
                    QuaternionStamped, topics['orientation'], 10),
                'accel_bias': self.create_publisher(
                    Vector3Stamped, topics['accel_bias'], 10),
                'gyro_bias': self.create_publisher(
                    Vector3Stamped, topics['gyro_bias'], 10),
                'config': self.create_publisher(String, topics['config'], latched)}
        self._clock_pub = (self.create_publisher(Clock, '/clock', 10)
                           if self._config.publish_clock else None)
        self._origin_ns = (self._config.start_time_ns if self._config.publish_clock
                           else self.get_clock().now().nanoseconds)
        self._seg_wall0 = time.monotonic()
        self._seg_sim0 = 0.0
        self._timer = None
        self._restart_timer()
        self._publish_config()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._post_set_parameters)
        c = self._config
        self.get_logger().info(
            f'publishing {self.resolve_topic_name(IMU_TOPIC)} at {c.rate_hz:g} Hz x time_scale '
            f'{c.time_scale:g} ({c.sensor_name}, seed {c.seed}); truth roll {c.roll_deg:g}, '
            f'pitch {c.pitch_deg:g}, heading {c.heading_deg:g} deg at latitude '
            f'{c.latitude_deg:g} deg; duration '
            f'{"unlimited" if c.duration_s == 0 else f"{c.duration_s:g} s"}'
            f'{"; /clock from start_time_s" if c.publish_clock else ""}')

    # ------------------------------------------------------------------ parameters
    def _declare_parameters(self) -> SimConfig:
        values = {}
        for option in _NODE_OPTIONS:
            default = option.default_for('node')
            value = default if default is not None else _PARAMETER_TYPES[option.kind]
            try:
                parameter = self.declare_parameter(option.name, value, descriptor(option))
            except ParameterException as err:
                raise ConfigError(None, f'`{option.name}`: {_reason(err)}') from None
            values[option.name] = parameter.value
        return SimConfig('node', **values).validate()

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """Reject a change unless the whole resulting configuration is valid."""
        try:
            self._candidate(parameters)
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _candidate(self, parameters) -> SimConfig:
        changes = {p.name: p.value for p in parameters if p.name in self._config.as_dict()}
        return self._config.replace(**changes).validate()

    def _post_set_parameters(self, parameters) -> None:
        """Apply an accepted change from the next sample on (time and errors continue)."""
        old = self._config
        new = self._candidate(parameters)
        sim_now = self._sim_time_now()
        self._config = new
        self._simulator.reconfigure(site=new.site(), rph_rad=new.rph_rad(),
                                    disturbances=new.disturbances(), rate_hz=new.rate_hz)
        if (new.rate_hz, new.time_scale) != (old.rate_hz, old.time_scale):
            self._seg_sim0, self._seg_wall0 = sim_now, time.monotonic()
            self._restart_timer()
        self._publish_config()
        changed = ', '.join(f'{p.name}={p.value}' for p in parameters)
        self.get_logger().info(f'parameters changed: {changed}')

    # ------------------------------------------------------------------ publishing
    def _sim_time_now(self) -> float:
        """Return the simulated time due now [s since the start of the simulation]."""
        return self._seg_sim0 + (time.monotonic() - self._seg_wall0) * self._config.time_scale

    def _restart_timer(self):
        if self._timer is not None:
            self.destroy_timer(self._timer)
        samples_per_s = self._config.rate_hz * self._config.time_scale
        period = min(max(1.0 / samples_per_s, MIN_TICK_S), MAX_TICK_S)
        self._timer = self.create_timer(period, self._tick)

    def _tick(self):
        try:
            self._publish_due()
        except Exception:  # noqa: B902 - re-raised unless the context is being shut down
            if self.context.ok():
                raise
            # SIGINT/SIGTERM shut the context down while this callback was publishing
            # ("publisher's context is invalid"): that is a normal stop, not an error.

    def _publish_due(self):
        """Publish every sample due by now (several per tick when faster than one per tick)."""
        if self.done.done():
            return
        c, sim = self._config, self._simulator
        sim_now = self._sim_time_now()
        n = math.floor((sim_now - sim.t_next_s) * sim.rate_hz + 1e-9) + 1
        if c.duration_s > 0.0:
            n = min(n, math.ceil((c.duration_s - sim.t_next_s) * sim.rate_hz - 1e-9))
        if n > MAX_SAMPLES_PER_TICK:
            self.get_logger().warn(
                f'falling behind: {n} samples due in one tick; publishing '
                f'{MAX_SAMPLES_PER_TICK} (lower rate_hz or time_scale)', throttle_duration_sec=5.0)
        n = max(0, min(n, MAX_SAMPLES_PER_TICK))
        if self._clock_pub is not None:
            self._clock_pub.publish(messages.clock_msg(self._stamp_ns(sim_now)))
        if n:
            self._publish_block(sim.next_block(n))
        if c.duration_s > 0.0 and sim.t_next_s >= c.duration_s - 1e-9:
            self.get_logger().info(
                f'duration_s = {c.duration_s:g} s of simulated time published '
                f'({sim.samples_done} samples); stopping')
            self.done.set_result(sim.samples_done)

    def _stamp_ns(self, t_s: float) -> int:
        return self._origin_ns + int(round(t_s * 1e9))

    def _publish_block(self, block):
        c = self._config
        stamps = [self._stamp_ns(t) for t in block.t_s.tolist()]
        if block.stamp_offset_s is not None:  # a preset's time-tag jitter
            stamps = [s + int(round(j * 1e9)) for s, j in zip(stamps, block.stamp_offset_s)]
        for msg in messages.imu_msgs(stamps, c.frame_id, block.f_b, block.omega_ib_b,
                                     block.accel_noise_sd, block.gyro_noise_sd):
            self._imu_pub.publish(msg)
        if not self._truth_pubs:
            return
        for i in sim_config.truth_sample_mask(block.t_s, block.rate_hz).nonzero()[0]:
            stamp = stamps[i]
            rot_nb = frames.rot_nb_from_rph(*block.rph_true[i])
            self._truth_pubs['orientation'].publish(
                messages.orientation_msg(stamp, c.frame_id, rot_nb))
            self._truth_pubs['accel_bias'].publish(
                messages.body_vector_msg(stamp, c.frame_id, block.accel_bias_b[i]))
            self._truth_pubs['gyro_bias'].publish(
                messages.body_vector_msg(stamp, c.frame_id, block.gyro_bias_b[i]))

    def _publish_config(self):
        if self._truth_pubs:
            self._truth_pubs['config'].publish(
                messages.string_msg(self._config.truth_json(self._simulator)))


def _reason(err: Exception) -> str:
    """Return the useful part of an rclpy parameter exception (or any error) as one line."""
    text = str(err)
    match = re.search(r'Reason: (.*): [\w.]+$', text, re.S)
    return (match.group(1) if match else text).replace('\n', ' ')


def main(args=None) -> int:
    """Run the node until duration_s elapses, SIGINT or SIGTERM; returns the exit code."""
    return run_node(args, ImuSimNode,
                    lambda node: rclpy.spin_until_future_complete(node, node.done))


if __name__ == '__main__':
    sys.exit(main())
