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
The fine_alignment node in-process, fed over DDS by a test node.

Conventions, services, every bad-input case, the heading topic, parameters, recording, and
equality with ``insalign align`` on the same bag.
"""

import errno
import math
import pathlib
import time
import uuid

import numpy as np
import pytest

pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402, I100
from geometry_msgs.msg import PoseWithCovarianceStamped  # noqa: E402
from insalign_interfaces.msg import AlignmentStatus  # noqa: E402
from insalign_interfaces.srv import SetHeading  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from insalign_ros.bag import iter_bag, read_imu  # noqa: E402
from insalign_ros.cli import main as cli_main  # noqa: E402
from insalign_ros.cli.align import align_arrays  # noqa: E402
from insalign_ros.core.nav import earth, frames  # noqa: E402
from insalign_ros.messages import imu as messages  # noqa: E402
from insalign_ros.node.fine_alignment import FineAlignmentNode, StartupError  # noqa: E402
from insalign_ros.options import align as align_config  # noqa: E402
from insalign_ros.reporting import report  # noqa: E402

LAT_DEG = 45.0
T0_NS = 1_700_000_000_000_000_000
RATE_HZ = 100.0
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def ideal_imu(heading_deg, n, start_ns=T0_NS, rate_hz=RATE_HZ, frame_id='imu_link'):
    """Noise-free REP-145 Imu of a level IMU at rest with this heading (deg from north)."""
    lat = math.radians(LAT_DEG)
    rot_bn = frames.rot_nb_from_rph(0.0, 0.0, math.radians(heading_deg)).inv()
    f_b = -rot_bn.apply(earth.gravity_n(lat))
    w_b = rot_bn.apply(earth.omega_ie_n(lat))
    stamps = start_ns + (np.arange(n) * (1e9 / rate_hz)).astype(np.int64)
    return messages.imu_msgs(stamps, frame_id, np.tile(f_b, (n, 1)), np.tile(w_b, (n, 1)),
                             1e-3, 1e-6)


class Harness:
    """The node under test and a test node in one private context and executor."""

    def __init__(self, params, record_path=''):
        self.ns = f'/t{uuid.uuid4().hex[:8]}'
        self.name = f'fa_{uuid.uuid4().hex[:6]}'
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        overrides = [Parameter('latitude_deg', value=LAT_DEG),
                     Parameter('coarse_duration_s', value=2.0),
                     Parameter(f'qos_overrides.{self.ns}/imu/data_raw.subscription.depth',
                               value=20000),
                     Parameter(f'qos_overrides.{self.ns}/imu/data_raw.subscription.reliability',
                               value='reliable')]
        if record_path:
            overrides.append(Parameter('record_path', value=str(record_path)))
        overrides += [Parameter(k, value=v) for k, v in params.items()]
        self.node = self.tester = None
        self.executor = SingleThreadedExecutor(context=self.context)
        self.node = FineAlignmentNode(context=self.context, namespace=self.ns,
                                      cli_args=['--ros-args', '-r', f'__node:={self.name}'],
                                      parameter_overrides=overrides)
        self.tester = rclpy.create_node(f'tester_{uuid.uuid4().hex[:6]}', namespace=self.ns,
                                        context=self.context)
        # The node's 1-s diagnostics tick runs on the wall clock; here next_diagnostics() calls
        # it, and only it: a test that takes over 1 s on a loaded machine got extra ticks,
        # which close the diagnostics window early (its events gone from the level) and
        # publish waiting statuses. The period is seen across processes (..._processes.py).
        ticks = [t for t in self.node.timers if t.callback == self.node._on_tick]
        assert len(ticks) == 1
        ticks[0].cancel()
        for node in (self.node, self.tester):
            self.executor.add_node(node)
        t = self.tester
        self.imu_pub = t.create_publisher(Imu, 'imu/data_raw', QoSProfile(depth=20000))
        self.heading_pub = t.create_publisher(PoseWithCovarianceStamped, 'heading', 10)
        self.out, self.status, self.diag = [], [], []
        t.create_subscription(Imu, 'imu/data', self.out.append, QoSProfile(depth=20000))
        t.create_subscription(AlignmentStatus, f'{self.name}/status', self.status.append,
                              LATCHED)
        t.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)
        self.spin_until(lambda: self.imu_pub.get_subscription_count() > 0, 10.0)

    def _on_diag(self, msg):
        if msg.status and msg.status[0].name.startswith(self.name + ':'):
            self.diag.append({s.name.split(': ')[1]: s for s in msg.status})

    def spin_until(self, predicate, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not predicate():
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def feed(self, msgs, timeout_s=30.0):
        """Publish Imu messages (or raw bytes) and wait until the node has taken them all."""
        target = self.node._monitor.received + len(msgs)
        for start in range(0, len(msgs), 200):
            for msg in msgs[start:start + 200]:
                self.imu_pub.publish(msg)
            self.executor.spin_once(timeout_sec=0.0)
        assert self.spin_until(lambda: self.node._monitor.received >= target, timeout_s), \
            f'node took {self.node._monitor.received} of {target} messages'
        self.spin_until(lambda: False, 0.05)  # deliver what it published

    def call(self, srv_type, name, request, timeout_s=5.0):
        client = self.tester.create_client(srv_type, f'{self.name}/{name}')
        assert client.wait_for_service(timeout_sec=timeout_s)
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        assert future.done()
        return future.result()

    def next_diagnostics(self, timeout_s=3.0):
        """
        Publish /diagnostics now and return what the tester received.

        The node's 1-s wall-clock timer callback is called at once instead of waited for (its
        period is seen across processes: test_fine_alignment_processes.py).
        """
        count = len(self.diag)
        self.node._on_tick()
        assert self.spin_until(lambda: len(self.diag) > count, timeout_s), 'no /diagnostics'
        return self.diag[-1]

    def diagnostics_until(self, predicate, timeout_s):
        """Publish /diagnostics every 50 ms until ``predicate(diag)`` holds; return it."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            diag = self.next_diagnostics()
            if predicate(diag):
                return diag
            self.spin_until(lambda: False, 0.05)
        raise AssertionError(f'diagnostics never matched; last: {self.diag[-1:]}')

    def close(self):
        self.executor.shutdown()
        for node in (self.tester, self.node):
            if node is not None:
                node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def harness():
    made = []

    def make(record_path='', **params):
        made.append(Harness(params, record_path))
        return made[-1]

    yield make
    for h in made:
        h.close()


def values(status):
    return {kv.key: kv.value for kv in status.values}


def quat(msg):
    q = msg.orientation
    return np.array([q.x, q.y, q.z, q.w])


# ------------------------------------------------------------------ conventions
def test_level_facing_east_gives_the_identity_enu_quaternion(harness):
    h = harness()
    h.feed(ideal_imu(90.0, 400))
    assert len(h.out) == 400 - 300  # from the first fine-alignment step (coarse 2 s + 1 s) on
    out = h.out[-1]
    assert out.header.frame_id == 'imu_link'
    assert np.allclose(quat(out), [0.0, 0.0, 0.0, 1.0], atol=1e-6)
    assert h.status[-1].heading_deg == pytest.approx(90.0, abs=1e-4)
    cov = np.reshape(out.orientation_covariance, (3, 3))
    assert np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0)
    assert out.angular_velocity.y == pytest.approx(
        earth.OMEGA_IE * math.cos(math.radians(LAT_DEG)), rel=1e-6)
    assert out.linear_acceleration.z == pytest.approx(
        earth.normal_gravity(math.radians(LAT_DEG)), rel=1e-9)


def test_level_facing_north_gives_enu_yaw_90_and_status_heading_0(harness):
    h = harness()
    h.feed(ideal_imu(0.0, 400))
    yaw = Rotation.from_quat(quat(h.out[-1])).as_euler('ZYX', degrees=True)[0]
    assert yaw == pytest.approx(90.0, abs=1e-4)
    assert h.status[-1].heading_deg % 360.0 == pytest.approx(0.0, abs=1e-4) or \
        h.status[-1].heading_deg == pytest.approx(360.0, abs=1e-4)
    assert h.status[-1].phase in (AlignmentStatus.PHASE_FINE, AlignmentStatus.PHASE_ALIGNED)
    assert h.status[-1].header.frame_id == 'imu_link'


def test_world_frame_ned_publishes_frd_wrt_ned(harness):
    h = harness(world_frame='ned')
    h.feed(ideal_imu(0.0, 400))
    out = h.out[-1]
    assert out.header.frame_id == 'imu_link_ned'
    assert np.allclose(quat(out), [0.0, 0.0, 0.0, 1.0], atol=1e-6)  # north, level: identity
    assert out.linear_acceleration.z == pytest.approx(-earth.normal_gravity(
        math.radians(LAT_DEG)), rel=1e-9)  # FRD: gravity reaction on -z


# ------------------------------------------------------------------ services
INVALID_HEADINGS = [(math.nan, 0.1, 'finite'), (math.inf, 0.1, 'finite'),
                    (400.0, 0.1, '[-360, 360]'), (-360.5, 0.1, '[-360, 360]'),
                    (10.0, 0.0, 'sigma_deg'), (10.0, -1.0, 'sigma_deg'),
                    (10.0, math.nan, 'sigma_deg'), (10.0, math.inf, 'sigma_deg')]


def test_invalid_set_heading_is_refused_and_changes_nothing(harness):
    h = harness()
    h.feed(ideal_imu(30.0, 350))
    before = h.status[-1]
    for heading, sigma, reason in INVALID_HEADINGS:
        response = h.call(SetHeading, 'set_heading', SetHeading.Request(heading_deg=heading,
                                                                        sigma_deg=sigma))
        assert not response.success and reason in response.message, (heading, sigma)
        assert response.message.startswith('rejected')
    assert not h.node._live.aligner.heading_aided
    h.feed(ideal_imu(30.0, 100, T0_NS + 350 * 10_000_000))
    assert not h.status[-1].heading_aided
    assert h.status[-1].heading_sigma_deg == pytest.approx(before.heading_sigma_deg, rel=0.2)


def test_set_heading_clear_and_reset(harness):
    h = harness(heading_model='white')
    stored = h.call(SetHeading, 'set_heading', SetHeading.Request(heading_deg=30.0,
                                                                  sigma_deg=0.05))
    assert stored.success and 'stored' in stored.message  # no data yet: applied at fine start
    h.feed(ideal_imu(30.0, 800))
    assert h.status[-1].heading_aided
    assert h.status[-1].heading_sigma_deg < 0.05  # white reference: below its own sigma
    replaced = h.call(SetHeading, 'set_heading', SetHeading.Request(heading_deg=30.0,
                                                                    sigma_deg=0.1))
    assert replaced.success and 'replaced' in replaced.message
    cleared = h.call(Trigger, 'clear_heading', Trigger.Request())
    assert cleared.success and 'stopped' in cleared.message
    assert h.call(Trigger, 'clear_heading', Trigger.Request()).message == \
        'no heading reference was in use'
    h.feed(ideal_imu(30.0, 100, T0_NS + 800 * 10_000_000))
    assert not h.status[-1].heading_aided
    reset = h.call(Trigger, 'reset', Trigger.Request())
    assert reset.success and 'restarted' in reset.message
    h.spin_until(lambda: h.status[-1].phase == AlignmentStatus.PHASE_WAITING_FOR_DATA, 2.0)
    assert h.status[-1].phase == AlignmentStatus.PHASE_WAITING_FOR_DATA
    assert math.isnan(h.status[-1].heading_deg)  # not estimated after the reset
    assert h.node._live.counters()['resets'] == 1


def test_heading_topic(harness):
    h = harness()
    h.feed(ideal_imu(30.0, 350))

    def pose(yaw_enu_deg, variance, xyzw=None):
        msg = PoseWithCovarianceStamped()
        q = xyzw or Rotation.from_euler('z', yaw_enu_deg, degrees=True).as_quat()
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q)
        msg.pose.covariance[35] = variance
        return msg

    for bad in (pose(60.0, 0.0), pose(60.0, -1e-4), pose(60.0, math.nan),
                pose(0.0, 1e-4, [math.nan, 0.0, 0.0, 1.0]), pose(0.0, 1e-4, [0.0] * 4)):
        h.heading_pub.publish(bad)
    assert h.spin_until(lambda: h.node._monitor.heading_rejected == 5, 3.0)
    assert not h.node._live.aligner.heading_aided
    sigma = math.radians(0.05)
    for _ in range(3):
        h.heading_pub.publish(pose(60.0, sigma ** 2))  # ENU yaw 60 = heading 30 deg
    assert h.spin_until(lambda: h.node._monitor.heading_accepted == 3, 3.0)
    h.feed(ideal_imu(30.0, 500, T0_NS + 350 * 10_000_000))
    last = h.status[-1]
    assert last.heading_aided and last.heading_deg == pytest.approx(30.0, abs=1e-3)
    assert last.heading_sigma_deg < 0.06
    d = values(h.next_diagnostics()['input'])
    assert d['heading_messages_accepted'] == '3' and d['heading_messages_rejected'] == '5'
    h.node.set_parameters([Parameter('heading_topic_sigma_floor_deg', value=2.0)])
    h.heading_pub.publish(pose(60.0, sigma ** 2))
    assert h.spin_until(lambda: h.node._monitor.heading_accepted == 4, 3.0)
    assert h.node._live._heading[2] == pytest.approx(math.radians(2.0))  # raised to the floor


# ------------------------------------------------------------------ bad input
def test_every_bad_input_case_is_counted_and_survived(harness, monkeypatch):
    h = harness()
    good = ideal_imu(90.0, 400)
    h.feed(good)
    n_out = len(h.out)
    last = good[-1]
    t_last = messages.ns_from_stamp(last.header.stamp)

    def sample(dt_ns, frame_id='imu_link', accel=None):
        m = ideal_imu(90.0, 1, t_last + dt_ns, frame_id=frame_id)[0]
        if accel is not None:
            m.linear_acceleration.x = accel
        return m

    bad = [sample(10_000_000, accel=math.nan),  # non-finite
           sample(10_000_000, accel=math.inf),
           sample(10_000_000, accel=1e4),  # implausible
           sample(-t_last),  # zero stamp
           sample(0),  # duplicate
           sample(-5_000_000),  # out of order (within time_jump_back_s)
           b'\x00\x01\x00\x00garbage']  # not an Imu
    h.feed(bad)
    assert len(h.out) == n_out  # nothing published for rejected samples
    d = values(h.next_diagnostics()['input'])
    assert (d['rejected_non_finite'], d['rejected_implausible'], d['rejected_zero_stamp'],
            d['rejected_duplicate'], d['rejected_out_of_order'],
            d['rejected_undecodable']) == ('2', '1', '1', '1', '1', '1')
    # A gap: the filter intervals restart, the solution stays, imu/data goes on.
    h.feed([sample(3_000_000_000)])
    assert len(h.out) == n_out + 1
    assert h.node._live.counters()['gaps'] == 1
    # An unexpected exception inside the callback: logged, counted, the node goes on.
    original = h.node._live.feed
    monkeypatch.setattr(h.node._live, 'feed', lambda *a: 1 / 0)
    h.feed([sample(3_010_000_000)])
    monkeypatch.setattr(h.node._live, 'feed', original)
    h.feed([sample(3_020_000_000)])
    assert len(h.out) == n_out + 2
    # A backward jump (looping bag): the alignment restarts from coarse alignment.
    h.feed([sample(-60_000_000_000)])
    assert h.status[-1].phase == AlignmentStatus.PHASE_WAITING_FOR_DATA or \
        h.status[-1].phase == AlignmentStatus.PHASE_COARSE
    assert h.node._live.counters()['time_jumps'] == 1 and h.node._live.counters()['resets'] == 1
    h.feed([sample(-60_000_000_000 + 10_000_000)])
    assert len(h.out) == n_out + 2  # nothing until fine alignment again
    # A changed frame_id: warning, restart.
    h.feed([sample(-60_000_000_000 + 20_000_000, frame_id='other_imu')])
    diag = h.next_diagnostics()
    d = values(diag['input'])
    assert (d['time_jumps'], d['gaps'], d['frame_id_changes'], d['callback_errors'],
            d['resets']) == ('1', '1', '1', '1', '2')
    assert d['frame_id'] == 'other_imu' and d['messages_received'] == str(400 + 7 + 6)
    assert diag['input'].level in (WARN, ERROR)  # events in the window


def test_repeated_rejections_and_no_data_are_errors(harness):
    h = harness(no_data_timeout_s=0.5)
    msgs = ideal_imu(90.0, 50)
    for m in msgs[25:]:
        m.angular_velocity.z = math.nan
    t_fed = time.monotonic()
    h.feed(msgs)
    diag = h.next_diagnostics()
    assert diag['input'].level == ERROR and 'repeated rejections' in diag['input'].message
    h.diagnostics_until(lambda d: d['input'].message.startswith('no IMU data'), 4.0)
    assert time.monotonic() - t_fed >= 0.5  # not before no_data_timeout_s of silence
    assert h.diag[-1]['input'].level == ERROR
    assert h.diag[-1]['alignment'].level == WARN  # not aligned
    assert h.diag[-1]['recorder'].level == OK and values(h.diag[-1]['recorder'])['state'] == 'off'


def test_aligned_diagnostics_are_ok_with_floors(harness):
    # grade paper pinned: the floors are Table 1's (noise auto would classify noise-free data
    # as the quietest class)
    h = harness(aligned_heading_sigma_deg=5.0, expected_rate_hz=100.0, grade='paper')
    h.feed(ideal_imu(90.0, 600))
    diag = h.next_diagnostics()
    a = values(diag['alignment'])
    assert diag['alignment'].level == OK and a['phase'] == 'aligned'
    floors = report.floors(align_config.alignment_config({'latitude_deg': LAT_DEG,
                                                          'grade': 'paper'}))
    assert float(a['heading_floor_deg']) == pytest.approx(floors['heading_floor_deg'], rel=1e-5)
    assert float(a['tilt_floor_deg']) == pytest.approx(floors['tilt_floor_deg'], rel=1e-5)
    d = values(diag['input'])
    assert d['rate_expected_hz'] == '100' and d['expected_rate_source'] == 'parameter'


def test_low_rate_is_a_warning(harness):
    h = harness(expected_rate_hz=200.0)
    h.feed(ideal_imu(90.0, 300))
    diag = h.next_diagnostics()['input']
    assert diag.level == WARN and diag.message.startswith('low rate: 100.0 Hz'), diag.message
    assert float(values(diag)['rate_measured_hz']) == pytest.approx(100.0)


def test_publish_tf(harness):
    h = harness(publish_tf=True)
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:  # no wheel: the node says so once and aligns without TF
        h.feed(ideal_imu(90.0, 400))
        assert not h.node._tf.active and len(h.out) == 100
        return
    tfs = []
    h.tester.create_subscription(TFMessage, '/tf', tfs.append, 100)
    h.feed(ideal_imu(90.0, 400))
    assert h.spin_until(lambda: tfs, 2.0)
    t = tfs[-1].transforms[0]
    assert (t.header.frame_id, t.child_frame_id) == ('enu', 'imu_link')
    r = t.transform.rotation
    assert np.allclose([r.x, r.y, r.z, r.w], [0.0, 0.0, 0.0, 1.0], atol=1e-6)


# ------------------------------------------------------------------ parameters
def test_parameters_validated_on_set(harness):
    h = harness()
    client = h.tester.create_client(SetParameters, f'{h.name}/set_parameters')
    assert client.wait_for_service(timeout_sec=5.0)

    def set_remote(name, value):
        future = client.call_async(SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()]))
        h.executor.spin_until_future_complete(future, timeout_sec=5.0)
        return future.result().results[0]

    for name, value, text in [('latitude_deg', 91.0, 'range'), ('latitude_deg', 'x', 'number'),
                              ('filter_period_s', 0.0, 'within'),
                              ('heading_model', 'pink', 'must be one of'),
                              ('grade', 'gold', 'grade'), ('zupt_sigma_mps', math.nan, 'range'),
                              ('world_frame', 'ned', 'read-only'),
                              ('record_path', '/tmp/x.mcap', 'read-only')]:
        result = set_remote(name, value)
        assert not result.successful and text in result.reason, (name, result.reason)
    assert h.node._live.counters()['resets'] == 0
    h.feed(ideal_imu(90.0, 350))
    assert set_remote('filter_period_s', 2).successful  # an integer for a float: accepted
    assert h.node._live.config.filter_period_s == 2.0
    assert h.node._live.counters()['resets'] == 1  # the alignment restarted
    assert h.status[-1].phase == AlignmentStatus.PHASE_WAITING_FOR_DATA
    assert set_remote('expected_rate_hz', 100.0).successful  # live, no restart
    assert h.node._live.counters()['resets'] == 1


def test_missing_latitude_does_not_start():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:  # wait_for_fix false: no NavSatFix may give the site either (test_fix_node.py)
        with pytest.raises(StartupError, match='latitude_deg'):
            FineAlignmentNode(context=context,
                              cli_args=['--ros-args', '-r', f'__node:=fa_{uuid.uuid4().hex[:6]}'],
                              parameter_overrides=[Parameter('wait_for_fix', value=False)])
    finally:
        context.try_shutdown()


def test_config_yaml_lists_every_parameter_with_its_default():
    yaml = pytest.importorskip('yaml')
    from insalign_ros.node import params as node_params
    path = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'fine_alignment.yaml'
    text = path.read_text()
    assert text == node_params.yaml_text(), 'regenerate: python -m insalign_ros.node.params'
    params = yaml.safe_load(text)['fine_alignment']['ros__parameters']
    for option in node_params.ALL_OPTIONS:
        if option.default is None:
            assert f'# {option.name}:' in text  # required, shown commented out
        else:
            assert params[option.name] == option.default, option.name


# ------------------------------------------------------------------ recording
def test_recording_reads_back_with_rosbags(harness, tmp_path):
    highlevel = pytest.importorskip('rosbags.highlevel')
    h = harness(record_path=str(tmp_path) + '/')
    h.feed(ideal_imu(90.0, 400))
    h.next_diagnostics()
    h.feed(ideal_imu(90.0, 10, T0_NS + 400 * 10_000_000))
    h.close()  # closes the recorder: summary written
    (path,) = tmp_path.glob(f'{h.name}_*.mcap')
    counts = {}
    with highlevel.AnyReader([path]) as bag:
        for conn, _, data in bag.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == f'{h.ns}/imu/data':
                last = bag.deserialize(data, conn.msgtype)
    assert counts[f'{h.ns}/imu/data_raw'] == 410
    assert counts[f'{h.ns}/imu/data'] == 110
    assert counts[f'{h.ns}/{h.name}/status'] >= 1 and counts['/diagnostics'] >= 1
    assert np.allclose([last.orientation.x, last.orientation.y, last.orientation.z,
                        last.orientation.w], quat(h.out[-1]), atol=0)


def test_unwritable_record_path_keeps_the_filter_running(harness, tmp_path):
    h = harness(record_path=str(tmp_path / 'missing_dir' / 'out.mcap'))
    h.feed(ideal_imu(90.0, 400))
    assert len(h.out) == 100  # the alignment runs anyway
    diag = h.next_diagnostics()['recorder']
    assert diag.level == ERROR and 'No such file' in diag.message
    assert values(diag)['state'] == 'failed'


def test_disk_full_stops_recording_once(harness, tmp_path, monkeypatch):
    from insalign_ros.bag import writer as writer_module
    from insalign_ros.node import recorder as recorder_module
    monkeypatch.setattr(recorder_module, 'FLUSH_PERIOD_S', 0.05)  # the next flush comes soon
    h = harness(record_path=str(tmp_path / 'full.mcap'))
    h.feed(ideal_imu(90.0, 150))
    errors = []
    h.node._recorder._on_error = errors.append

    def full(fd, data, offset):
        raise OSError(errno.ENOSPC, 'No space left on device')

    monkeypatch.setattr(writer_module.os, 'pwrite', full)
    h.feed(ideal_imu(90.0, 350, T0_NS + 150 * 10_000_000))
    assert h.spin_until(lambda: h.node._recorder.state == 'failed', 5.0)  # next flush fails
    h.feed(ideal_imu(90.0, 100, T0_NS + 500 * 10_000_000))
    monkeypatch.undo()
    assert len(h.out) == 300  # the alignment goes on
    assert len(errors) == 1 and 'No space left' in errors[0]  # reported once
    diag = h.next_diagnostics()['recorder']
    assert diag.level == ERROR and 'No space left' in diag.message


# ------------------------------------------------------------------ same as insalign align
def test_node_equals_insalign_align_on_the_same_bag(harness, tmp_path):
    bag = tmp_path / 'sim.mcap'
    assert cli_main.main(['sim', '-o', str(bag), '--duration-s', '40', '--rate-hz', '100',
                          '--heading-deg', '30', '--seed', '5']) == 0
    data, _ = read_imu(bag)
    config = align_config.alignment_config({'latitude_deg': LAT_DEG})
    expected = align_arrays(data, config)
    h = harness(coarse_duration_s=10.0)
    raw = [bytes(cdr) for _, _, _, cdr in iter_bag(bag, topics=['/imu/data_raw'])]
    assert len(raw) == data['stamp_ns'].size == 4000
    h.feed(raw)
    status, summary = h.status[-1], expected['summary']
    # One status per solution, as many as the command's; when the feed takes longer than the
    # node's 1-s tick (a loaded machine), the tick adds waiting statuses (NaN attitude)
    # before the first solution, never after it.
    solved = [math.isfinite(s.roll_sigma_deg) for s in h.status]
    assert [s.elapsed_s for s, ok in zip(h.status, solved) if ok] == pytest.approx(
        [report.summary_of(x, config).elapsed_s for x in expected['solutions']], abs=1e-9)
    assert all(solved[solved.index(True):])
    assert all(s.phase < AlignmentStatus.PHASE_ALIGNED and math.isnan(s.roll_deg)
               for s, ok in zip(h.status, solved) if not ok)
    for name in ('roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
                 'heading_sigma_deg', 'last_nis', 'elapsed_s'):
        assert getattr(status, name) == pytest.approx(summary[name], abs=1e-9), name
    for name, key in (('gyro_bias', 'gyro_bias_radps'), ('accel_bias', 'accel_bias_mps2')):
        v = getattr(status, name)
        assert np.allclose([v.x, v.y, v.z], summary[key], rtol=0, atol=1e-12), name
    outputs = report.output_arrays(expected['solutions'][-1:])
    assert np.allclose(quat(h.out[-1]), outputs['orientation_xyzw'][0], rtol=0, atol=1e-9)
    # Chunking changes the rounding of the increments (1e-17); the covariance agrees to 1e-9
    # of its scale (its near-zero off-diagonal terms only to that, not relatively).
    cov = outputs['orientation_covariance'][0]
    assert np.allclose(h.out[-1].orientation_covariance, cov, rtol=1e-9,
                       atol=1e-9 * np.abs(cov).max())
