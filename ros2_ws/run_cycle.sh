#!/usr/bin/env bash
# The main job: set up from nothing (first run ~2 min), then run a working cycle through the
# live ROS 2 node graph (plant_node, controller_node, driver_node, recorder_node) in the
# deterministic sim-time lockstep, record it as a rosbag2 (MCAP) folder and print the analysis.
#
#   bash ros2_ws/run_cycle.sh [SCENARIO] [MODE...]     default: mode_b normal optimal
#
# SCENARIO is a shipped scenario name (mwm-sim list) or a scenario file; MODE is normal or
# optimal (each runs the cycle once). Results go to out/live/<scenario>-<mode>/: bag/,
# bag/analysis/{summary.json,timeseries.csv,plots/*.png}, driver_summary.json, logs/.
set -eo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
bash "$here/setup.sh"
set +u
# shellcheck disable=SC1091
source "$here/install/setup.bash"
set -u
scenario="${1:-mode_b}"
shift || true
modes=("$@")
[ ${#modes[@]} -gt 0 ] || modes=(normal optimal)
# a domain of its own unless the caller chose one; DDS stays on this machine (setup.bash)
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 60 + RANDOM % 40 ))}"
out_root="$repo/out/live"
mkdir -p "$out_root"
summaries=()
for mode in "${modes[@]}"; do
  out="$out_root/$(basename "$scenario" .yaml)-$mode"
  rm -rf "$out"
  mkdir -p "$out"
  echo "=== $scenario, $mode drive mode: live graph in lockstep (ROS_DOMAIN_ID=$ROS_DOMAIN_ID)"
  mwm-graph --scenario "$scenario" --drive-mode "$mode" --record "$out/bag" \
    --summary-file "$out/driver_summary.json" --log-dir "$out/logs" --analyze
  summaries+=("$out/driver_summary.json")
done
[ ${#modes[@]} -lt 2 ] || mwm-plot overlay "${summaries[@]%/*}" --out "$out_root"  # overlay figure
echo "=== summary (scenario driver's view; thesis numbers where the thesis has them)"
python -m mwm_cycles.cycles.explain "${summaries[@]}"
echo "results and plots: $out_root"
