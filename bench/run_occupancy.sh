#!/usr/bin/env bash
# Occupancy-grid benchmark, one command:
#   bash bench/run_occupancy.sh
# builds (scripts/build.sh), runs fuzzy_slam_offline on every shared log
# (intel, infinite-corridor, belgioioso, freiburg-101, orebro, seattle, the
# URG-04LX exp2 log with odometry, MRPT's simul.rawlog) for 3 seeds, judges
# each run's map.pgm against the counting grid of its own scans at its own
# poses (fuzzy_occupancy_check) and writes the section "## Occupancy grid
# against the laser's own evidence" of bench/RESULTS.md.
# Env: FUZZY_SLAM_WS (workspace, default .build/ws), FUZZY_SLAM_DATASETS
#      (default ../shared/datasets next to the checkout), SEEDS ("1 2 3"),
#      CASES (case names, default all), SECTION (heading of the section
#      written), OFFLINE (another fuzzy_slam_offline binary to judge, e.g. an
#      older build: its numbers go in a section of their own) with OFFLINE_CODE
#      (what it was built from, for the section).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bench_setup.sh"
CMD="$(bench_command run_occupancy.sh)"
for v in OFFLINE OFFLINE_CODE; do
  if [ -n "${!v:-}" ]; then CMD="$v=\"${!v}\" $CMD"; fi
done
/usr/bin/python3 "$ROOT/bench/run_occupancy.py" \
  --offline "${OFFLINE:-$WS/devel/lib/fuzzy_slam/fuzzy_slam_offline}" \
  --check "$WS/devel/lib/fuzzy_slam/fuzzy_occupancy_check" \
  --data "$DATA" --out "$ROOT/bench/out/occupancy" --results "$ROOT/bench/RESULTS.md" \
  --seeds "${SEEDS:-1 2 3}" --command "$CMD" --cases "${CASES:-}" \
  ${SECTION:+--section "$SECTION"} ${OFFLINE_CODE:+--runner-code "$OFFLINE_CODE"}
