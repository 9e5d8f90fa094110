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
Speed of the fine_alignment node across processes (prints figures only).

Three processes over Fast DDS: a publisher of ``imu/data_raw`` (reliable, KEEP_LAST 1000,
header.stamp = wall clock at publish), the node (``qos_overrides`` make its input reliable with
depth 1000 and its ``imu/data`` depth 1000) and this script, which receives ``imu/data`` and
reads the node's CPU time from ``/proc/<pid>/stat``. For each executor of the node:

- CPU share of one core at 100 Hz and 1 kHz, latency IMU stamp -> imu/data received at 1 kHz;
- the highest rate of a sweep with no message lost (every published sample came back).

Then, in-process, the cost per message of each step of the IMU callback.

Run: ``make bench`` or ``.venv/bin/python bench/bench_node.py [--quick]``.
"""

import json
import os
import struct
import subprocess
import sys
import threading
import time
import uuid

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 101))
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

LATITUDE_DEG = 45.0
SWEEP_HZ = (2000, 3000, 4000, 5000, 6000, 8000)
_HEAD = struct.Struct('<iI')


def level_imu_doubles():
    """37 Imu doubles of a level IMU facing east at LATITUDE_DEG (FLU, REP-145)."""
    import math
    lat = math.radians(LATITUDE_DEG)
    omega = 7.292115e-5
    gyro_cov = (1e-8, 0.0, 0.0, 0.0, 1e-8, 0.0, 0.0, 0.0, 1e-8)
    accel_cov = tuple(1e4 * v for v in gyro_cov)
    return ((0.0, 0.0, 0.0, 1.0) + (-1.0,) + (0.0,) * 8
            + (0.0, omega * math.cos(lat), omega * math.sin(lat)) + gyro_cov
            + (0.0, 0.0, 9.80619) + accel_cov)


def publisher_main(rate_hz: float, count: int) -> None:
    """Subprocess: publish `count` Imu at `rate_hz`, stamps = time.time_ns(); print JSON."""
    import rclpy
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import Imu

    from insalign_ros.messages import imu_wire
    rclpy.init()
    node = rclpy.create_node(f'bench_pub_{uuid.uuid4().hex[:6]}')
    pub = node.create_publisher(Imu, '/imu/data_raw', QoSProfile(depth=1000))
    end = time.monotonic() + 10.0
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        time.sleep(0.02)
    time.sleep(0.3)
    encoder, doubles = imu_wire.Encoder('imu_link'), level_imu_doubles()
    print('start', flush=True)
    t0 = time.monotonic()
    first = last = 0
    for i in range(count):
        wait = t0 + i / rate_hz - time.monotonic()
        if wait > 0:  # sleep, never spin: the node and the receiver need the cores
            time.sleep(wait)
        stamp = time.time_ns()
        first = first or stamp
        last = stamp
        pub.publish(encoder.encode(stamp // 1_000_000_000, stamp % 1_000_000_000, doubles))
    elapsed = time.monotonic() - t0
    print(json.dumps({'first': first, 'last': last, 'count': count,
                      'achieved_hz': count / elapsed}), flush=True)
    time.sleep(1.0)
    node.destroy_node()
    rclpy.try_shutdown()


def cpu_seconds(pid: int) -> float:
    """Return utime + stime of a process [s] from /proc/<pid>/stat."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class Receiver:
    """Subscriber of imu/data (raw, EventsExecutor in a thread): (stamp_ns, receive_ns) pairs."""

    def __init__(self):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import Imu
        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node(f'bench_rx_{uuid.uuid4().hex[:6]}')
        self.samples = []
        self.node.create_subscription(Imu, '/imu/data', self._on_msg, QoSProfile(depth=1000),
                                      raw=True)
        self.executor = EventsExecutor()
        self.executor.add_node(self.node)
        self.stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self.stop:  # spin_once: EventsExecutor.spin() ignores timers and signals
            self.executor.spin_once(timeout_sec=0.1)

    def _on_msg(self, data):
        sec, nanosec = _HEAD.unpack_from(data, 4)
        self.samples.append((sec * 1_000_000_000 + nanosec, time.time_ns()))

    def close(self):
        self.stop = True
        self.thread.join(5.0)
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def start_node(executor: str):
    """Start the fine_alignment node subprocess, input reliable depth 1000."""
    cmd = [sys.executable, '-m', 'insalign_ros.node.fine_alignment', '--ros-args',
           '-r', f'__node:=bench_fa_{uuid.uuid4().hex[:6]}',
           '-p', f'latitude_deg:={LATITUDE_DEG}', '-p', 'initial_attitude:=given',
           '-p', 'initial_heading_deg:=90.0', '-p', f'executor:={executor}',
           '-p', 'qos_overrides./imu/data_raw.subscription.reliability:=reliable',
           '-p', 'qos_overrides./imu/data_raw.subscription.depth:=1000',
           '-p', 'qos_overrides./imu/data.publisher.depth:=1000', '--log-level', 'error']
    env = dict(os.environ, PYTHONPATH=REPO)
    return subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def run_step(receiver, node_pid, rate_hz, seconds):
    """Publish for `seconds` at `rate_hz`; returns a dict of figures."""
    count = int(rate_hz * seconds)
    proc = subprocess.Popen([sys.executable, __file__, '--publish', str(rate_hz), str(count)],
                            stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    line = proc.stdout.readline()
    assert line.strip() == 'start', line
    cpu0, wall0 = cpu_seconds(node_pid), time.monotonic()
    result = json.loads(proc.stdout.readline())
    cpu1, wall1 = cpu_seconds(node_pid), time.monotonic()
    proc.wait(30)
    time.sleep(0.5)  # let the last messages arrive
    got = [(s, r) for s, r in receiver.samples if result['first'] <= s <= result['last']]
    latency = sorted(r - s for s, r in got)
    pick = (lambda q: latency[min(len(latency) - 1, int(q * len(latency)))] * 1e-6
            if latency else float('nan'))
    return {'rate_hz': rate_hz, 'achieved_hz': result['achieved_hz'], 'published': count,
            'received': len(got), 'cpu_share': (cpu1 - cpu0) / (wall1 - wall0),
            'latency_ms_p50': pick(0.5), 'latency_ms_p99': pick(0.99)}


def bench_executor(receiver, executor, quick):
    node = start_node(executor)
    try:
        time.sleep(1.0)
        warm = run_step(receiver, node.pid, 200, 2.0)  # first filter step: imu/data starts
        assert warm['received'] > 0, f'no imu/data from the node: {node.poll()}'
        seconds = 2.0 if quick else 5.0
        rows = [run_step(receiver, node.pid, 100, seconds),
                run_step(receiver, node.pid, 1000, seconds)]
        best = None
        for rate in SWEEP_HZ:
            row = run_step(receiver, node.pid, rate, 2.0 if quick else 3.0)
            rows.append(row)
            if row['received'] < row['published'] or row['achieved_hz'] < 0.95 * rate:
                break
            best = rate
        return rows, best
    finally:
        node.terminate()
        node.wait(10)


def callback_costs(n=20000):
    """Per-message cost [us] of the callback's steps, in-process (no DDS)."""
    import math

    from insalign_ros.options import align as align_config
    from insalign_ros.messages import imu_wire
    from insalign_ros.node.live_alignment import LiveAlignment
    config = align_config.alignment_config({'latitude_deg': LATITUDE_DEG})
    live = LiveAlignment(config)
    encoder, doubles = imu_wire.Encoder('imu_link'), level_imu_doubles()
    data = encoder.encode(1_700_000_000, 0, doubles)
    costs = {'decode': 0.0, 'aligner (feed)': 0.0, 'output + encode': 0.0}
    t0 = 1_700_000_000_000_000_000
    for k in range(n):
        a = time.perf_counter()
        _, _, _, d = imu_wire.decode(data)
        b = time.perf_counter()
        live.feed(t0 + k * 1_000_000, d[25:28], d[13:16])
        c = time.perf_counter()
        out = live.output_doubles(d)
        if out is not None:
            encoder.encode(1_700_000_000, k, out)
        e = time.perf_counter()
        costs['decode'] += b - a
        costs['aligner (feed)'] += c - b
        costs['output + encode'] += e - c
    assert math.isfinite(live.summary.heading_deg)
    return {k: v / n * 1e6 for k, v in costs.items()}


def main(argv):
    if argv[:1] == ['--publish']:
        publisher_main(float(argv[1]), int(argv[2]))
        return 0
    quick = '--quick' in argv
    print(f'fine_alignment node speed ({os.cpu_count()} cores, ROS_DOMAIN_ID '
          f'{os.environ["ROS_DOMAIN_ID"]})')
    receiver = Receiver()
    try:
        for executor in ('events', 'single'):
            rows, best = bench_executor(receiver, executor, quick)
            print(f'\nexecutor: {executor}')
            print('  rate [Hz]  achieved  published  received  node CPU [% core]  '
                  'latency p50/p99 [ms]')
            for r in rows:
                print(f'  {r["rate_hz"]:9.0f}  {r["achieved_hz"]:8.0f}  {r["published"]:9d}  '
                      f'{r["received"]:8d}  {100 * r["cpu_share"]:17.1f}  '
                      f'{r["latency_ms_p50"]:.3f} / {r["latency_ms_p99"]:.3f}')
            print(f'  highest rate with no loss: {best or "< " + str(SWEEP_HZ[0])} Hz')
    finally:
        receiver.close()
    print('\nIMU callback cost in-process, per message [us]:')
    for name, us in callback_costs().items():
        print(f'  {name:18s} {us:7.1f}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
