#!/usr/bin/python3
"""Localization benchmark (issue 21): map intel, localize intel-seed2 from an
unknown pose at several start scans, and freiburg-101 against the intel map.

  bench/run_localization.py [--bin BENCH_LOCALIZATION] [--out DIR] [--starts 0,150,...]
                            [--freiburg-scans N] [--param name=value]...

Runs bench_localization (bench/bench_localization.cpp; under /usr/bin/time -v,
on CPU 1 with taskset) and prints a Markdown table: per start the scans until
relocalized (target <= 20), the ATE of the localized poses against
intel.gt.tum (aligned, bench/score.py; target <= 0.05 m), their largest error
against the mapping run's own poses of the same scans (intel-seed2 holds the
same scans: a false relocalization shows there in metres), CPU per scan
against mapping's, peak RSS; for freiburg-101 the scans localized (target 0).
"""
import argparse
import csv
import os
import re
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402


def run(binary, map_log, loc_log, out, starts, scans=0, params=()):
    os.makedirs(out, exist_ok=True)
    cmd = ['/usr/bin/time', '-v', 'taskset', '-c', '1', binary, '--map', map_log, '--localize',
           loc_log, '--output', out, '--starts', ','.join(map(str, starts))]
    if scans:
        cmd += ['--scans', str(scans)]
    # The map of the scan-to-map mapper (loop closure off), as the recorded numbers; --param can override.
    for p in ['loop_closure/enabled=false'] + list(params):
        cmd += ['--param', p]
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    rss = re.search(r'Maximum resident set size \(kbytes\): (\d+)', p.stderr)
    mapping = re.search(r'mapping: (\d+) scans, ([\d.]+) CPU ms/scan', p.stdout)
    with open(os.path.join(out, 'localization.csv')) as f:
        rows = list(csv.DictReader(f))
    return rows, float(mapping.group(2)), int(rss.group(1)) / 1024.0, ' '.join(cmd[2:])


def errors(out, start, gt, mapping):
    path = os.path.join(out, 'localized_%s.tum' % start)
    if os.path.getsize(path) == 0:
        return None, None
    est = score.load(path)
    ate = score.score(est, gt)['ate_rmse'] if len(est) > 1 else None
    ie, im = score.match(est, mapping, 0.02)
    worst = float(np.max(np.hypot(*(est[ie, 1:3] - mapping[im, 1:3]).T))) if len(ie) else None
    return ate, worst


def main():
    ap = argparse.ArgumentParser()
    here = os.path.dirname(os.path.abspath(__file__))
    ws = os.environ.get('FUZZY_SLAM_WS', os.path.join(here, '..', '..', '.fuzzy_slam_ws',
                                                      os.path.basename(os.path.dirname(here))))
    ap.add_argument('--bin', default=os.path.join(ws, 'devel/lib/fuzzy_slam/bench_localization'))
    ap.add_argument('--data', default=os.environ.get('FUZZY_SLAM_DATASETS',
                                                     os.path.join(here, '..', '..', 'shared',
                                                                  'datasets')))
    ap.add_argument('--out', default=os.path.join(here, 'out', 'localization'))
    ap.add_argument('--starts', default='0,150,300,450,600,750')
    ap.add_argument('--freiburg-scans', type=int, default=100)
    ap.add_argument('--param', action='append', default=[],
                    help='name=value passed to bench_localization (repeatable)')
    a = ap.parse_args()
    d = a.data
    starts = [int(s) for s in a.starts.split(',')]
    gt = score.load(os.path.join(d, 'intel.gt.tum'))
    out = os.path.join(a.out, 'intel-seed2')
    rows, map_cpu, rss, cmd = run(a.bin, os.path.join(d, 'intel.raw.log.gz'),
                                  os.path.join(d, 'intel-seed2.raw.log.gz'), out, starts,
                                  params=a.param)
    mapping = score.load(os.path.join(out, 'mapping.tum'))
    print('Command: `%s`; peak RSS %.0f MB; mapping intel %.2f CPU ms/scan\n' % (cmd, rss, map_cpu))
    print('| start scan | prior off by (m) | scans | relocalized after (scans) | its CPU (ms) '
          '| its CPU per scan: mean / max (ms) '
          '| CPU ms/scan after | CPU ms/scan (whole run) | localized / relocalizing / lost '
          '| relocalizations | ATE vs gt (m) | worst vs mapping run (m) |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|')
    loc = score.load(os.path.join(d, 'intel-seed2.raw.log.gz').replace('.raw.log.gz', '.odom.tum'))
    for r in rows:
        ate, worst = errors(out, r['start'], gt, mapping)
        # The prior the localization ignores: the mapper's last pose (the end
        # of the mapping run) against the truth at the start scan.
        s = int(r['start'])
        t0 = loc[min(s, len(loc) - 1), 0]
        k = int(np.argmin(np.abs(mapping[:, 0] - t0)))
        off = float(np.hypot(*(mapping[-1, 1:3] - mapping[k, 1:3])))
        n = max(int(r['scans_to_relocalize']), 1) if int(r['scans_to_relocalize']) > 0 else int(
            r['scans'])
        most = r.get('relocalize_max_cpu_ms')
        print('| %s | %.1f | %s | %s | %.0f | %.1f / %s | %.2f | %.2f | %s / %s / %s | %s | %s | %s |' % (
            r['start'], off, r['scans'], r['scans_to_relocalize'], float(r['relocalize_cpu_ms']),
            float(r['relocalize_cpu_ms']) / n, '-' if most is None else '%.0f' % float(most),
            float(r['tracking_cpu_ms_per_scan']), float(r['cpu_ms_per_scan']), r['localized'],
            r['relocalizing'], r['lost'],
            r['relocalizations'], '-' if ate is None else '%.4f' % ate,
            '-' if worst is None else '%.3f' % worst))
    out = os.path.join(a.out, 'freiburg-101')
    rows, _, rss, cmd = run(a.bin, os.path.join(d, 'intel.raw.log.gz'),
                            os.path.join(d, 'freiburg-101.raw.log.gz'), out, [0],
                            a.freiburg_scans, a.param)
    r = rows[0]
    print('\nfreiburg-101 against the intel map (`%s`, peak RSS %.0f MB): %s scans, %s localized, '
          '%s relocalizing, %s lost; %.1f CPU ms/scan' % (cmd, rss, r['scans'], r['localized'],
                                                          r['relocalizing'], r['lost'],
                                                          float(r['cpu_ms_per_scan'])))


if __name__ == '__main__':
    main()
