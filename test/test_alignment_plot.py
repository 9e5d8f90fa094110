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
"""``insalign align --plot`` and ``insalign plot``: one PNG with the three angle panels."""

import subprocess
import sys

import fix_bags
import numpy as np
import pytest

from insalign_ros.cli.main import main
from insalign_ros.reporting import alignment_plot

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


@pytest.fixture
def figures(monkeypatch):
    """Keep every Figure the plot module draws."""
    drawn, plot = [], alignment_plot.plot
    monkeypatch.setattr(alignment_plot, 'plot', lambda *a, **k: drawn.append(plot(*a, **k)))
    return drawn


def check_figure(fig, heading_text):
    roll, pitch, heading, strip = fig.axes
    assert [ax.get_ylabel().split()[0] for ax in (roll, pitch, heading)] == list(
        alignment_plot.PANELS)
    labels = {text.get_text() for text in heading.get_legend().get_texts()}
    assert labels == {'estimate', '\u00b11\u03c3', 'theoretical floor', 'ARW limit'}
    assert [t.get_text() for t in strip.get_yticklabels()] == [
        label for _, label, _ in alignment_plot.ACTIVITY]
    assert heading_text in fig._suptitle.get_text()


@pytest.mark.parametrize('name', sorted(fix_bags.SITES))
def test_plot_of_each_sample_bag(name, tmp_path, figures, capsys):
    png = tmp_path / 'align.png'
    latitude = fix_bags.SITES[name][0]
    assert main(['align', str(fix_bags.BAGS / name), '--latitude-deg', str(latitude),
                 '--plot', str(png)]) == 0
    out = capsys.readouterr().out
    assert f'plot      {png}' in out
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 30_000
    (fig,) = figures
    heading_line = next(line for line in out.splitlines() if line.startswith('heading '))
    check_figure(fig, f'heading {float(heading_line.split()[1]):.3f}')
    assert fig.get_size_inches() * fig.dpi == pytest.approx([1100, 990])


def test_insalign_plot_of_an_output_bag(tmp_path, figures, capsys):
    bag = tmp_path / 'out.mcap'
    name = 'paper_level_north_lat45.mcap'
    assert main(['align', str(fix_bags.BAGS / name), '--latitude-deg', '45', '-o',
                 str(bag)]) == 0
    assert main(['plot', str(bag)]) == 0  # no /diagnostics: no identified ARW
    assert 'no ARW line' in capsys.readouterr().err
    assert main(['plot', str(bag), '--latitude-deg', '45', '--gyro-arw-dpsh', '0.01']) == 0
    png = tmp_path / 'out.png'
    assert capsys.readouterr().out.strip().endswith(str(png))
    assert png.read_bytes()[:8] == PNG_MAGIC
    check_figure(figures[1], 'aligned, heading')
    assert main(['plot', str(fix_bags.BAGS / name)]) == 1  # no AlignmentStatus in it
    assert 'no insalign_interfaces/msg/AlignmentStatus topic' in capsys.readouterr().err


def test_spans_and_arw_line():
    t = np.arange(1.0, 7.0)
    assert alignment_plot._spans(t, np.array([0, 1, 1, 0, 0, 1], bool), 1.0) == [
        (1.0, 2.0), (5.0, 1.0)]
    # sigma(t) = ARW / (Omega cos L sqrt(t)): 0.01 deg/sqrt(h) at 45 deg, after 1 h 0.0539 deg
    c = alignment_plot.heading_arw_coefficient(np.radians(0.01) / 60.0, np.radians(45.0))
    assert c / np.sqrt(3600.0) == pytest.approx(0.01 / 60 / (7.292115e-5 * 0.5 ** 0.5) / 60)


def test_align_without_plot_does_not_import_matplotlib(tmp_path):
    code = ('import sys; from insalign_ros.cli.main import main; '
            f'rc = main(["align", {str(fix_bags.BAGS / "paper_level_north_lat45.mcap")!r}, '
            '"--latitude-deg", "45", "--json"]); '
            'assert rc == 0; print(sorted(m for m in sys.modules if m.startswith("matplotlib")))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip().splitlines()[-1] == '[]'
