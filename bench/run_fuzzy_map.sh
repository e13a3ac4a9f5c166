#!/usr/bin/env bash
# Fuzzy map building benchmark (issue 3): local fuzzy maps of one 682-beam
# URG-04LX scan at 0.05 m and 0.02 m cells, and local map + integration into
# a 100 m x 100 m global map, pinned to one core. Prints the table and
# replaces the "## Fuzzy map building" section of bench/RESULTS.md.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/workspace.sh"
WS="$FUZZY_SLAM_WS"
bash "$ROOT/scripts/install_deps.sh" >/dev/null
bash "$ROOT/scripts/build.sh" >/dev/null
BIN="$WS/devel/lib/fuzzy_slam/bench_fuzzy_map"
OUT="$(mktemp)"
taskset -c 0 "$BIN" --benchmark_format=json --benchmark_out="$OUT" --benchmark_out_format=json >/dev/null
/usr/bin/python3 - "$OUT" "$ROOT/bench/RESULTS.md" <<'PY'
import json, sys, datetime, platform, os, re, subprocess
data = json.load(open(sys.argv[1]))
rows = {}
for b in data["benchmarks"]:
    name = b["run_name"].split("/repeats")[0]
    agg = b.get("aggregate_name")
    if agg in ("median", "p95"):
        rows.setdefault(name, {})[agg] = b["cpu_time"]
cpu = "unknown"
for l in open("/proc/cpuinfo"):
    if l.startswith("model name"):
        cpu = l.split(":", 1)[1].strip(); break
target = {"BM_LocalMap/50": "", "BM_LocalMap/20": "",
          "BM_LocalMapAndIntegration/50": "< 0.5 ms", "BM_LocalMapAndIntegration/20": "< 2 ms"}
what = {"BM_LocalMap/50": "local maps M_o, M_s of one scan, 0.05 m cells",
        "BM_LocalMap/20": "local maps M_o, M_s of one scan, 0.02 m cells",
        "BM_LocalMapAndIntegration/50": "local maps + integration into a 100 m x 100 m map, 0.05 m",
        "BM_LocalMapAndIntegration/20": "local maps + integration into a 100 m x 100 m map, 0.02 m"}
lines = ["## Fuzzy map building (bench/run_fuzzy_map.sh)", "",
         f"Machine: {cpu}, {os.cpu_count()} cores; run pinned to core 0 (`taskset -c 0`), CPU time per scan, 9 repetitions.",
         f"Date: {datetime.date.today().isoformat()}. Command: `bash bench/run_fuzzy_map.sh`. Input: the scan with the most valid readings among the first 200 of urg04lx-mines-exp2.dat.gz.", "",
         "| case | median ms | p95 ms | target |", "|---|---|---|---|"]
for k in ["BM_LocalMap/50", "BM_LocalMap/20", "BM_LocalMapAndIntegration/50", "BM_LocalMapAndIntegration/20"]:
    r = rows.get(k, {})
    lines.append(f"| {what[k]} | {r.get('median', float('nan')):.3f} | {r.get('p95', float('nan')):.3f} | {target[k]} |")
section = "\n".join(lines) + "\n"
print(section)
path = sys.argv[2]
text = open(path).read() if os.path.exists(path) else "# Benchmark results\n\n"
pat = re.compile(r"## Fuzzy map building.*?(?=\n## |\Z)", re.S)
text = pat.sub(section.rstrip("\n") + "\n", text) if pat.search(text) else text.rstrip("\n") + "\n\n" + section
open(path, "w").write(text)
PY
rm -f "$OUT"
