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
``insalign observability``: rank and unobservable states of the paper's two cases.

The observability matrix O(F, H) of the level, static error model (eq. 22) with ZUPT (case 1,
eq. 31) and with ZUPT plus a known heading (case 2, eq. 32), as in the paper's section
"Observability Analyses": rank 9 without heading (B_N, B_E, D_E unobservable), rank 10 with it.
"""

import json
import math
import sys

DEFAULT_LATITUDE_DEG = 35.7
"""Latitude of the paper's study [deg]."""
_MIN_COS_LATITUDE = 1e-3  # at a pole (cos L = 0) heading, and the analysis, are undefined

_CASE_TITLES = {'zupt': 'case 1: ZUPT', 'zupt_heading': 'case 2: ZUPT + heading'}


def add_parser(subparsers, name, help_text):
    """Register ``insalign observability``."""
    parser = subparsers.add_parser(name, help=help_text, description=__doc__.split('\n\n')[0])
    parser.add_argument('--latitude-deg', type=float, default=DEFAULT_LATITUDE_DEG,
                        metavar='L', help='geodetic latitude [deg] (default %(default)s)')
    parser.add_argument('--json', action='store_true',
                        help='print one JSON object: {"cases": [{"name", "rank", '
                             '"unobservable"}, ...]}')
    parser.add_argument('--positions', metavar='DEG,DEG,...', type=_parse_positions,
                        help='also analyse ZUPT over level rests at these headings [deg] '
                             '(multi-position alignment, e.g. 0,180 or 0,90,180,270)')
    parser.set_defaults(func=run)
    return parser


def _parse_positions(text: str):
    """Return the headings [deg] of ``--positions`` (comma-separated, at least one)."""
    import argparse
    try:
        headings = [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'--positions takes headings in degrees separated by commas, got {text!r}')
    if not headings or not all(math.isfinite(h) for h in headings):
        raise argparse.ArgumentTypeError(f'--positions needs finite headings, got {text!r}')
    return headings


def check_latitude_deg(latitude_deg: float) -> str:
    """Return '' for a usable latitude [deg], else the reason it is not."""
    if not math.isfinite(latitude_deg) or abs(latitude_deg) > 90.0:
        return f'--latitude-deg must be finite and within [-90, 90], got {latitude_deg:g}'
    if abs(math.cos(math.radians(latitude_deg))) < _MIN_COS_LATITUDE:
        return (f'--latitude-deg {latitude_deg:g} is at a pole: heading is undefined there '
                '(the analysis needs cos L != 0)')
    return ''


def format_table(results, latitude_deg: float) -> str:
    """Human-readable table of the observability results."""
    lines = [f'Observability of the static alignment model (eq. 22) at latitude '
             f'{latitude_deg:g} deg, 12 states (eq. 20)', '',
             f'{"case":<26} {"rank":>4}  unobservable']
    for result in results:
        title = _CASE_TITLES.get(result.name, result.name)
        lines.append(f'{title:<26} {result.rank:>4}  {", ".join(result.unobservable) or "-"}')
    return '\n'.join(lines)


def run(args) -> int:
    """Print the table (or JSON); exit code 2 with one line on stderr for a bad latitude."""
    problem = check_latitude_deg(args.latitude_deg)
    if problem:
        print(f'insalign observability: error: {problem}', file=sys.stderr)
        return 2
    from insalign_ros.core.nav import observability
    latitude_rad = math.radians(args.latitude_deg)
    results = observability.paper_cases(latitude_rad)
    if args.positions:
        from insalign_ros.core.nav import multi_position
        rests = multi_position.sequence(args.positions, rest_s=1.0)
        results.append(multi_position.sequence_observability(rests, latitude_rad))
    if args.json:
        print(json.dumps({'cases': [result.as_dict() for result in results]}))
    else:
        print(format_table(results, args.latitude_deg))
    return 0
