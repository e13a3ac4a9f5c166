#!/usr/bin/env bash
# Resume benchmark (issue 21), one command from a fresh clone:
#   bash bench/run_resume.sh
# builds (scripts/build.sh), maps intel's first half with loop closure and saves the state, loads
# it in a fresh run and maps the second half from the known pose (as a new log, and as the same
# log going on), and writes the section "## Resume (bench/run_resume.sh)" of bench/RESULTS.md:
# ATE against the uninterrupted run, the state file against the map images, peak RSS.
# Env: FUZZY_SLAM_WS, FUZZY_SLAM_DATASETS (as bench/run_scale.sh), SEEDS (default 1).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/bench_setup.sh"
bench_run run_resume resume "1"
