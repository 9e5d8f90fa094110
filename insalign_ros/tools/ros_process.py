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
Run ROS 2 nodes and tools as subprocesses: isolated environment, clean stop, output kept.

Used by the demo and by the tests that need several processes. There is no ``launch`` on the
PyPI wheels, so this is the small part of it we need:

- :func:`ros_environment` gives a child environment with loopback-only discovery
  (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), a ``ROS_DOMAIN_ID`` of our choice, an
  ``AMENT_PREFIX_PATH`` and this checkout on ``PYTHONPATH``;
- :func:`free_domain_id` picks a domain id in which no other participant answers;
- :class:`RosProcess` starts ``python -m module --ros-args -r __node:=name -p k:=v ...`` (or
  any command), drains stdout/stderr in background threads (a chatty node never blocks on
  a full pipe), and stops with SIGINT, waiting for the exit code. Never wrap a node in
  ``timeout(1)``: it exits 124 when it forwards the signal.

Importing this module does not import rclpy.
"""

import collections
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time
import uuid

REPO = pathlib.Path(__file__).resolve().parents[2]
"""The repository root (this file is insalign_ros/tools/ros_process.py)."""
DOMAIN_ID_MIN = 1
DOMAIN_ID_MAX = 200
"""Fast DDS fails to create participants for domain ids above about 230."""
_TAIL_LINES = 2000


def ros_environment(domain_id=None, base=None) -> dict:
    """
    Environment for ROS children: LOCALHOST discovery, `domain_id`, ament index, PYTHONPATH.

    Parameters
    ----------
    domain_id : int or None
        ``ROS_DOMAIN_ID`` of the children; None keeps the one of `base` (if any).
    base : dict or None
        Environment to start from (default ``os.environ``).

    """
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(int(domain_id))
    if not env.get('AMENT_PREFIX_PATH'):
        env['AMENT_PREFIX_PATH'] = sys.prefix
    paths = [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p]
    if str(REPO) not in paths:
        env['PYTHONPATH'] = os.pathsep.join([str(REPO)] + paths)
    env.setdefault('PYTHONUNBUFFERED', '1')
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env


def candidate_domain_ids(seed=None):
    """Domain ids to try, starting from one derived from `seed` (default: the pid)."""
    seed = os.getpid() if seed is None else int(seed)
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    first = seed % span
    return [DOMAIN_ID_MIN + (first + k) % span for k in range(span)]


def domain_is_quiet(domain_id: int, listen_s: float = 0.5) -> bool:
    """Tell whether no ROS node shows up on `domain_id` within `listen_s` (needs rclpy)."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(domain_id),
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = None
    try:
        name = f'insalign_probe_{uuid.uuid4().hex[:8]}'
        node = rclpy.create_node(name, context=context, start_parameter_services=False)
        end = time.monotonic() + listen_s
        while time.monotonic() < end:
            others = [n for n, _ in node.get_node_names_and_namespaces() if n != name]
            if others:
                return False
            time.sleep(0.05)
        return True
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def free_domain_id(seed=None, listen_s: float = 0.5, attempts: int = 5) -> int:
    """
    Pick a domain id (1..200, from the pid) on which no other node answers.

    Tries up to `attempts` candidates, listening `listen_s` on each; if all are busy, returns
    the last one tried (concurrent users are then at least unlikely to share it).
    """
    candidates = candidate_domain_ids(seed)[:max(1, attempts)]
    for domain_id in candidates:
        if domain_is_quiet(domain_id, listen_s):
            return domain_id
    return candidates[-1]


def node_command(module: str, name=None, parameters=(), remaps=()) -> list:
    """``python -m module --ros-args [-r __node:=name] [-r a:=b ...] [-p k:=v ...]``."""
    cmd = [sys.executable, '-m', module]
    ros_args = []
    if name:
        ros_args += ['-r', f'__node:={name}']
    for remap in remaps:
        ros_args += ['-r', remap]
    for key_value in parameters:
        ros_args += ['-p', key_value]
    return cmd + (['--ros-args'] + ros_args if ros_args else [])


def parameter_args(values: dict) -> list:
    """``['key:=value', ...]`` with ROS-parsable literals (bools lower case, floats repr)."""
    out = []
    for key, value in values.items():
        if isinstance(value, bool):
            text = 'true' if value else 'false'
        elif isinstance(value, float):
            text = repr(value)
        else:
            text = str(value)
        out.append(f'{key}:={text}')
    return out


class RosProcess:
    """
    A child process with its output drained in background threads.

    Parameters
    ----------
    cmd : list of str
        The command (see :func:`node_command`).
    env : dict or None
        Environment (default :func:`ros_environment` of ``os.environ``).
    label : str
        Name used in messages (default: the command's module or program).
    echo : callable or None
        Called with ``(label, stream_name, line)`` for every output line, e.g. to show
        a node's log live; lines are kept in any case (the last 2000 of each stream).

    """

    def __init__(self, cmd, env=None, label=None, echo=None, cwd=None):
        self.cmd = list(cmd)
        self.label = label or (cmd[2] if len(cmd) > 2 and cmd[1] == '-m' else cmd[0])
        self._echo = echo
        self.lines = {'stdout': collections.deque(maxlen=_TAIL_LINES),
                      'stderr': collections.deque(maxlen=_TAIL_LINES)}
        self.started = time.monotonic()
        self.proc = subprocess.Popen(
            self.cmd, env=ros_environment() if env is None else env, cwd=cwd or str(REPO),
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True, errors='replace')
        self._threads = [threading.Thread(target=self._drain, args=(name, stream), daemon=True)
                         for name, stream in (('stdout', self.proc.stdout),
                                              ('stderr', self.proc.stderr))]
        for thread in self._threads:
            thread.start()

    @classmethod
    def node(cls, module, name=None, parameters=(), remaps=(), **kwargs):
        """Start a ROS node, ``python -m <module>``; see :func:`node_command`."""
        kwargs.setdefault('label', name or module)
        return cls(node_command(module, name, parameters, remaps), **kwargs)

    def _drain(self, name, stream):
        for line in stream:
            line = line.rstrip('\n')
            self.lines[name].append(line)
            if self._echo is not None:
                try:
                    self._echo(self.label, name, line)
                except Exception:  # noqa: B902 - an echo callback must not kill the drain
                    pass
        stream.close()

    @property
    def pid(self) -> int:
        """Process id."""
        return self.proc.pid

    @property
    def returncode(self):
        """Exit code, or None while running."""
        return self.proc.poll()

    def running(self) -> bool:
        """Tell whether the process is still running."""
        return self.proc.poll() is None

    @property
    def stdout(self) -> str:
        """Return the collected standard output (last lines)."""
        return '\n'.join(self.lines['stdout'])

    @property
    def stderr(self) -> str:
        """Return the collected standard error (last lines)."""
        return '\n'.join(self.lines['stderr'])

    def tail(self, n: int = 15, stream: str = 'stderr') -> str:
        """Return the last `n` lines of `stream`."""
        return '\n'.join(list(self.lines[stream])[-n:])

    def wait(self, timeout_s: float):
        """Wait up to `timeout_s` for the exit; return the exit code or None if still running."""
        try:
            self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None
        self._join()
        return self.proc.returncode

    def stop(self, sig=signal.SIGINT, timeout_s: float = 10.0):
        """
        Send `sig` if running and wait; SIGKILL after `timeout_s`. Return the exit code.

        A process that needed SIGKILL returns ``-9`` (so a caller checking for 0 sees it).
        """
        if self.proc.poll() is None:
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                pass
        code = self.wait(timeout_s)
        if code is None:
            self.proc.kill()
            self.proc.wait()
            self._join()
            code = self.proc.returncode
        return code

    def _join(self):
        for thread in self._threads:
            thread.join(timeout=2.0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False
