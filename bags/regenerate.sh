#!/usr/bin/env bash
# Regenerate the sample bags of this directory with the simulator (`insalign sim`).
# The bags are deterministic: the same code and options give the same bytes, so a regenerated
# bag that differs from the committed one means the simulator's output changed.
# Usage: bags/regenerate.sh            (uses ../.venv/bin/python unless PYTHON is set)
# Each `sim_bag FILE OPTIONS...` line is also read by test/bag/test_sim_bag.py.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PYTHON="${PYTHON:-$repo/.venv/bin/python}"
export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:-$("$PYTHON" -c 'import sys; print(sys.prefix)')}"
export PYTHONPATH="$repo${PYTHONPATH:+:$PYTHONPATH}"

sim_bag() {
  local file="$1"
  shift
  "$PYTHON" -m insalign_ros.cli.main sim --output "$here/$file" --overwrite "$@"
}

sim_bag paper_level_north_lat45.mcap --grade paper --duration 120 --rate 100 --roll-deg 0 --pitch-deg 0 --heading-deg 0 --latitude-deg 45 --longitude-deg 7 --height-m 250 --seed 1
sim_bag paper_tilted_h137_lat30.mcap --grade paper --duration 120 --rate 100 --roll-deg 2 --pitch-deg -1.5 --heading-deg 137 --latitude-deg 30 --longitude-deg 31 --height-m 20 --seed 2
sim_bag paper_sway_h250_lat60.mcap --grade paper --duration 120 --rate 100 --roll-deg 0.5 --pitch-deg 1 --heading-deg 250 --latitude-deg 60 --longitude-deg 10 --height-m 5 --seed 3 --sway-roll-deg 0.5 --sway-pitch-deg 0.3 --sway-heading-deg 0.1 --sway-hz 0.2
