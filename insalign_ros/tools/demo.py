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
``make demo``: the live two-node alignment, case 1 (ZUPT + zero rate) then case 2 (+ heading).

Two processes in a ROS domain of their own (loopback discovery only): ``imu_sim`` publishes a
static paper-grade IMU (Table 1) on ``imu/data_raw`` and the simulated time on ``/clock``,
``time_scale`` times faster than real time; ``fine_alignment`` (``use_sim_time:=true``)
aligns it and records to an MCAP bag. This process watches ``/fine_alignment/status``, prints
a line every 10 s of simulated time, and half way through calls
``/fine_alignment/set_heading`` with the true heading plus a small offset (sigma 0.1 deg):
before, the heading comes from gyrocompassing alone (case 1 of the paper); after, from the
reference too (case 2). At the end both nodes are stopped with SIGINT and a table compares the
truth with the estimates of both cases.

``--north-finding``: a tactical-grade IMU instead, its heading from the growing gyrocompass,
turned 180 deg in place at half time instead of the set_heading call (two-position alignment).

Usage: ``python -m insalign_ros.tools.demo [--quick] [--north-finding] [--record BAG.mcap]
[--time-scale X] [--duration-s S] [--heading-at-s S] [--verbose]``. Exit code 0 only if every
step worked.
"""

import argparse
import math
import os
import signal
import sys
import time

from insalign_ros.tools import ros_process
from insalign_ros.tools.demo_monitor import ALIGN_NODE, Monitor

REPO = ros_process.REPO
DEFAULT_RECORD = REPO / 'bags' / 'demo.mcap'
SITE = {'latitude_deg': 35.7, 'longitude_deg': 51.4, 'height_m': 1190.0}
TRUTH = {'roll_deg': 1.0, 'pitch_deg': -2.0, 'heading_deg': 137.0}
SIM = {'grade': 'paper', 'seed': 1, 'rate_hz': 100.0, 'start_time_s': 1_700_000_000.0,
       'publish_clock': True, 'publish_truth': True}
HEADING_OFFSET_DEG = 0.05
"""The reference heading given in case 2 is off the truth by this much [deg]."""
HEADING_SIGMA_DEG = 0.1
PRINT_EVERY_S = 10.0
HOLD_TIME_SCALE = 0.05
"""The sim's time_scale until the node has received its first sample."""
NODE_START_TIMEOUT_S = 60.0
PHASES = {0: 'WAITING', 1: 'COARSE', 2: 'FINE', 3: 'ALIGNED'}
MIN_PROCESSED_SHARE = 0.9
"""Below this share of the published samples processed, the demo warns of drops."""
NODE_MODULE = 'insalign_ros.node.fine_alignment'
SIM_MODULE = 'sim_node.imu_sim_node'
SIM_NODE = 'imu_sim'


class DemoError(RuntimeError):
    """A step of the demo failed (message printed, exit code 1)."""


def parse_args(argv):
    parser = argparse.ArgumentParser(prog='python -m insalign_ros.tools.demo',
                                     description=__doc__.split('\n\n')[0].replace('``', ''))
    parser.add_argument('--quick', action='store_true',
                        help='120 s of simulated time (heading given at 60 s)')
    parser.add_argument('--duration-s', type=float, default=None, metavar='S',
                        help='simulated time [s] (default 600; --quick 120)')
    parser.add_argument('--heading-at-s', type=float, default=None, metavar='S',
                        help='simulated time of the set_heading call [s] (default: half way)')
    parser.add_argument('--time-scale', type=float, default=None, metavar='X',
                        help='simulated seconds per wall second (default 10)')
    parser.add_argument('--record', default=None, metavar='BAG.mcap',
                        help=f'bag the node records (default {DEFAULT_RECORD})')
    parser.add_argument('--verbose', '-v', action='store_true', help="show the nodes' logs")
    parser.add_argument('--north-finding', action='store_true',
                        help='tactical IMU turned 180 deg at half time (no set_heading)')
    args = parser.parse_args(argv)
    args.duration_s = args.duration_s or (120.0 if args.quick else 600.0)
    args.time_scale = args.time_scale or 10.0
    if args.heading_at_s is None:
        args.heading_at_s = args.duration_s / 2.0
    if not (args.duration_s > 0 and args.time_scale > 0
            and 0 < args.heading_at_s < args.duration_s):
        parser.error('need duration_s > 0, time_scale > 0 and 0 < heading_at_s < duration_s')
    args.record = os.path.abspath(args.record or DEFAULT_RECORD)
    return args


def wrap_deg(angle):
    """Angle in (-180, 180] [deg]."""
    return -((-angle + 180.0) % 360.0 - 180.0)


def motion_scenario(heading_at_s):
    """
    Return the moves of case 1, as the sim's ``motion`` option, and their description.

    A knock at a third of case 1, then a 20 s drive (5 s at 0.5 m/s^2, 10 s at 2.5 m/s turning
    90 deg left, 5 s braking) and a turn in place back to the start heading, so that the
    truth in the table is the same for both cases. Too short a case 1 gets the knock only.
    """
    knock_s, drive_s = heading_at_s / 3.0, heading_at_s / 2.0
    segments = [f'knock,at={knock_s:g},accel_mps2=1.5,yaw_deg=10']
    text = f'knock at {knock_s:.0f} s'
    if drive_s + 27.0 < heading_at_s - 2.0 and knock_s + 3.0 < drive_s:
        segments += [f'drive,at={drive_s:g},duration_s=5,accel_mps2=0.5',
                     'drive,duration_s=10,turn_deg=-90',
                     'drive,duration_s=5,accel_mps2=-0.5',
                     f'turn,at={drive_s + 22.0:g},duration_s=5,angle_deg=90']
        text += (f', drive {drive_s:.0f}-{drive_s + 20.0:.0f} s (90 deg left), turn back '
                 f'{drive_s + 22.0:.0f}-{drive_s + 27.0:.0f} s')
    return ';'.join(segments), text


def status_line(t_s, status, note=''):
    """One live line: sim time, phase, roll/pitch/heading +- sigma."""
    s = status
    phase = PHASES.get(s.phase, str(s.phase))
    case = 'case 2' if s.heading_aided else 'case 1'
    if s.phase < s.PHASE_FINE or not math.isfinite(s.heading_deg):
        return f'  t = {t_s:5.0f} s  {phase:8s} {case}  {s.message}{note}'
    aid = (f'  zero-rate aid {s.zero_rate_sigma_urad:.2g} urad' if s.zero_rate_active
           else '  zero-rate aid off')
    return (f'  t = {t_s:5.0f} s  {phase:8s} {case}  roll {s.roll_deg:8.4f} +- '
            f'{s.roll_sigma_deg:.4f}  pitch {s.pitch_deg:8.4f} +- {s.pitch_sigma_deg:.4f}  '
            f'heading {s.heading_deg:9.4f} +- {s.heading_sigma_deg:.4f} deg{aid}{note}')


def snapshot(status):
    """{name: (estimate, sigma)} of roll, pitch, heading [deg]."""
    return {name: (getattr(status, f'{name}_deg'), getattr(status, f'{name}_sigma_deg'))
            for name in ('roll', 'pitch', 'heading')}


def result_table(case1, case2, t1, t2, turn_deg=0.0) -> str:
    """Tabulate true vs estimated attitude of both cases (case 2 turned by ``turn_deg``)."""
    label = f'turned {turn_deg:g} deg' if turn_deg else '+ heading'
    head = (f'{"":8s} {"true":>9s} | {f"case 1, ZUPT + zero rate (t = {t1:.0f} s)":^36s} | '
            f'{f"case 2, {label} (t = {t2:.0f} s)":^36s}')
    sub = (f'{"[deg]":8s} {"":>9s} | {"estimate":>10s} {"sigma":>8s} {"error":>8s} {"err/sig":>7s}'
           f' | {"estimate":>10s} {"sigma":>8s} {"error":>8s} {"err/sig":>7s}')
    lines = [head, sub, '-' * len(sub)]
    for name in ('roll', 'pitch', 'heading'):
        true = TRUTH[f'{name}_deg']
        row = f'{name:8s} {true:9.4f}'
        for case in (case1, case2):
            if case is case2 and name == 'heading':
                true = (true + turn_deg) % 360.0
            est, sigma = case[name]
            err = wrap_deg(est - true)
            ratio = err / sigma if sigma > 0 else math.nan
            row += f' | {est:10.4f} {sigma:8.4f} {err:+8.4f} {ratio:+7.2f}'
        lines.append(row)
    return '\n'.join(lines)


def _echo_factory(verbose):
    def echo(label, stream, line):
        if verbose or ' ERROR' in line or '[ERROR]' in line or 'Traceback' in line:
            print(f'    [{label}] {line}', flush=True)
    return echo


class Demo:
    """The demo's steps; every failure raises DemoError."""

    def __init__(self, args):
        self.args = args
        self.processes = {}
        self.monitor = None
        self.domain_id = None

    # -------------------------------------------------------------- processes
    def start(self, key, module, name, params):
        env = ros_process.ros_environment(self.domain_id)
        env.setdefault('OPENBLAS_NUM_THREADS', '1')  # 3x3 algebra: BLAS threads only spin
        self.processes[key] = ros_process.RosProcess.node(
            module, name, ros_process.parameter_args(params), env=env, label=name,
            echo=_echo_factory(self.args.verbose))

    def check_alive(self, key, allow_exit_zero=False):
        process = self.processes[key]
        code = process.returncode
        if code is None or (allow_exit_zero and code == 0):
            return
        raise DemoError(f'{process.label} exited with code {code}; its last output:\n'
                        + _indent(process.tail(20) or process.tail(20, 'stdout')))

    def stop_all(self):
        codes = {}
        for key in reversed(list(self.processes)):
            process = self.processes[key]
            codes[process.label] = process.stop(signal.SIGINT, timeout_s=15.0)
        return codes

    # -------------------------------------------------------------- steps
    def run(self):
        a = self.args
        wall0 = time.monotonic()
        print(f'insalign demo: live static fine alignment, {a.duration_s:g} s of simulated time '
              f'at {a.time_scale:g}x real time (about {a.duration_s / a.time_scale:.0f} s)')
        self.domain_id = ros_process.free_domain_id()
        print(f'  ROS_DOMAIN_ID={self.domain_id}, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST')
        self.monitor = Monitor(self.domain_id)
        os.makedirs(os.path.dirname(a.record), exist_ok=True)
        if os.path.exists(a.record):
            os.remove(a.record)
        grade = 'tactical' if a.north_finding else SIM['grade']
        node_params = dict(SITE, grade=grade, use_sim_time=True, record_path=a.record)
        self.start('node', NODE_MODULE, ALIGN_NODE, node_params)
        print(f'  started {ALIGN_NODE} (pid {self.processes["node"].pid}): latitude '
              f'{SITE["latitude_deg"]} deg, use_sim_time, recording to {a.record}')
        self.wait_for_node()
        motion, self.motion_text = motion_scenario(a.heading_at_s)
        if a.north_finding:
            motion = f'index,at={a.heading_at_s:g},angle_deg=180'
            self.motion_text = f'turned 180 deg in place at {a.heading_at_s:.0f} s'
        sim_params = dict(SIM, **SITE, **TRUTH, time_scale=HOLD_TIME_SCALE,
                          duration_s=a.duration_s, motion=motion, grade=grade)
        self.start('sim', SIM_MODULE, SIM_NODE, sim_params)
        print(f'  started {SIM_NODE} (pid {self.processes["sim"].pid}): {SIM["grade"]}-grade '
              f'IMU at {SIM["rate_hz"]:g} Hz, true roll {TRUTH["roll_deg"]:g}, pitch '
              f'{TRUTH["pitch_deg"]:g}, heading {TRUTH["heading_deg"]:g} deg, seed {SIM["seed"]}')
        self.wait_for_first_sample()
        self.set_time_scale(a.time_scale)
        print('\ncase 1: zero-velocity updates and the zero-angular-rate aid (zero_rate auto: '
              'at rest the attitude is constant, its noise identified from the data); the '
              'heading comes from gyrocompassing (Earth rate); the IMU is moved: '
              f'{self.motion_text}.')
        case1, case2, t1, t2 = self.watch()
        codes = self.stop_all()
        bad = {label: code for label, code in codes.items() if code != 0}
        print('\nstopped both nodes with SIGINT: exit codes '
              + ', '.join(f'{label} {code}' for label, code in codes.items()))
        if bad:
            raise DemoError(f'a node did not exit cleanly: {bad}')
        print(f'\nresult (paper-grade IMU, latitude {SITE["latitude_deg"]} deg; '
              f'reference heading {TRUTH["heading_deg"] + HEADING_OFFSET_DEG:g} +- '
              f'{HEADING_SIGMA_DEG:g} deg given at t = {a.heading_at_s:.0f} s):')
        print(result_table(case1, case2, t1, t2, 180.0 if a.north_finding else 0.0))
        print(f'motion in case 1 ({self.motion_text}): {self.monitor.motion_events} motion '
              f'events seen, {self.monitor.restarts} restarts; imu/data kept flowing')
        last = self.monitor.status
        published = int(round(a.duration_s * SIM['rate_hz']))
        print(f'theoretical floors: heading {last.heading_floor_deg:.4f} deg, tilt '
              f'{last.tilt_floor_deg:.4f} deg; IMU samples: {last.samples_processed} of '
              f'{published} processed ({last.samples_processed / published:.0%}), '
              f'{last.samples_rejected} rejected')
        if last.samples_processed < MIN_PROCESSED_SHARE * published:
            print(f'warning: the node processed only {last.samples_processed / published:.0%} '
                  'of the samples (best-effort drops: the machine is too slow for '
                  f'--time-scale {a.time_scale:g})')
        if not all(math.isfinite(v) for case in (case1, case2) for pair in case.values()
                   for v in pair):
            raise DemoError('the node reported a non-finite attitude or sigma')
        self.print_bag()
        from insalign_ros.cli.plot import plot_bag  # the picture, beside the bag
        print('  plot: ' + plot_bag(a.record, latitude_deg=SITE['latitude_deg'],
                                    gyro_arw_dpsh=0.01))  # the paper grade's ARW
        print(f'\ndemo finished in {time.monotonic() - wall0:.0f} s')

    def wait_for_node(self):
        end = time.monotonic() + NODE_START_TIMEOUT_S
        while time.monotonic() < end:
            self.check_alive('node')
            if self.monitor.set_heading.service_is_ready():
                return
            self.monitor.spin(0.1)
        raise DemoError(f'{ALIGN_NODE} did not offer /{ALIGN_NODE}/set_heading within '
                        f'{NODE_START_TIMEOUT_S:g} s')

    def wait_for_first_sample(self):
        """Hold the sim nearly still until the node has its data (discovery takes seconds)."""
        m = self.monitor
        end = time.monotonic() + NODE_START_TIMEOUT_S
        while time.monotonic() < end:
            self.check_alive('node')
            self.check_alive('sim')
            if m.status is not None and m.status.samples_processed > 0:
                return
            m.spin(0.05)
        raise DemoError(f'{ALIGN_NODE} received no IMU sample from {SIM_NODE} within '
                        f'{NODE_START_TIMEOUT_S:g} s')

    def set_time_scale(self, time_scale):
        """Set the sim's ``time_scale`` through its parameter service."""
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        m = self.monitor
        client = m.node.create_client(SetParameters, f'/{SIM_NODE}/set_parameters')
        if not client.wait_for_service(timeout_sec=NODE_START_TIMEOUT_S):
            raise DemoError(f'/{SIM_NODE}/set_parameters is not available')
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=time_scale)
        future = client.call_async(SetParameters.Request(
            parameters=[Parameter(name='time_scale', value=value)]))
        end = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < end:
            m.spin(0.05)
        results = future.result().results if future.done() else None
        if not results or not results[0].successful:
            raise DemoError(f'could not set {SIM_NODE} time_scale: '
                            f'{results[0].reason if results else "no answer"}')
        print(f'  {ALIGN_NODE} receives {SIM_NODE}: simulated time now runs at '
              f'{time_scale:g}x real time')

    def watch(self):
        """Follow the alignment to the end; returns both cases' snapshots and times."""
        a, m = self.args, self.monitor
        t0_ns = int(SIM['start_time_s'] * 1e9)
        limit = time.monotonic() + NODE_START_TIMEOUT_S + 3.0 * a.duration_s / a.time_scale
        next_print, future, case1, t1 = PRINT_EVERY_S, None, None, None
        while True:
            if time.monotonic() > limit:
                raise DemoError('the alignment did not reach the end in time')
            m.spin(0.02)
            self.check_alive('node')
            self.check_alive('sim', allow_exit_zero=True)
            t_s = (self._status_time(t0_ns) if m.clock_ns is None
                   else (m.clock_ns - t0_ns) / 1e9)
            if m.status is not None and t_s >= next_print - 1e-6:
                print(status_line(self._status_time(t0_ns), m.status), flush=True)
                next_print = (math.floor(t_s / PRINT_EVERY_S + 1e-6) + 1) * PRINT_EVERY_S
            if future is None and t_s >= a.heading_at_s:
                if m.status is None:
                    raise DemoError(f'no /{ALIGN_NODE}/status received by t = {t_s:.0f} s')
                if m.status.phase < m.status.PHASE_FINE:
                    raise DemoError(f'no fine alignment by t = {t_s:.0f} s (phase '
                                    f'{PHASES.get(m.status.phase)}, {m.status.samples_processed}'
                                    ' samples processed): the node does not keep up with '
                                    'the input; try a lower --time-scale')
                case1, t1 = snapshot(m.status), self._status_time(t0_ns)
                future = True if a.north_finding else self.call_set_heading()
            if future is not None and future is not True and future.done():
                self.report_set_heading(future)
                future = True
            if self.processes['sim'].returncode == 0:
                break
        if future is not True:
            raise DemoError('the set_heading call did not complete')
        self.wait_final_status(t0_ns)
        return case1, snapshot(m.status), t1, self._status_time(t0_ns)

    def _status_time(self, t0_ns):
        """Sim time of the latest status [s]: its stamp, or /clock before the first sample."""
        m = self.monitor
        stamp_ns = (0 if m.status is None
                    else m.status.header.stamp.sec * 1_000_000_000 + m.status.header.stamp.nanosec)
        if stamp_ns == 0:
            stamp_ns = m.clock_ns if m.clock_ns is not None else t0_ns
        return (stamp_ns - t0_ns) / 1e9

    def call_set_heading(self):
        heading = TRUTH['heading_deg'] + HEADING_OFFSET_DEG
        print(f'\ncase 2: calling /{ALIGN_NODE}/set_heading heading_deg={heading:g} '
              f'sigma_deg={HEADING_SIGMA_DEG:g} (true heading + {HEADING_OFFSET_DEG:g} deg)',
              flush=True)
        request = self.monitor.SetHeading.Request(heading_deg=heading,
                                                  sigma_deg=HEADING_SIGMA_DEG)
        return self.monitor.set_heading.call_async(request)

    def report_set_heading(self, future):
        response = future.result()
        if response is None or not response.success:
            raise DemoError(f'set_heading refused: {getattr(response, "message", None)}')
        print(f'  -> accepted: {response.message}', flush=True)

    def wait_final_status(self, t0_ns, timeout_s=10.0):
        """After the sim's last sample, wait for the status that covers it."""
        end_s = self.args.duration_s - 1.5
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and self._status_time(t0_ns) < end_s:
            self.check_alive('node')
            self.monitor.spin(0.05)
        self.monitor.spin(0.3)
        print(status_line(self._status_time(t0_ns), self.monitor.status, '  (last)'))

    def print_bag(self):
        from insalign_ros.bag.reader import BagReadError, bag_summary
        from insalign_ros.cli.info import format_info

        path = self.args.record
        try:
            summary = bag_summary(path)
        except BagReadError as err:
            raise DemoError(f'the recorded bag cannot be read: {err}') from None
        shown = os.path.relpath(path) if path.startswith(os.getcwd() + os.sep) else path
        print(f'\nbag: {path}\n  insalign info {shown}:')
        print(_indent(format_info(summary).strip('\n')))

    def close(self):
        for process in self.processes.values():
            if process.running():
                process.stop(signal.SIGINT, timeout_s=10.0)
        if self.monitor is not None:
            self.monitor.close()


def _indent(text, prefix='    '):
    return '\n'.join(prefix + line for line in text.splitlines())


def main(argv=None) -> int:
    """Run the demo; exit code (0: every step worked)."""
    args = parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    demo = Demo(args)
    try:
        demo.run()
        return 0
    except DemoError as err:
        print(f'\ndemo: FAILED: {err}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('\ndemo: interrupted', file=sys.stderr)
        return 130
    finally:
        demo.close()


if __name__ == '__main__':
    sys.exit(main())
