#!/usr/bin/python3
"""Runs fuzzy_slam_offline on the shared logs, judges each run's map.pgm
against a counting grid of the run's own scans at the run's own poses
(fuzzy_occupancy_check) and writes the "## Occupancy grid" section of
bench/RESULTS.md (other sections are kept). Called by run_occupancy.sh after
the build; see there for the environment variables.
"""
import argparse
import datetime
import json
import os
import re
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import MRPT_DATASETS, code_version, machine, pin_loop_closure, replace_section  # noqa: E402

SECTION = '## Occupancy grid against the laser\'s own evidence (bench/run_occupancy.sh)'
SICK = ['--sensor', 'sick_lms']


def cases(data):
    """name, label, input, arguments given to both the runner and the check."""
    # Loop closure off (LOOP_OFF): the scan-to-map mapper's map.
    return pin_loop_closure([
        dict(name='intel', label='intel', input=data + '/intel.raw.log.gz', args=SICK),
        dict(name='exp2', label='urg04lx-mines-exp2, with odometry', input=data + '/urg04lx-mines-exp2.dat.gz',
             args=['--sensor', 'urg04lx']),
        # Its 51 m readings are the no-returns.
        dict(name='infinite_corridor', label='infinite-corridor (range_max 50.9 m)',
             input=data + '/infinite-corridor.raw.log.gz', args=SICK + ['--param', 'sensor/range_max=50.9']),
        dict(name='belgioioso', label='belgioioso', input=data + '/belgioioso.raw.log.gz', args=SICK),
        dict(name='freiburg101', label='freiburg-101', input=data + '/freiburg-101.raw.log.gz', args=SICK),
        dict(name='orebro', label='orebro', input=data + '/orebro.raw.log.gz', args=SICK),
        dict(name='seattle', label='seattle', input=data + '/seattle.raw.log.gz', args=SICK),
        dict(name='simul', label='MRPT simul.rawlog', input=MRPT_DATASETS + '/simul.rawlog', args=[]),
    ])


def run_one(offline, check, case, seed, out_root):
    out = os.path.join(out_root, case['name'], 'seed%d' % seed)
    cmd = ['/usr/bin/time', '-v', offline, '--input', case['input'], '--output', out, '--seed', str(seed),
           '--quiet'] + case['args']
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError('%s failed (%d): %s' % (' '.join(cmd), p.returncode, p.stderr.strip()))
    rss = re.search(r'Maximum resident set size \(kbytes\): (\d+)', p.stderr)
    with open(os.path.join(out, 'summary.json')) as f:
        summary = json.load(f)
    # The check takes the same --sensor / --param as the run: the same scans.
    ccmd = [check, '--input', case['input'], '--run', out, '--image', os.path.join(out, 'occupancy_check.png')]
    ccmd += [a for a in case['args']]
    c = subprocess.run(ccmd, capture_output=True, text=True)
    if c.returncode != 0:
        raise RuntimeError('%s failed (%d): %s' % (' '.join(ccmd), c.returncode, c.stderr.strip()))
    result = json.loads(c.stdout)
    result['peak_rss_mb'] = int(rss.group(1)) / 1024.0 if rss else None
    result['map_memory_mb'] = summary['map_memory_mb']
    return result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--offline', required=True, help='fuzzy_slam_offline')
    ap.add_argument('--check', required=True, help='fuzzy_occupancy_check')
    ap.add_argument('--data', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--results', required=True)
    ap.add_argument('--seeds', default='1 2 3')
    ap.add_argument('--command', default='bash bench/run_occupancy.sh')
    ap.add_argument('--section', default=SECTION)
    ap.add_argument('--cases', default='', help='case names to run (default: all)')
    ap.add_argument('--runner-code', default='', help='what the --offline binary was built from, when '
                    'not this checkout')
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split()]
    commit = code_version()
    if a.runner_code:
        commit = 'the runner %s, the check at %s' % (a.runner_code, commit)

    rows, detail, skipped = [], [], []
    wanted = a.cases.split()
    for c in cases(a.data):
        if wanted and c['name'] not in wanted:
            continue
        if not os.path.exists(c['input']):
            skipped.append('%s (missing %s)' % (c['label'], c['input']))
            continue
        res = []
        for s in seeds:
            r = run_one(a.offline, a.check, c, s, a.out)
            res.append(r)
            print('%s seed %d: %s' % (c['name'], s, json.dumps(r)), flush=True)
            detail.append('| %s | %d | %d | %d | %.1f / %.1f / %.1f | %d | %.1f | %.1f | %.0f | %.1f |' % (
                c['label'], s, r['scans'], r['obstacle_cells'], r['occupied_pct'], r['unknown_pct'],
                r['free_pct'], r['map_occupied_cells'], r['on_free_pct'], r['free_shown_free_pct'],
                r['peak_rss_mb'] or 0, r['map_memory_mb']))

        def med(key):
            return float(np.median([r[key] for r in res]))

        def rng(key):
            v = [r[key] for r in res]
            return '%.1f (%.1f-%.1f)' % (float(np.median(v)), min(v), max(v))
        rows.append('| %s | %s | %.1f | %s | %s | %.1f | %.0f |' % (
            c['label'], rng('occupied_pct'), med('unknown_pct'), rng('free_pct'), rng('on_free_pct'),
            med('free_shown_free_pct'), med('peak_rss_mb')))

    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    lines = [a.section, '',
             'Machine: %s. Date: %s. Code: %s.' % (machine(), now, commit),
             'Command: `%s` (seeds %s; each run `fuzzy_slam_offline --input LOG --output DIR --seed N ARGS`, '
             'then `fuzzy_occupancy_check --input LOG --run DIR ARGS` with the same ARGS).' % (
                 a.command, ', '.join(map(str, seeds))),
             'The check (src/tools/fuzzy_occupancy_check.cpp) builds a counting grid from the log\'s scans at the '
             'run\'s laser poses (trajectory.tum), with the sensor profile\'s range limits and the mapper\'s '
             'deskew: per valid reading a hit in the cell of its end point and a pass-through in every cell '
             'its beam crosses before it (no-returns add nothing). Obstacle cell: hits / (hits + '
             'pass-throughs) >= 0.5 with >= 3 hits; counted free: that ratio < 0.5 with >= 3 readings. '
             'Occupied = map.pgm has an occupied cell within one cell (3 x 3) of the obstacle cell; free / '
             'unknown = else, by the cell itself. On free space = map.pgm\'s occupied cells that are '
             'counted free with no obstacle cell within one cell, as a share of all its occupied cells. '
             'Free shown free = the counted free cells map.pgm marks free. '
             'Median over the seeds (range). Targets (exp2, intel): occupied >= 90 %, free <= 2 %, on free '
             'space <= 3 %. Peak RSS of the runner (`/usr/bin/time -v`).',
             '',
             '| log | obstacle cells occupied % | unknown % | free % | map\'s occupied cells on free space % '
             '| free shown free % | peak RSS MB |',
             '|---|---|---|---|---|---|---|'] + rows
    if skipped:
        lines += ['', 'Skipped: ' + '; '.join(skipped) + '.']
    lines += ['', 'Per run:', '',
              '| log | seed | scans | obstacle cells | occupied / unknown / free % | map occupied cells '
              '| on free space % | free shown free % | peak RSS MB | map memory MB |',
              '|---|---|---|---|---|---|---|---|---|---|'] + detail + ['']
    section = '\n'.join(lines) + '\n'
    replace_section(a.results, a.section, section)
    print(section)


if __name__ == '__main__':
    main()
