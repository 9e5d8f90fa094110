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
``fine_alignment``: static INS fine alignment of a live IMU (a thin translator).

Messages -> :mod:`insalign_ros.messages.imu_wire` ->
:class:`~insalign_ros.node.live_alignment.LiveAlignment` (the core aligner ``insalign align``
runs, fed the message stamps) -> messages. Parameters:
:mod:`insalign_ros.node.params` (``config/fine_alignment.yaml``); without ``latitude_deg`` the
site is the first valid ``fix`` (:mod:`insalign_ros.node.fix_input`).

- Subscribes ``imu/data_raw`` (sensor_msgs/Imu, sensor-data QoS, depth 100, ``qos_overrides``)
  and ``heading`` (geometry_msgs/PoseWithCovarianceStamped: yaw of the orientation in ENU,
  variance ``covariance[35]`` > 0) and ``fix`` (sensor_msgs/NavSatFix, sensor-data QoS: the
  site when ``latitude_deg`` is not set, else a check of it).
- Publishes, reliable: ``imu/data`` (sensor_msgs/Imu: every accepted sample from the first
  fine-alignment filter step on, nothing before; depth 10, ``qos_overrides``), ``~/status``
  (insalign_interfaces/AlignmentStatus at the filter rate, and at 1 Hz before fine alignment;
  transient-local, depth 1), ``/diagnostics`` (1 Hz of wall time, stamped with the node clock)
  and, if ``publish_tf``, ``/tf`` at the filter rate.
- Services ``~/set_heading`` (insalign_interfaces/SetHeading), ``~/clear_heading`` and
  ``~/reset`` (std_srvs/Trigger).
- Input reactions: undecodable, non-finite, zero-stamped, implausible, duplicate and out-of-order
  samples are dropped; a gap restarts the filter intervals; a backward jump (looping bag) and a
  frame_id change restart the alignment with a warning. All are counted in /diagnostics, and an
  unexpected error in a callback is logged (throttled) and counted: the node keeps running.
"""

import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped
from insalign_interfaces.msg import AlignmentStatus
from insalign_interfaces.srv import SetHeading
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import Imu, NavSatFix
from std_srvs.srv import Trigger

from insalign_ros.messages import diagnostics
from insalign_ros.messages import imu as messages
from insalign_ros.messages import imu_wire
from insalign_ros.messages import status as alignment_msgs
from insalign_ros.node import params as node_params
from insalign_ros.node import recorder
from insalign_ros.node import support as node_support
from insalign_ros.node.fix_input import FixInput
from insalign_ros.node.live_alignment import heading_from_pose, LiveAlignment
from insalign_ros.node.support import StartupError
from insalign_ros.options import ConfigError

NODE_NAME = 'fine_alignment'
IMU_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)
STATUS_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
THROTTLE_S = 5.0


class FineAlignmentNode(Node):
    """Align the IMU on ``imu/data_raw``; publish ``imu/data``, status and diagnostics."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.stop_requested = False
        """Set when a signal interrupted a callback: main() then stops as after spin()."""
        try:
            values = node_params.declare(self)
            self._fix = FixInput(values)  # no latitude_deg: the site of the first valid fix
            self._settings = node_params.check(self._fix.start_values(values))
        except (ConfigError, ParameterException) as err:
            self.get_logger().error(f'invalid parameters, not starting: {err}')
            self.destroy_node()
            raise StartupError(str(err)) from None
        s = self._settings
        self._live = LiveAlignment(s.config, s.world_frame)
        self._monitor = diagnostics.InputMonitor()
        self._frame_id = self._encoder = self._last_stamp_ns = self._last_phase = None
        self._tf = None
        overrides = QoSOverridingOptions.with_default_policies()
        self._imu_sub = self.create_subscription(Imu, 'imu/data_raw', self._on_imu, IMU_QOS,
                                                 qos_overriding_options=overrides, raw=True)
        self._heading_sub = self.create_subscription(
            PoseWithCovarianceStamped, 'heading', self._on_heading, qos_profile_sensor_data)
        self._fix_sub = self.create_subscription(NavSatFix, 'fix', self._on_fix,
                                                 qos_profile_sensor_data)
        self._fix.topic = self._fix_sub.topic_name
        self._imu_pub = self.create_publisher(Imu, 'imu/data', 10,
                                              qos_overriding_options=overrides)
        self._status_pub = self.create_publisher(AlignmentStatus, '~/status', STATUS_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_service(SetHeading, '~/set_heading', self._on_set_heading)
        self.create_service(Trigger, '~/clear_heading', self._on_clear_heading)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._recorder = self._open_recorder()
        self._configure_tf()
        self.create_timer(diagnostics.PERIOD_S, self._on_tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self.get_logger().info(
            f'aligning {self._imu_sub.topic_name} -> {self._imu_pub.topic_name} '
            f'({s.world_frame.upper()}) at {self._fix.site_text(s.latitude_deg)}, filter period '
            f'{s.filter_period_s:g} s; heading via {self.get_fully_qualified_name()}/set_heading '
            f'or {self._heading_sub.topic_name}')

    @property
    def executor_name(self) -> str:
        """Return the ``executor`` parameter: 'events' or 'single'."""
        return self._settings.executor

    # ------------------------------------------------------------------ IMU input
    def _on_imu(self, data: bytes) -> None:
        try:
            self._handle_imu(data)
        except KeyboardInterrupt:  # SIGINT landed inside the callback: stop like main() would
            self.stop_requested = True
        except Exception as err:  # noqa: B902 - the node never dies on input
            self._callback_failed('IMU', err)

    def _handle_imu(self, data: bytes) -> None:
        monitor = self._monitor
        monitor.received += 1
        monitor.last_rx = time.monotonic()
        try:
            sec, nanosec, frame_id, doubles = imu_wire.decode(data)
        except imu_wire.ImuWireError as err:
            monitor.decode_errors += 1
            self.get_logger().warn(f'dropped an IMU message: {err}',
                                   throttle_duration_sec=THROTTLE_S)
            return
        t_ns = sec * 1_000_000_000 + nanosec
        rec = self._recorder
        if rec is not None and self._settings.record_input:
            rec.write(self._imu_sub.topic_name, data, t_ns)
        if frame_id != self._frame_id:
            self._frame_changed(frame_id)
        if self._fix.waiting:  # no site yet: the sample is recorded, not aligned
            return
        accepted, solutions, event = self._live.feed(
            t_ns, doubles[imu_wire.ACCEL], doubles[imu_wire.GYRO])
        if event is not None:
            self._on_event(*event)
        if not accepted:
            self.get_logger().warn(f'dropped an IMU sample ({self._live.rejection_reason()}, '
                                   f'stamp {sec}.{nanosec:09d})', throttle_duration_sec=THROTTLE_S)
            return
        monitor.stamps.append(t_ns)
        self._last_stamp_ns = t_ns
        if solutions:
            self._publish_status(t_ns)
        out = self._live.output_doubles(doubles)
        if out is not None:
            cdr = self._encoder.encode(sec, nanosec, out)
            if rec is not None:  # first: a publish may fail when a signal shuts us down
                rec.write(self._imu_pub.topic_name, cdr, t_ns)
            self._imu_pub.publish(cdr)

    def _frame_changed(self, frame_id: str) -> None:
        if self._frame_id is not None:
            self._monitor.frame_id_changes += 1
            text = f'frame_id changed from {self._frame_id!r} to {frame_id!r}'
            self.get_logger().warn(f'{text}: alignment restarted')
            self._live.reset(f'{text}: alignment restarted')
        self._frame_id = frame_id
        ned = self._settings.world_frame == 'ned'
        self._encoder = imu_wire.Encoder(frame_id + '_ned' if ned else frame_id)

    def _on_event(self, kind: str, text: str) -> None:
        if kind == 'gap':
            self.get_logger().warn(text, throttle_duration_sec=1.0)
            return
        self.get_logger().warn(text)
        self._publish_status(self._last_stamp_ns)

    def _on_heading(self, msg: PoseWithCovarianceStamped) -> None:
        try:
            q, floor = msg.pose.pose.orientation, self._settings.heading_topic_sigma_floor_deg
            text = self._live.heading_reading(*heading_from_pose(
                (q.x, q.y, q.z, q.w), msg.pose.covariance[35], math.radians(floor)))
        except ValueError as err:
            self._monitor.heading_rejected += 1
            self.get_logger().warn(f'heading message rejected: {err}',
                                   throttle_duration_sec=THROTTLE_S)
            return
        except Exception as err:  # noqa: B902
            self._callback_failed('heading', err)
            return
        self._monitor.heading_accepted += 1
        if self._monitor.heading_accepted == 1:
            self.get_logger().info(f'heading topic {self._heading_sub.topic_name}: {text}')
        if self._recorder is not None and self._settings.record_input:
            self._recorder.write_message(self._heading_sub.topic_name, msg, self._log_time(
                messages.ns_from_stamp(msg.header.stamp)))

    def _on_fix(self, msg: NavSatFix) -> None:
        try:
            event = self._fix.reading(msg.status.status, msg.latitude, msg.longitude,
                                      msg.altitude, self._settings.values)
            if event is None:
                return
            kind, text, values = event
            if kind == 'far':
                self.get_logger().warn(text)
                return
            try:
                settings = node_params.check(values)
            except ConfigError as err:  # e.g. an altitude out of range: wait for another fix
                self._fix.refuse()
                self.get_logger().warn(f'NavSatFix not used: {err}',
                                       throttle_duration_sec=THROTTLE_S)
                return
            self._fix.start()
            old, self._settings = self._live, settings
            self._live = LiveAlignment(self._settings.config, self._settings.world_frame)
            if old._heading is not None:  # a heading given while waiting stays
                self._live._apply(*old._heading)
            self.get_logger().info(f'{text}: aligning')
            self._publish_status(self._last_stamp_ns)
        except Exception as err:  # noqa: B902
            self._callback_failed('fix', err)

    def _callback_failed(self, what: str, err: Exception) -> None:
        if not self.context.ok():  # SIGTERM shut the context down mid-callback: a normal stop
            self.stop_requested = True
            return
        self._monitor.callback_errors += 1
        try:
            self.get_logger().error(f'{what} callback failed, message dropped: '
                                    f'{type(err).__name__}: {err}',
                                    throttle_duration_sec=THROTTLE_S)
        except Exception:  # noqa: B902 - the context went down between the check and the log
            if self.context.ok():
                raise
            self.stop_requested = True

    # ------------------------------------------------------------------ outputs
    def _log_time(self, fallback_ns: int = 0) -> int:
        """Log time of recorded outputs: IMU time (the latest accepted stamp)."""
        return self._last_stamp_ns if self._last_stamp_ns is not None else fallback_ns

    def _publish_status(self, stamp_ns) -> None:
        summary = self._fix.summary(self._live.current_summary())
        stamp_ns = stamp_ns if stamp_ns is not None else self.get_clock().now().nanoseconds
        msg = alignment_msgs.status_msg(summary, stamp_ns, self._frame_id or '')
        if self._recorder is not None and stamp_ns > 0:  # sim time before /clock is 0: skip
            self._recorder.write_message(self._status_pub.topic_name, msg, stamp_ns)
        self._status_pub.publish(msg)
        if summary.phase != self._last_phase:
            self._last_phase = summary.phase
            self.get_logger().info(summary.message)
        if self._tf is not None and self._live.orientation is not None:
            self._tf.publish(msg.header.stamp, self._settings.tf_parent, self._encoder.frame_id,
                             self._live.orientation)

    def _on_tick(self) -> None:
        try:
            self._tick()
        except KeyboardInterrupt:
            self.stop_requested = True
        except Exception as err:  # noqa: B902
            self._callback_failed('diagnostics', err)

    def _tick(self) -> None:
        if self._live.solution is None:
            self._publish_status(self._last_stamp_ns)
        name, frame_id, counts = self.get_name(), self._frame_id, self._live.counters()
        now_ns = self.get_clock().now().nanoseconds
        lag = (now_ns - self._last_stamp_ns) * 1e-9 if self._last_stamp_ns else None
        msg = DiagnosticArray()
        msg.header.stamp = messages.stamp_from_ns(now_ns)
        msg.status = [
            diagnostics.alignment_status(name, self._fix.summary(self._live.current_summary()),
                                         frame_id, self._live.aligner.last_error),
            diagnostics.input_status(name, self._monitor, counts,
                                     self._monitor.window(counts), self._settings,
                                     self._imu_sub.topic_name, frame_id, lag),
            diagnostics.recorder_status(name, self._recorder, frame_id)]
        if self._recorder is not None and self._log_time(now_ns) > 0:
            self._recorder.write_message('/diagnostics', msg, self._log_time(now_ns))
        self._diag_pub.publish(msg)

    def _open_recorder(self):
        if not self._settings.record_path:
            return None
        topics = node_support.recorded_topics(
            self._imu_pub.topic_name, self._status_pub.topic_name, self._imu_sub.topic_name,
            self._heading_sub.topic_name, self._settings.record_input)
        rec = recorder.Recorder(recorder.bag_path(self._settings.record_path, self.get_name()),
                                topics, lambda text: self.get_logger().error(
                                    f'recording stopped: {text}; the alignment goes on'))
        if not rec.error:
            self.get_logger().info(f'recording to {rec.path}')
        return rec

    def _configure_tf(self) -> None:
        if self._settings.publish_tf and self._tf is None:
            self._tf = node_support.TfOutput(self)

    # ------------------------------------------------------------------ services, parameters
    def _on_set_heading(self, request, response):
        try:
            response.message = self._live.set_heading(request.heading_deg, request.sigma_deg,
                                                      self._settings.heading_force)
            # False when the gyrocompass contradicts the reference (not applied; the text says).
            response.success = self._live.aligner.heading_aided
            log = self.get_logger().info if response.success else self.get_logger().warn
            log(f'~/set_heading: {response.message}')
        except ValueError as err:
            response.success, response.message = False, f'rejected: {err}'
            self.get_logger().warn(f'~/set_heading {response.message}')
        return response

    def _on_clear_heading(self, request, response):
        response.success, response.message = True, self._live.clear_heading()
        self.get_logger().info(f'~/clear_heading: {response.message}')
        return response

    def _on_reset(self, request, response):
        self._live.reset('reset requested through ~/reset')
        response.success = True
        response.message = 'alignment restarted at coarse alignment' + (
            '; the heading reference stays' if self._live.aligner.heading_aided else '')
        self.get_logger().warn(f'~/reset: {response.message}')
        self._publish_status(self._last_stamp_ns)
        return response

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        try:
            node_params.changed(self._settings, parameters)
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters) -> None:
        old, self._settings = self._settings, node_params.changed(self._settings, parameters)
        self._fix.parameters_set([p.name for p in parameters if p.value is not None])
        text = ', '.join(f'{p.name}={p.value}' for p in parameters)
        if node_params.restart_needed(old, self._settings):
            self._live.reconfigure(self._settings.config)
            self.get_logger().warn(f'parameters changed ({text}): alignment restarted')
            self._publish_status(self._last_stamp_ns)
        else:
            self.get_logger().info(f'parameters changed: {text}')
        self._configure_tf()

    def destroy_node(self):
        """Close the recorder (bag summary written), then destroy the node."""
        rec, self._recorder = getattr(self, '_recorder', None), None
        if rec is not None:
            rec.close()  # logged without /rosout: after a signal the context is gone
            rclpy.logging.get_logger(f'{self.get_name()}.recorder').info(
                f'recorder closed: {rec.path} ({rec.message_count} messages'
                f'{", " + rec.error if rec.error else ""})')
        super().destroy_node()


def _spin(node: 'FineAlignmentNode') -> None:
    executor = node_support.make_executor(node.executor_name)
    executor.add_node(node)
    while rclpy.ok() and not node.stop_requested:  # not spin(): see node_support
        executor.spin_once(timeout_sec=0.25)


def main(args=None) -> int:
    """Run the node until SIGINT or SIGTERM (exit 0); 1 if the parameters are invalid."""
    return node_support.run_node(args, FineAlignmentNode, _spin)


if __name__ == '__main__':
    sys.exit(main())
