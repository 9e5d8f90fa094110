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
"""``insalign align`` batch by batch: the output bag is the one of the whole bag at once."""

import json

import pytest

from insalign_ros.bag import imu_stream, iter_bag, read_imu
from insalign_ros.cli import align, align_output
from insalign_ros.cli.main import main
from insalign_ros.options import align as align_config

LAT_DEG = 35.7
BATCH = 37  # samples per batch: not a multiple of those of a filter period
SAMPLES = 9000  # 90 s at 100 Hz
PERIOD_S = '1.015'  # half the intervals end between two samples: such an interval is done when
# the sample after it arrives, sometimes in the next batch, and its solution is stamped before


@pytest.fixture(scope='module')
def sim_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('stream') / 'sim.mcap'
    assert main(['sim', '-o', str(path), '--duration', '90', '--latitude-deg', str(LAT_DEG),
                 '--heading-deg', '60', '--seed', '3']) == 0
    return path


def _messages(path, topic):
    return sorted((t, data) for _, _, t, data in iter_bag(path, [topic]))


def _slices(data, size):
    n = data['stamp_ns'].size
    for i in range(0, n, size):
        yield {key: value[i:i + size] if hasattr(value, 'shape') else value
               for key, value in data.items()}


def test_output_in_batches_equals_the_output_of_the_same_solutions_at_once(sim_bag, tmp_path):
    config = align_config.alignment_config({'latitude_deg': LAT_DEG,
                                            'filter_period_s': float(PERIOD_S)})
    data, _ = read_imu(sim_bag)
    streamed = tmp_path / 'streamed.mcap'
    writer = align_output.OutputBag(streamed, config, data['frame_id'])
    result = align.align_batches(_slices(data, BATCH), config, output=writer, keep=True)
    writer.close()
    # The same solutions, written in one piece (the path checked byte-identical before the
    # streaming on the sample bags).
    at_once = tmp_path / 'at_once.mcap'
    writer = align_output.OutputBag(at_once, config, data['frame_id'])
    writer.add(data, result['solutions'])
    writer.close()
    for topic in (align_output.OUTPUT_IMU_TOPIC, align_output.OUTPUT_STATUS_TOPIC):
        got, expected = _messages(streamed, topic), _messages(at_once, topic)
        assert len(got) == len(expected) > 0, topic
        assert got == expected, topic
    assert len(_messages(streamed, align_output.OUTPUT_STATUS_TOPIC)) == len(result['solutions'])
    assert len(_messages(streamed, align_output.OUTPUT_IMU_TOPIC)) > 0.5 * SAMPLES


def test_cli_writes_the_output_in_batches(sim_bag, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(imu_stream, 'STREAM_MESSAGES', 1)  # one batch per chunk
    out = tmp_path / 'out.mcap'
    capsys.readouterr()
    assert main(['align', str(sim_bag), '--latitude-deg', str(LAT_DEG), '-o', str(out),
                 '--json']) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    statuses = _messages(out, align_output.OUTPUT_STATUS_TOPIC)
    assert summary['samples'] == SAMPLES and summary['output'] == str(out)
    assert statuses[-1][0] == summary['stamp_ns']
    assert len(_messages(out, align_output.OUTPUT_IMU_TOPIC)) == SAMPLES - (
        statuses[0][0] - read_imu(sim_bag)[0]['stamp_ns'][0]) // 10_000_000


def test_batches_change_the_result_only_by_rounding(sim_bag, monkeypatch):
    config = align_config.alignment_config({'latitude_deg': LAT_DEG})
    at_once = align.align_arrays(read_imu(sim_bag)[0], config)['summary']
    monkeypatch.setattr(imu_stream, 'STREAM_MESSAGES', BATCH)
    streamed = align.align_batches(imu_stream.ImuStream(sim_bag), config)['summary']
    assert streamed['samples'] == at_once['samples'] == SAMPLES
    for key in ('roll_deg', 'pitch_deg', 'heading_deg', 'heading_sigma_deg'):
        assert streamed[key] == pytest.approx(at_once[key], rel=1e-9, abs=1e-9), key


def test_output_may_not_be_the_input(sim_bag, capsys):
    assert main(['align', str(sim_bag), '--latitude-deg', str(LAT_DEG), '-o', str(sim_bag),
                 '--overwrite']) == 2
    assert 'is the input bag' in capsys.readouterr().err
    assert read_imu(sim_bag)[1].message_count == SAMPLES


def test_no_alignment_leaves_no_output(tmp_path, capsys):
    short = tmp_path / 'short.mcap'
    assert main(['sim', '-o', str(short), '--duration', '5', '--latitude-deg', '10']) == 0
    out = tmp_path / 'out.mcap'
    assert main(['align', str(short), '--latitude-deg', '10', '-o', str(out)]) == 1
    assert 'no alignment' in capsys.readouterr().err
    assert not out.exists()
