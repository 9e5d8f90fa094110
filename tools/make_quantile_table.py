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
Write ``insalign_ros/core/nav/quantile_table.py``: the quantiles a default alignment asks for.

Run ``.venv/bin/python tools/make_quantile_table.py`` after changing a level, a window or the
degrees of freedom of a caller (``test/core/test_scipy_free.py`` fails until then). The values
are scipy's (``chdtri``, ``2 gammaincinv(dof / 2, p)``, ``ndtri``), written with ``repr``.
"""

import pathlib

from scipy import special

from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.motion import stationarity
from insalign_ros.core.noise import bias_instability, nis_monitor, online

OUT = pathlib.Path(__file__).resolve().parents[1] / 'insalign_ros/core/nav/quantile_table.py'
HEADER = '''"""
Chi-square and normal quantiles a default alignment asks for, as ``scipy.special`` gives them.

Importing ``scipy.special`` costs about 0.24 s (its array-API layer included) of
``insalign align``'s 0.5-s goal (issue 16); :mod:`~insalign_ros.core.nav.quantiles` looks its
arguments up here first and imports scipy only for the others. Written by
``tools/make_quantile_table.py`` (scipy's values, ``repr`` round-trips every float);
``test/core/test_scipy_free.py`` compares every entry with scipy bit for bit.
"""
'''


def arguments():
    """Return the (p, dof) of chi2.isf, the (p, dof) of chi2.ppf, the p of norm.ppf."""
    alpha = AlignmentConfig(latitude_rad=0.0).stationarity_false_alarm / 4.0
    sub = stationarity.SUB_WINDOWS
    isf = [(alpha / sub, 3), (alpha / (sub - 1), 3), (alpha, 1), (alpha, 3)]
    ppf = []
    for p in (online._SIGNIFICANCE, online._UPPER_BOUND, 1.0 - online._SIGNIFICANCE):
        ppf += [(p, dof) for dof in range(1, 30)]  # exact below 30 dof
    # one run: M differences, 2 M^2 / (3 M - 1) equivalent degrees of freedom
    ppf += [(bias_instability.LEVEL, 1 * bias_instability.allan_edf(m)) for m in range(1, 65)]
    level = nis_monitor.LEVEL
    for dof in range(nis_monitor.WINDOW_STEPS, 15 * nis_monitor.WINDOW_STEPS + 1,
                     nis_monitor.WINDOW_STEPS):  # full windows of 1 to 15 rows
        ppf += [((1.0 - level) / 2.0, dof), ((1.0 + level) / 2.0, dof)]
    norm = sorted({online._SIGNIFICANCE, online._UPPER_BOUND, 1.0 - online._SIGNIFICANCE})
    return isf, ppf, norm


def _dict(name, doc, items):
    lines = [f'{name} = {{']
    line = '   '
    for key, value in items:
        entry = f' {key!r}: {value!r},'
        if len(line) + len(entry) > 99:
            lines.append(line)
            line = '   '
        line += entry
    lines += [line, '}', f'"""{doc}"""', '', '']
    return lines


def main():
    isf, ppf, norm = arguments()
    lines = [HEADER] + _dict(
        'CHI2_ISF', '``chi2.isf`` by (p, dof): the stationarity detector at its default alarm.',
        [(k, float(special.chdtri(k[1], k[0]))) for k in isf])
    lines += _dict('CHI2_PPF', '``chi2.ppf`` by (p, dof): noise identification, bias '
                   'instability (one run), NIS windows.',
                   [(k, float(2.0 * special.gammaincinv(k[1] / 2, k[0]))) for k in ppf])
    lines += _dict('NORM_PPF', "``norm.ppf`` by p: the noise identification's levels.",
                   [(p, float(special.ndtri(p))) for p in norm])
    header = (OUT.parents[3] / 'tools' / 'license_header.txt').read_text()
    OUT.write_text(header + '\n'.join(lines).rstrip() + '\n')


if __name__ == '__main__':
    main()
