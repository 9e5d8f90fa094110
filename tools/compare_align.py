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
Compare ``insalign align --json`` of a reference tree and this one, number by number.

``snap ROOT OUT`` runs the CLI of the package at ROOT (a checkout; the editable install is
bypassed) on the three sample bags and on simulated bags that reach the other paths (knock,
heading reference, zero-rate off, bias feedback, a 600-s record) and on two real records (if
/work/shared/real is there), and writes one JSON file per case into OUT. ``diff A B`` compares
two such directories: every number to a relative tolerance (default 1e-9 of the larger
magnitude, or of the largest magnitude of its array for a component near zero), every string
and flag exactly. Run::

    .venv/bin/python tools/compare_align.py snap /work/main /tmp/ref
    .venv/bin/python tools/compare_align.py snap . /tmp/new
    .venv/bin/python tools/compare_align.py diff /tmp/ref /tmp/new
"""

import argparse
import json
import math
import os
import pathlib
import subprocess
import sys

# (case name, sim arguments or None for a committed bag, align arguments)
SIMS = {
    'sim_paper_30s': ['--duration-s', '30', '--seed', '5'],
    'sim_mems_knock': ['--duration-s', '30', '--seed', '6', '--grade', 'mems',
                       '--motion', 'knock,at=10'],
    'sim_tactical_600s': ['--duration-s', '600', '--seed', '7', '--grade', 'tactical',
                          '--heading-deg', '40', '--latitude-deg', '35.7'],
    'sim_sway_120s': ['--duration-s', '120', '--seed', '8', '--sway-roll-deg', '0.3',
                      '--sway-hz', '0.3', '--heading-deg', '200'],
}
CASES = [
    ('paper_level_north_lat45', None, ['--latitude-deg', '45']),
    ('paper_tilted_h137_lat30', None, ['--latitude-deg', '30']),
    ('paper_sway_h250_lat60', None, ['--latitude-deg', '60']),
    ('sim_paper_30s', 'sim_paper_30s', ['--latitude-deg', '45']),
    ('sim_mems_knock', 'sim_mems_knock', ['--latitude-deg', '45']),
    ('sim_tactical_600s', 'sim_tactical_600s', ['--latitude-deg', '35.7']),
    ('sim_tactical_600s_heading', 'sim_tactical_600s',
     ['--latitude-deg', '35.7', '--heading-deg', '40.2', '--heading-sigma-deg', '0.5']),
    ('sim_tactical_600s_zr_off', 'sim_tactical_600s',
     ['--latitude-deg', '35.7', '--zero-rate', 'off']),
    ('sim_tactical_600s_feedback', 'sim_tactical_600s',
     ['--latitude-deg', '35.7', '--bias-feedback']),
    ('sim_sway_120s', 'sim_sway_120s', ['--latitude-deg', '45']),
    ('sim_sway_120s_white', 'sim_sway_120s',
     ['--latitude-deg', '45', '--heading-deg', '200', '--heading-sigma-deg', '1',
      '--heading-model', 'white']),
]
REAL = '/work/shared/real'
"""Real records (read in place, never copied); their cases are skipped where absent."""
if os.path.isdir(REAL):
    CASES += [
        ('xsens_dot_s01', f'{REAL}/xsens_dot_static120s_s01.mcap', ['--latitude-deg', '32.8']),
        ('adis16405_run1', f'{REAL}/adis16405_static_run1.mcap', ['--latitude-deg', '51.08']),
    ]
RUNNER = ('import sys; root = sys.argv.pop(1); '
          "sys.meta_path = [f for f in sys.meta_path if 'editable' not in repr(f)]; "
          'sys.path.insert(0, root); from insalign_ros.cli.main import main; '
          'import insalign_ros; assert insalign_ros.__file__.startswith(root); sys.exit(main())')


def run(root, args, cwd=None):
    """Run the CLI of the checkout at ``root`` in ``cwd``; return its stdout, exit status."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE='1', OPENBLAS_NUM_THREADS='1')
    done = subprocess.run([sys.executable, '-c', RUNNER, str(root), *args],
                          capture_output=True, text=True, cwd=cwd or root, env=env)
    return done.stdout, done.returncode


def snap(root, out):
    """Write ``out/<case>.json`` for every case with the CLI at ``root``."""
    root, out = pathlib.Path(root).resolve(), pathlib.Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for name, sim_args in SIMS.items():
        text, status = run(root, ['sim', '--output', str(out / f'{name}.mcap'), '--overwrite',
                                  *sim_args])
        assert status == 0, (name, text)
    for name, sim, args in CASES:
        # Relative paths: the JSON names the bag.
        if sim is not None and sim.startswith('/'):
            bag, cwd = sim, root
        else:
            bag, cwd = (f'{sim}.mcap', out) if sim else (f'bags/{name}.mcap', root)
        text, status = run(root, ['align', bag, '--json', *args], cwd)
        (out / f'{name}.json').write_text(json.dumps({'status': status, 'out': text}))
        print(name, 'exit', status)


def leaves(value, path=''):
    """Yield (path, leaf) of a JSON value."""
    if isinstance(value, dict):
        for key in sorted(value):
            yield from leaves(value[key], f'{path}.{key}')
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from leaves(item, f'{path}[{i}]')
    else:
        yield path, value


def array_scales(flat):
    """Return the largest magnitude of each list of numbers, by the list's path."""
    scales = {}
    for key, value in flat.items():
        if key.endswith(']') and isinstance(value, (int, float)):
            head = key.rsplit('[', 1)[0]
            scales[head] = max(scales.get(head, 0.0), abs(value))
    return scales


def diff(a, b, rtol, ignore):
    """Print the cases' worst relative differences; return the number of failures."""
    failures = 0
    for name, _, _ in CASES:
        if not (pathlib.Path(a) / f'{name}.json').exists():
            print(f'{name}: not in {a}')
            continue
        ra = json.loads((pathlib.Path(a) / f'{name}.json').read_text())
        rb = json.loads((pathlib.Path(b) / f'{name}.json').read_text())
        if ra['status'] != rb['status']:
            print(f'{name}: exit {ra["status"]} != {rb["status"]}')
            failures += 1
            continue
        la = dict(leaves(json.loads(ra['out'])))
        lb = dict(leaves(json.loads(rb['out'])))
        scales = array_scales(la)
        bad, worst, where = [], 0.0, ''
        for key in sorted(set(la) | set(lb)):
            if any(word in key for word in ignore):
                continue
            x, y = la.get(key, '<missing>'), lb.get(key, '<missing>')
            if (isinstance(x, float) and isinstance(y, float)
                    or isinstance(x, int) and isinstance(y, float)
                    or isinstance(x, float) and isinstance(y, int)):
                if math.isnan(x) and math.isnan(y):
                    continue
                # A component near zero (a bias of 0.002 sigma) is compared on the scale of
                # its array: a last-bit change moves it by ~1e-9 of itself.
                scale = max(abs(x), abs(y))
                rel = abs(x - y) / scale if scale else 0.0
                if rel > worst:
                    worst, where = rel, key
                scale = max(scale, scales.get(key.rsplit('[', 1)[0], 0.0))
                if abs(x - y) > rtol * scale:
                    bad.append(f'{key}: {x!r} != {y!r} (rel {rel:.2e})')
            elif x != y:
                bad.append(f'{key}: {x!r} != {y!r}')
        same = 'byte-identical' if ra['out'] == rb['out'] else f'max rel {worst:.2e} at {where}'
        print(f'{name}: {len(la)} leaves, {same}, {len(bad)} over {rtol:g}')
        for line in bad[:20]:
            print('   ', line)
        failures += bool(bad)
    return failures


def main():
    """Snapshot or compare."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    one = sub.add_parser('snap')
    one.add_argument('root')
    one.add_argument('out')
    two = sub.add_parser('diff')
    two.add_argument('a')
    two.add_argument('b')
    two.add_argument('--rtol', type=float, default=1e-9)
    two.add_argument('--ignore', nargs='*', default=['wall_s', 'cpu_s'],
                     help='skip leaves whose path contains one of these words')
    args = parser.parse_args()
    os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
    if args.command == 'snap':
        snap(args.root, args.out)
        return 0
    return 1 if diff(args.a, args.b, args.rtol, args.ignore) else 0


if __name__ == '__main__':
    sys.exit(main())
