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
Subprocess tests: a SIGKILLed live writer leaves a bag rosbags reads; bytes are stable.

The bytes of a bag must not depend on the process that wrote it.
"""

import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

from insalign_ros.bag import read_imu

REPO = pathlib.Path(__file__).resolve().parents[2]

RECORDER = textwrap.dedent("""
    import sys, time
    import numpy as np
    from insalign_ros.bag import BagWriter, encode_imu_array
    bag = BagWriter(sys.argv[1], flush_period_s=1.0)
    bag.add_topic('/imu/data_raw', 'sensor_msgs/msg/Imu', 'sensor_data')
    t0, i, reported = 1_700_000_000_000_000_000, 0, -1
    print('ready', flush=True)
    while True:  # 2000 messages/s in bursts of 10, until killed
        stamps = t0 + (i + np.arange(10)) * 500_000
        rows = encode_imu_array(stamps, 'imu', gyro=[0.0, 0.0, i * 1e-9], accel=[0, 0, 9.8])
        bag.write_many('/imu/data_raw', rows, stamps)
        i += 10
        if bag.flushed_message_count != reported:
            reported = bag.flushed_message_count
            print(reported, flush=True)
        time.sleep(0.005)
""")

DETERMINISTIC = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[2])
    import numpy as np
    import test_bag_io
    rng = np.random.default_rng(7)
    stamps, fields = test_bag_io._imu_arrays(rng, 800)
    test_bag_io._write_bag(sys.argv[1], stamps, fields)
""")


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _env():
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(REPO), env.get('PYTHONPATH', '')])
    return env


def test_sigkill_leaves_a_readable_bag(tmp_path):
    highlevel = pytest.importorskip('rosbags.highlevel')
    path = tmp_path / 'killed.mcap'
    proc = subprocess.Popen([sys.executable, '-c', RECORDER, str(path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(), cwd=REPO)
    lines = []
    pump = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    pump.start()
    try:
        deadline = time.monotonic() + 30
        while 'ready\n' not in lines and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert 'ready\n' in lines, proc.stderr.read() if proc.poll() is not None else 'timeout'
        # Killed once two periodic flushes are reported (~2 s; a fixed 3 s before).
        while (len([line for line in lines if line.strip().isdigit() and int(line)]) < 2
               and proc.poll() is None and time.monotonic() < deadline):
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        pump.join(timeout=5)
    assert proc.returncode == -signal.SIGKILL
    flushed = max(int(line) for line in lines if line.strip().isdigit())
    assert flushed >= 1000  # at least two periodic flushes
    with highlevel.AnyReader([path]) as bag:
        stamps = [_stamp_ns(bag.deserialize(data, conn.msgtype))
                  for conn, _, data in bag.messages()]
    assert flushed <= len(stamps) <= flushed + 4000  # at most ~2 s lost
    assert len(stamps) % 10 == 0
    assert np.array_equal(stamps, 1_700_000_000_000_000_000 + np.arange(len(stamps)) * 500_000)
    arrays, report = read_imu(path)
    assert report.message_count == len(stamps) and not report.truncated
    assert np.array_equal(arrays['angular_velocity'][::10, 2],
                          np.arange(0, len(stamps), 10) * 1e-9)


def test_bytes_do_not_depend_on_the_process(tmp_path):
    """Equal inputs give equal files in another process (write_message zeroes rclpy padding)."""
    pytest.importorskip('rclpy')
    from test_bag_io import _imu_arrays, _write_bag
    (tmp_path / 'here').mkdir()
    (tmp_path / 'there').mkdir()
    stamps, fields = _imu_arrays(np.random.default_rng(7), 800)
    _write_bag(tmp_path / 'here' / 'bag.mcap', stamps, fields)
    subprocess.run([sys.executable, '-c', DETERMINISTIC, str(tmp_path / 'there' / 'bag.mcap'),
                    str(pathlib.Path(__file__).parent)], check=True, env=_env(), cwd=REPO,
                   timeout=60)
    here = (tmp_path / 'here' / 'bag.mcap').read_bytes()
    assert here == (tmp_path / 'there' / 'bag.mcap').read_bytes()
