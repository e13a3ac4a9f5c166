#!/usr/bin/python3
"""Runs fuzzy_slam_offline on the benchmark logs with several seeds, scores
every trajectory with score.py and writes the "## Accuracy" section of
bench/RESULTS.md (other sections are kept). Called by run_accuracy.sh after
the build; see there for the environment variables.
"""
import argparse
import concurrent.futures
import datetime
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402
from bench_common import (LOOP_ON, MRPT_DATASETS, code_version, fmt, judge_loops, machine,  # noqa: E402
                          med_worst, median, pin_loop_closure, replace_section, run_one)

SECTION = '## Accuracy (bench/run_accuracy.sh)'


def cases(data, derived):
    """name, label, input, offline args, reference (None: no ground truth),
    reference offset, odometry baseline file (None: the run's odometry.tum)."""
    # A case without LOOP_ON runs the scan-to-map mapper alone (LOOP_OFF).
    return pin_loop_closure([
        dict(name='intel', label='intel, with odometry', input=data + '/intel.raw.log.gz', args=[],
             ref=data + '/intel.gt.tum', ref_offset=None, odom=data + '/intel.odom.tum'),
        # simul.rawlog.GT.txt holds the robot base; the laser is 0.2 m ahead.
        dict(name='simul', label='MRPT simul.rawlog, with odometry', input=MRPT_DATASETS + '/simul.rawlog',
             args=[], ref=MRPT_DATASETS + '/simul.rawlog.GT.txt', ref_offset=[0.2, 0.0, 0.0], odom=None),
        # Loop closure (issue 7) on the same logs, and a harder intel: every
        # second scan dropped (scans ~1 m / ~40 deg apart), with and without.
        dict(name='intel_lc', label='intel, with odometry, loop closure', input=data + '/intel.raw.log.gz',
             args=LOOP_ON, ref=data + '/intel.gt.tum', ref_offset=None, odom=data + '/intel.odom.tum'),
        dict(name='simul_lc', label='MRPT simul.rawlog, with odometry, loop closure',
             input=MRPT_DATASETS + '/simul.rawlog', args=LOOP_ON, ref=MRPT_DATASETS + '/simul.rawlog.GT.txt',
             ref_offset=[0.2, 0.0, 0.0], odom=None),
        dict(name='intel_half', label='intel, every second scan', input=data + '/intel.raw.log.gz',
             args=['--keep-every', '2'], ref=data + '/intel.gt.tum', ref_offset=None, odom=data + '/intel.odom.tum'),
        dict(name='intel_half_lc', label='intel, every second scan, loop closure', input=data + '/intel.raw.log.gz',
             args=['--keep-every', '2'] + LOOP_ON, ref=data + '/intel.gt.tum', ref_offset=None,
             odom=data + '/intel.odom.tum'),
        # intel with its odometry error doubled (bench/double_odometry_error.py).
        dict(name='intel_odom2', label='intel, odometry error doubled', input=derived + '/intel_odom2.log.gz',
             args=[], ref=data + '/intel.gt.tum', ref_offset=None, odom=derived + '/intel_odom2.odom.tum'),
        dict(name='intel_odom2_lc', label='intel, odometry error doubled, loop closure',
             input=derived + '/intel_odom2.log.gz', args=LOOP_ON, ref=data + '/intel.gt.tum', ref_offset=None,
             odom=derived + '/intel_odom2.odom.tum'),
        # A long loop of the simulated world (bench/sim_long_loop.py: 3 laps, 110 m, odometry
        # error twice the simulator's own).
        dict(name='sim_loop', label='simulated corridor loop, 3 laps', input=derived + '/sim_loop.log.gz',
             args=['--sensor', 'urg04lx'], ref=derived + '/sim_loop.gt.tum', ref_offset=None,
             odom=derived + '/sim_loop.odom.tum'),
        dict(name='sim_loop_lc', label='simulated corridor loop, 3 laps, loop closure',
             input=derived + '/sim_loop.log.gz', args=['--sensor', 'urg04lx'] + LOOP_ON,
             ref=derived + '/sim_loop.gt.tum', ref_offset=None, odom=derived + '/sim_loop.odom.tum',
             laser_on_base=[0.145, 0.0, 0.0]),
        dict(name='urg_odom', label='URG-04LX exp2, with odometry', input=data + '/urg04lx-mines-exp2.dat.gz',
             args=[], ref=None, ref_offset=None, odom=None),
        dict(name='urg_noodom', label='URG-04LX exp2, without odometry',
             input=data + '/urg04lx-mines-exp2.dat.gz', args=['--no-odometry'], ref=None, ref_offset=None,
             odom=None),
    ])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--binary', required=True)
    ap.add_argument('--data', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--results', required=True)
    ap.add_argument('--seeds', default='1 2 3 4 5')
    ap.add_argument('--jobs', type=int, default=1)
    ap.add_argument('--command', default='bash bench/run_accuracy.sh')
    # A seed study writes its own section and may run only some cases.
    ap.add_argument('--section', default=SECTION, help='heading of the section written')
    ap.add_argument('--cases', default='', help='case names to run (default: all)')
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split()]

    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    commit = code_version()

    # Derived logs for the harder cases, made from the datasets (not stored).
    derived = os.path.join(a.out, 'derived')
    if os.path.exists(a.data + '/intel.raw.log.gz') and os.path.exists(a.data + '/intel.gt.tum'):
        subprocess.run([sys.executable, os.path.join(repo, 'bench', 'double_odometry_error.py'),
                        a.data + '/intel.raw.log.gz', a.data + '/intel.gt.tum',
                        derived + '/intel_odom2.log.gz'], check=True)

    if os.path.isdir(os.path.join(repo, 'scripts', 'fuzzy_slam_sim')):
        subprocess.run([sys.executable, os.path.join(repo, 'bench', 'sim_long_loop.py'),
                        derived + '/sim_loop', '--laps', '3', '--odometry-error', '2'], check=True,
                       stdout=subprocess.DEVNULL)

    todo, skipped = [], []
    wanted = a.cases.split()
    for c in cases(a.data, derived):
        if wanted and c['name'] not in wanted:
            continue
        missing = [p for p in (c['input'], c['ref'], c['odom']) if p and not os.path.exists(p)]
        if missing:
            skipped.append('%s (missing %s)' % (c['label'], ', '.join(missing)))
        else:
            todo.append(c)

    runs = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = {pool.submit(run_one, a.binary, c, s, a.out): (c['name'], s) for c in todo for s in seeds}
        for fut in concurrent.futures.as_completed(futures):
            runs[futures[fut]] = fut.result()
            print('done %s seed %d' % futures[fut], flush=True)

    rows = []
    detail = []
    loop_rows = []
    for c in todo:
        ate, r1t, r1r, r5t, r5r, cpu, agree = [], [], [], [], [], [], []
        odom_score = None
        for s in seeds:
            out, summary = runs[(c['name'], s)]
            cpu.append(summary['cpu_ms_per_scan'])
            traj = score.load(os.path.join(out, 'trajectory.tum'))
            detail.append('| %s | %d | %d | %d | %d | %.2f | %.2f |' % (
                c['label'], s, summary['scans_read'], summary['scans_used'], summary['registration_failures'],
                summary['ms_per_scan_median'], summary['ms_per_scan_p95']))
            loops = judge_loops(c, out, traj)
            if loops:
                loop_rows.append('| %s | %d | %d | %d | %.3f | %.3f | %d | %.3f | %.3f |' % ((c['label'], s) + loops))
            if c['ref']:
                sc = score.score(traj, score.load(c['ref']), ref_offset=c['ref_offset'])
                ate.append(sc['ate_rmse'])
                r1t.append(sc['rpe_1m_trans']), r1r.append(sc['rpe_1m_rot_deg'])
                r5t.append(sc['rpe_5m_trans']), r5r.append(sc['rpe_5m_rot_deg'])
                if odom_score is None:
                    odom = score.load(c['odom'] or os.path.join(out, 'odometry.tum'))
                    odom_score = score.score(odom, score.load(c['ref']), ref_offset=c['ref_offset'])
            if c['name'] == 'urg_noodom' and ('urg_odom', s) in runs:
                # No ground truth: the two runs of the same seed against each other.
                other = score.load(os.path.join(runs[('urg_odom', s)][0], 'trajectory.tum'))
                agree.append(score.score(traj, other)['ate_rmse'])
        if c['ref']:
            rows.append('| %s | %s | %s / %s | %s / %s | %s | %s | %s / %s | %s / %s |' % (
                c['label'], med_worst(ate), fmt(median(r1t)), fmt(median(r1r), 2), fmt(median(r5t)),
                fmt(median(r5r), 2), fmt(median(cpu), 2), fmt(odom_score['ate_rmse']),
                fmt(odom_score['rpe_1m_trans']), fmt(odom_score['rpe_1m_rot_deg'], 2),
                fmt(odom_score['rpe_5m_trans']), fmt(odom_score['rpe_5m_rot_deg'], 2)))
        elif agree:
            rows.append('| %s | %s against the run with odometry (same seed) | | | %s | | | |' % (
                c['label'], med_worst(agree), fmt(median(cpu), 2)))
        else:
            rows.append('| %s | (no ground truth) | | | %s | | | |' % (c['label'], fmt(median(cpu), 2)))

    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    lines = [a.section, '',
             'Machine: %s. Date: %s. Code: %s.' % (machine(), now, commit),
             'Command: `%s` (seeds %s; each run `fuzzy_slam_offline --input LOG --output DIR --seed N`, '
             'defaults chosen by the log).' % (a.command, ', '.join(map(str, seeds))),
             'Scores: `bench/score.py` (ATE RMSE after least-squares SE(2) alignment; RPE over pose pairs 1 m and '
             '5 m of reference path apart: mean translation error / mean absolute rotation error). '
             'ATE is the median (worst) of the seeds, RPE and CPU the median; CPU ms per scan = process CPU '
             'time / scans.',
             '',
             '| case | ATE RMSE m, median (worst) | RPE 1 m, m / deg | RPE 5 m, m / deg | CPU ms/scan '
             '| odometry alone: ATE m | RPE 1 m | RPE 5 m |',
             '|---|---|---|---|---|---|---|---|'] + rows
    if skipped:
        lines += ['', 'Skipped: ' + '; '.join(skipped) + '.']
    if loop_rows:
        lines += ['', 'Loop edges against the reference (`bench/check_loops.py`; wrong = more than 0.3 m or 5 deg '
                  'off). By anchors: the edge between two submap anchors against the reference\'s relative pose '
                  'of the two anchor scans. By content: against the reference pose of each submap\'s frame as '
                  'its scans put it (the median over the submap\'s scans of the reference pose composed with '
                  'the scan\'s offset from the anchor in the run), so an anchor scan registered badly inside '
                  'its own submap (a sharp turn) does not count against a match of the content, which is '
                  'what the loop edge moves:', '',
                  '| case | seed | accepted loop edges | wrong by anchors | edge error median m | max m '
                  '| wrong by content | median m | max m |',
                  '|---|---|---|---|---|---|---|---|---|'] + loop_rows
    lines += ['', 'Per run:', '', '| case | seed | scans read | used | registration failures | ms/scan median '
              '| p95 |', '|---|---|---|---|---|---|---|'] + detail + ['']
    section = '\n'.join(lines) + '\n'
    write_section(a.results, a.section, section)
    print(section)

    replace_section(a.results, a.section, section)
    print(section)


if __name__ == '__main__':
    main()
