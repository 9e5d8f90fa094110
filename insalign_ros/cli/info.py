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
``insalign info BAG``: print the topics, types, counts and duration of a bag.

The layout follows ``ros2 bag info``. A truncated or unfinished bag is scanned instead of
relying on its summary, and a warning line goes to stderr.
"""

import os
import sys
import time


def add_parser(subparsers, name, help_text):
    """Register ``insalign info``."""
    parser = subparsers.add_parser(name, help=help_text, description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', metavar='BAG', help='a ROS 2 .mcap file')
    parser.set_defaults(func=run)
    return parser


def format_size(size_bytes):
    """Format a size like rosbag2: ``'532 B'``, ``'1.6 MiB'``."""
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    size, index = float(size_bytes), 0
    while size >= 1024 and index < len(units) - 1:
        size /= 1024
        index += 1
    return f'{size:.{0 if index == 0 else 1}f} {units[index]}'


def format_time(stamp_ns):
    """Format a time like rosbag2: local date, then ``(seconds.nanoseconds)``."""
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    date = time.strftime('%b %d %Y %H:%M:%S', time.localtime(sec))
    return f'{date}.{nsec:09d} ({sec}.{nsec:09d})'


def format_info(summary):
    """Return the ``ros2 bag info`` style text of a :class:`insalign_ros.bag.BagSummary`."""
    duration_s, duration_ns = divmod(summary.duration_ns, 1_000_000_000)
    label = '{:<19}'.format
    lines = [
        '',
        label('Files:') + os.path.basename(summary.path),
        label('Bag size:') + format_size(summary.size_bytes),
        label('Storage id:') + summary.storage_id,
        label('ROS Distro:') + (summary.ros_distro or 'unknown'),
        label('Duration:') + f'{duration_s}.{duration_ns:09d}s',
        label('Start:') + (format_time(summary.start_ns) if summary.message_count else ''),
        label('End:') + (format_time(summary.end_ns) if summary.message_count else ''),
        label('Messages:') + str(summary.message_count),
    ]
    rows = [f'Topic: {t.name} | Type: {t.type_name} | Count: {t.message_count} | '
            f'Serialization Format: {t.serialization_format}' for t in summary.topics]
    lines.append(label('Topic information:') + (rows[0] if rows else ''))
    lines += [' ' * 19 + row for row in rows[1:]]
    if summary.compression:
        lines.append(label('Compression:') + f'{summary.compression} (MCAP chunks)')
    return '\n'.join(lines)


def run(args) -> int:
    """Print the bag information; exit code 0, or 1 with one line on stderr on error."""
    from insalign_ros.bag.reader import bag_summary, BagReadError
    try:
        summary = bag_summary(args.bag)
    except BagReadError as err:
        print(f'insalign info: {err}', file=sys.stderr)
        return 1
    print(format_info(summary))
    if summary.truncated or summary.warnings:
        print(f'insalign info: warning: {"; ".join(summary.warnings)}', file=sys.stderr)
    return 0
