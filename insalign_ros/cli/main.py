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
Entry point of ``insalign``: dispatch to one module per sub-command.

Each sub-command lives in ``insalign_ros.cli.<module>``, which exposes
``add_parser(subparsers, name, help_text)`` (creates its parser and sets ``func`` to its
``run(args) -> int``); modules are imported lazily so that ``insalign observability`` does not
pay for rclpy, and ``insalign --help`` for numpy.
"""

import argparse
import importlib
import sys

import insalign_ros

# (command name, module, one-line help); modules are imported only when needed.
COMMANDS = (
    ('sim', 'sim', 'simulate a static IMU and write a ROS 2 MCAP bag'),
    ('info', 'info', 'print the topics, types, counts and duration of a bag'),
    ('align', 'align', 'align recorded bags offline (one, or many in parallel)'),
    ('plot', 'plot', 'draw roll, pitch and heading with their sigmas from a bag the node or '
     '`align --output` wrote'),
    ('characterize', 'characterize', 'identify the noise of a bag recorded at rest (Allan '
     'deviation, Kalibr imu.yaml, fine_alignment parameters)'),
    ('observability', 'observability', 'observability rank of the alignment model'),
    ('montecarlo', 'montecarlo', "reproduce the paper's Monte Carlo study"),
    ('mismatch', 'mismatch', 'Monte Carlo on IMUs the aligner was not told about (no grade '
     'given)'),
    ('replay', 'replay', 'publish a bag on its topics, like ros2 bag play'),
    ('set-heading', 'service_calls', 'call ~/set_heading of a running fine_alignment node'),
    ('clear-heading', 'service_calls', 'call ~/clear_heading of a running fine_alignment node'),
    ('status', 'service_calls', 'print the latest AlignmentStatus of a fine_alignment node'),
)


def build_parser(argv_command=None):
    """
    Build the parser; only the module of ``argv_command`` is imported.

    With no command (``insalign --help``) no module is imported: the top-level help needs
    only the one-line help texts above, and numpy/scipy alone take longer to import than the
    0.25 s that start-up may cost.
    """
    parser = argparse.ArgumentParser(
        prog='insalign', description='Static fine alignment of a strapdown INS (ROS 2).')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    for name, module_name, help_text in COMMANDS:
        if name != argv_command:
            subparsers.add_parser(name, help=help_text)
            continue
        module = importlib.import_module(f'insalign_ros.cli.{module_name}')
        module.add_parser(subparsers, name, help_text)
    return parser


def main(argv=None):
    """Run ``insalign``; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    known = {name for name, _, _ in COMMANDS}
    command = argv[0] if argv and argv[0] in known else None
    # Before a sub-command imports numpy: OpenBLAS threads only spin on the filter's small
    # matrices (measured: 2-3x the CPU time of `align` on this 2-core machine).
    insalign_ros.limit_blas_threads()
    if command is not None:  # bulk work ahead (not for `insalign --help`)
        from insalign_ros.cli.allocator import keep_large_blocks
        keep_large_blocks()
    parser = build_parser(command)
    args = parser.parse_args(argv)
    if getattr(args, 'func', None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
