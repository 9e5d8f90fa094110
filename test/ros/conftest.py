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
Fixtures for tests that run nodes as subprocesses and talk to them from the test process.

The test process uses its own rclpy Context (not the default one), so these fixtures combine
with ``ros_context`` from test/conftest.py. Subprocesses inherit the ROS environment set there
(``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and get a unique node name.
"""

import os
import pathlib
import signal
import subprocess
import sys
import time
import uuid

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


class Graph:
    """A test node in a private context, with its executor."""

    def __init__(self, rclpy, context, node, executor):
        self.rclpy, self.context, self.node, self.executor = rclpy, context, node, executor

    def spin_for(self, seconds):
        """Spin the executor for `seconds` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.01, max(0.0, end - time.monotonic())))

    def spin_until(self, predicate, timeout_s):
        """Spin until predicate() is true; return whether it became true before the timeout."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def call(self, client, request, timeout_s=5.0):
        """Call a service and return its response (fails the test on timeout)."""
        assert client.wait_for_service(timeout_sec=timeout_s), f'{client.srv_name} not up'
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        assert future.done(), f'{client.srv_name} did not answer in {timeout_s} s'
        return future.result()


@pytest.fixture
def graph():
    """Return a rclpy node ``test_<id>`` in its own context, spun by a SingleThreadedExecutor."""
    rclpy = pytest.importorskip('rclpy')
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'test_{uuid.uuid4().hex[:8]}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield Graph(rclpy, context, node, executor)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


class NodeProcess:
    """A node started with ``python -m module --ros-args -r __node:=name -p ...``."""

    def __init__(self, module, name, parameters):
        self.name = name
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join(
            [str(REPO)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
        env.setdefault('PYTHONUNBUFFERED', '1')
        cmd = [sys.executable, '-m', module, '--ros-args', '-r', f'__node:={name}']
        for parameter in parameters:
            cmd += ['-p', parameter]
        self.proc = subprocess.Popen(cmd, env=env, cwd=str(REPO), stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.stdout = self.stderr = None

    def stop(self, sig=signal.SIGINT, timeout_s=10.0):
        """Send `sig` (if still running), wait, collect output; return the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        return self.wait(timeout_s)

    def wait(self, timeout_s):
        """Wait for the exit and collect stdout/stderr; kill after the timeout."""
        try:
            self.stdout, self.stderr = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.stdout, self.stderr = self.proc.communicate()
            raise
        return self.proc.returncode


@pytest.fixture
def start_node():
    """
    Start nodes: the fixture is called with ``module, *parameters, name=None``.

    Every node still running at the end of the test gets SIGINT (then SIGKILL).
    """
    started = []

    def start(module, *parameters, name=None):
        name = name or f'{module.rsplit(".", 1)[-1]}_{uuid.uuid4().hex[:8]}'
        process = NodeProcess(module, name, parameters)
        started.append(process)
        return process

    yield start
    for process in started:
        if process.proc.poll() is None:
            try:
                process.stop(signal.SIGINT, 5.0)
            except subprocess.TimeoutExpired:
                pass
