#!/usr/bin/env bash
# Scale benchmark (issue 20), one command from a fresh clone:
#   bash bench/run_scale.sh
# builds (scripts/build.sh), runs fuzzy_slam_offline with loop closure on every
# shared log with a reference (intel 5 seeds, infinite-corridor, belgioioso,
# freiburg-101, orebro, seattle: seeds 1-3), the URG-04LX exp2 log, MRPT's
# simul.rawlog, and harder logs made from them or simulated (bench/out/scale/derived:
# the corridor loop, the outdoor campus), each with its twin without loop closure
# for the shared logs and the campus; measures ATE / RPE, CPU per scan, peak RSS
# (/usr/bin/time -v), map memory and loop edges against issue 20's targets and writes the section "## Scale (bench/run_scale.sh)" of
# bench/RESULTS.md. Infinite-corridor with loop closure needs about 2 GB.
# Env: FUZZY_SLAM_WS (workspace, default scripts/workspace.sh), FUZZY_SLAM_DATASETS
#      (default ../shared/datasets next to the checkout), SEEDS (the seeds of
#      every case; default intel 1-5, the others 1-3), BENCH_JOBS (runs in
#      parallel, default 1: CPU times stay clean), CASES (case names, default
#      every loop closure case and the NAME_off twins of the shared logs and the
#      campus; every case NAME has a twin NAME_off without loop closure), SECTION (the heading of
#      the section written, default the one above). For example
#        CASES="orebro orebro_off" SEEDS="1" SECTION="## Scale (orebro)" bash bench/run_scale.sh
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bench_setup.sh"
bench_run run_scale scale ""
