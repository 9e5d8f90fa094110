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
"""Small pieces of the nodes: start-up and shutdown, the executor, TF output, recorded topics."""

import signal
import threading

from geometry_msgs.msg import TransformStamped
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from insalign_ros.messages import status as alignment_msgs

TF_TOPIC = '/tf'


class StartupError(RuntimeError):
    """The initial parameters are invalid (already logged)."""


def _stop_quietly(signum, frame):
    """
    Take SIGINT as SIGTERM: rclpy's own handler has shut the context down, the spin loop ends.

    Python's default handler raised KeyboardInterrupt at whatever bytecode ran next: at the
    entry of a subscription callback, before its ``try``, it escaped into the executor, which
    logged it as FATAL through a rosout that was already gone (seen once in CI under load).
    """


def run_node(args, make_node, spin) -> int:
    """
    Run a node until it is done, SIGINT or SIGTERM (exit code 0); 1 if it cannot start.

    ``make_node()`` builds the node (raising :class:`StartupError` on invalid parameters);
    ``spin(node)`` runs it and returns when the node is done.
    """
    previous = None
    if threading.current_thread() is threading.main_thread():  # rclpy.init chains to it
        previous = signal.signal(signal.SIGINT, _stop_quietly)
    rclpy.init(args=args)
    node, code = None, 0
    try:
        node = make_node()
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError:
        code = 1
    except Exception:  # noqa: B902 - re-raised unless a signal shut the context down
        # SIGTERM shuts the context down from rclpy's signal thread; an executor caught between
        # its context check and building its wait set then raises RCLError ("the given context
        # is not valid") instead of ExternalShutdownException. That is a normal stop.
        if (rclpy.ok() if node is None else node.context.ok()):  # (during start-up too)
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return code


def make_executor(name: str):
    """
    Return the executor named ``name``: 'events' or 'single'.

    'events' is rclpy's EventsExecutor (about ten times the message rate of the
    SingleThreadedExecutor here); 'single' is used if this rclpy lacks it.

    Spin it with ``spin_once`` in a loop: ``EventsExecutor.spin()`` (rclpy 7.1.6) neither runs
    timers nor returns on SIGINT/SIGTERM.
    """
    if name == 'events':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


class TfOutput:
    """
    Publish ``/tf`` from the fixed frame to the IMU frame.

    tf2_msgs/TFMessage is built directly (tf2_ros has no wheel); when tf2_msgs is not installed
    either, the output is inactive and says so once in the log.
    """

    def __init__(self, node):
        self._node = node
        self._pub = self._type = None
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            node.get_logger().error('publish_tf is set but tf2_msgs is not installed: no /tf')
            return
        self._type = TFMessage
        self._pub = node.create_publisher(TFMessage, TF_TOPIC, 100)

    @property
    def active(self) -> bool:
        """Return True if transforms are published."""
        return self._pub is not None

    def publish(self, stamp, parent: str, child: str, xyzw) -> None:
        """One transform parent -> child with rotation ``xyzw`` and no translation."""
        if self._pub is None:
            return
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = (float(v) for v in xyzw)
        self._pub.publish(self._type(transforms=[t]))


def recorded_topics(imu_out, status, imu_in, heading, record_input: bool) -> list:
    """(topic, type, qos) of everything the node records."""
    topics = [(imu_out, alignment_msgs.IMU_TYPE, 'reliable'),
              (status, alignment_msgs.STATUS_TYPE, 'transient_local'),
              ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'reliable')]
    if record_input:
        topics += [(imu_in, alignment_msgs.IMU_TYPE, 'sensor_data'),
                   (heading, 'geometry_msgs/msg/PoseWithCovarianceStamped', 'sensor_data')]
    return topics
