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
"""insalign_interfaces: generated types, CDR round trips, a SetHeading call across processes."""

import math
import os
import subprocess
import sys
import textwrap
import time
import uuid

import pytest

# Skip the module where rclpy or the built interfaces are missing (plain pytest without ROS).
pytest.importorskip('rclpy')
AlignmentStatus = pytest.importorskip('insalign_interfaces.msg').AlignmentStatus
SetHeading = pytest.importorskip('insalign_interfaces.srv').SetHeading
Vector3 = pytest.importorskip('geometry_msgs.msg').Vector3
serialization = pytest.importorskip('rclpy.serialization')
serialize_message = serialization.serialize_message
deserialize_message = serialization.deserialize_message

ALIGNMENT_STATUS_FIELDS = {
    'header': 'std_msgs/Header',
    'phase': 'uint8',
    'heading_aided': 'boolean',
    'heading_observable': 'boolean',
    'stationary': 'boolean',
    'roll_deg': 'double',
    'pitch_deg': 'double',
    'heading_deg': 'double',
    'roll_sigma_deg': 'double',
    'pitch_sigma_deg': 'double',
    'heading_sigma_deg': 'double',
    'accel_bias': 'geometry_msgs/Vector3',
    'accel_bias_sigma': 'geometry_msgs/Vector3',
    'gyro_bias': 'geometry_msgs/Vector3',
    'gyro_bias_sigma': 'geometry_msgs/Vector3',
    'velocity_error': 'geometry_msgs/Vector3',
    'heading_floor_deg': 'double',
    'tilt_floor_deg': 'double',
    'last_nis': 'double',
    'last_nis_dof': 'uint32',
    'moving': 'boolean',
    'motion_events': 'uint32',
    'motion_duration_s': 'double',
    'zero_rate_active': 'boolean',
    'zero_rate_sigma_urad': 'double',
    'elapsed_s': 'double',
    'samples_processed': 'uint64',
    'samples_rejected': 'uint64',
    'message': 'string',
}

# The server of the cross-process test; it exits by itself after `lifetime_s`.
SERVER_SCRIPT = textwrap.dedent("""
    import math
    import sys
    import time

    import rclpy
    from insalign_interfaces.srv import SetHeading

    service_name, node_name, lifetime_s = sys.argv[1], sys.argv[2], float(sys.argv[3])


    def set_heading_callback(request, response):
        valid = (math.isfinite(request.heading_deg) and 0.0 <= request.heading_deg < 360.0
                 and math.isfinite(request.sigma_deg) and request.sigma_deg > 0.0)
        response.success = valid
        response.message = (f'heading {request.heading_deg} deg sigma {request.sigma_deg} deg'
                            if valid else 'rejected')
        return response


    rclpy.init()
    node = rclpy.create_node(node_name)
    node.create_service(SetHeading, service_name, set_heading_callback)
    print('READY', flush=True)
    deadline = time.monotonic() + lifetime_s
    try:
        while rclpy.ok() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
""")


def test_set_heading_fields():
    request = SetHeading.Request(heading_deg=123.5, sigma_deg=0.25)
    assert request.heading_deg == 123.5
    assert request.sigma_deg == 0.25
    assert SetHeading.Request.get_fields_and_field_types() == {
        'heading_deg': 'double', 'sigma_deg': 'double'}
    assert SetHeading.Response.get_fields_and_field_types() == {
        'success': 'boolean', 'message': 'string'}
    response = SetHeading.Response()
    assert response.success is False
    assert response.message == ''


def test_alignment_status_fields_and_constants():
    assert AlignmentStatus.get_fields_and_field_types() == ALIGNMENT_STATUS_FIELDS
    assert AlignmentStatus.PHASE_WAITING_FOR_DATA == 0
    assert AlignmentStatus.PHASE_COARSE == 1
    assert AlignmentStatus.PHASE_FINE == 2
    assert AlignmentStatus.PHASE_ALIGNED == 3
    status = AlignmentStatus()
    assert status.phase == AlignmentStatus.PHASE_WAITING_FOR_DATA
    assert status.samples_processed == 0


def test_set_heading_round_trip():
    for cls, kwargs in ((SetHeading.Request, {'heading_deg': 359.875, 'sigma_deg': 1.5e-3}),
                        (SetHeading.Response, {'success': True, 'message': 'applied 12.5 deg'})):
        decoded = deserialize_message(serialize_message(cls(**kwargs)), cls)
        for name, value in kwargs.items():
            assert getattr(decoded, name) == value


def test_alignment_status_round_trip():
    status = AlignmentStatus()
    status.header.stamp.sec = 1_700_000_123
    status.header.stamp.nanosec = 456_789_000
    status.header.frame_id = 'imu_link'
    status.phase = AlignmentStatus.PHASE_FINE
    status.heading_aided = True
    status.heading_observable = False
    status.stationary = True
    status.roll_deg, status.pitch_deg, status.heading_deg = -1.25, 2.5, 359.5
    status.roll_sigma_deg, status.pitch_sigma_deg, status.heading_sigma_deg = 0.01, 0.02, 0.75
    status.accel_bias = Vector3(x=1e-3, y=-2e-3, z=3e-3)
    status.accel_bias_sigma = Vector3(x=1e-4, y=2e-4, z=3e-4)
    status.gyro_bias = Vector3(x=1e-6, y=-2e-6, z=3e-6)
    status.gyro_bias_sigma = Vector3(x=1e-7, y=2e-7, z=3e-7)
    status.velocity_error = Vector3(x=0.001, y=-0.002, z=0.0005)
    status.heading_floor_deg, status.tilt_floor_deg = 0.5, 0.005
    status.last_nis, status.last_nis_dof = 2.75, 3
    status.elapsed_s = 612.5
    status.samples_processed = 2**40 + 1
    status.samples_rejected = 7
    status.message = 'fine alignment: heading sigma 0.75 deg'

    data = serialize_message(status)
    decoded = deserialize_message(data, AlignmentStatus)

    assert decoded == status
    assert decoded.header.stamp.sec == 1_700_000_123
    assert decoded.header.stamp.nanosec == 456_789_000
    assert decoded.header.frame_id == 'imu_link'
    assert decoded.phase == 2
    assert (decoded.heading_aided, decoded.heading_observable, decoded.stationary) == (
        True, False, True)
    assert (decoded.roll_deg, decoded.pitch_deg, decoded.heading_deg) == (-1.25, 2.5, 359.5)
    assert decoded.heading_sigma_deg == 0.75
    assert (decoded.gyro_bias.x, decoded.gyro_bias.y, decoded.gyro_bias.z) == (
        1e-6, -2e-6, 3e-6)
    assert decoded.accel_bias_sigma.z == 3e-4
    assert decoded.velocity_error.z == 0.0005
    assert decoded.last_nis == 2.75
    assert decoded.last_nis_dof == 3
    assert decoded.elapsed_s == 612.5
    assert decoded.samples_processed == 2**40 + 1
    assert decoded.samples_rejected == 7
    assert decoded.message == 'fine alignment: heading sigma 0.75 deg'
    assert math.isnan(deserialize_message(
        serialize_message(AlignmentStatus(last_nis=math.nan)), AlignmentStatus).last_nis)


def _call(node, client, request, timeout_s):
    import rclpy

    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
    assert future.done(), f'no response within {timeout_s} s'
    return future.result()


@pytest.mark.timeout(90)
def test_set_heading_service_across_processes(ros_context):
    import rclpy

    tag = uuid.uuid4().hex[:8]
    service_name = f'/test_interfaces_{tag}/set_heading'
    server = subprocess.Popen(
        [sys.executable, '-c', SERVER_SCRIPT, service_name, f'set_heading_server_{tag}', '60'],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=dict(os.environ))
    node = rclpy.create_node(f'set_heading_client_{tag}')
    try:
        assert server.stdout.readline().strip() == 'READY', server.stderr.read()
        client = node.create_client(SetHeading, service_name)
        deadline = time.monotonic() + 20.0
        while not client.wait_for_service(timeout_sec=0.5):
            assert server.poll() is None, server.stderr.read()
            assert time.monotonic() < deadline, 'SetHeading service not discovered in 20 s'

        response = _call(node, client, SetHeading.Request(heading_deg=45.0, sigma_deg=0.5), 10.0)
        assert response.success is True
        assert response.message == 'heading 45.0 deg sigma 0.5 deg'

        response = _call(node, client, SetHeading.Request(heading_deg=45.0, sigma_deg=0.0), 10.0)
        assert response.success is False
    finally:
        node.destroy_node()
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=10)
