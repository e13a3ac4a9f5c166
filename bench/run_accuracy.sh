#!/usr/bin/env bash
# Accuracy benchmark, one command from a fresh clone:
#   bash bench/run_accuracy.sh
# builds (scripts/build.sh), runs fuzzy_slam_offline on the intel log, MRPT's
# simul.rawlog and the URG-04LX exp2 log (with and without odometry) for 5
# seeds, scores the trajectories (bench/score.py) and writes the section
# "## Accuracy (bench/run_accuracy.sh)" of bench/RESULTS.md.
# Env: FUZZY_SLAM_WS (workspace, default: scripts/workspace.sh), FUZZY_SLAM_DATASETS
#      (default ../shared/datasets next to the checkout), SEEDS ("1 2 3 4 5"),
#      BENCH_JOBS (runs in parallel, default 1: CPU times stay clean),
#      CASES (case names, default all), SECTION (the heading of the section
#      written, default the one above). A seed study, without overwriting the
#      5-seed section:
#        SEEDS="$(seq -s ' ' 1 20)" CASES="intel intel_lc urg_odom urg_noodom" \
#          SECTION="## Seed study (bench/run_accuracy.sh, 20 seeds)" bash bench/run_accuracy.sh
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bench_setup.sh"
# The scorer first: a trajectory against itself and a rigidly moved copy is 0.
if [ -f "$DATA/intel.gt.tum" ]; then
  /usr/bin/python3 "$ROOT/bench/score.py" --self-check "$DATA/intel.gt.tum"
fi
bench_run run_accuracy accuracy "1 2 3 4 5"
