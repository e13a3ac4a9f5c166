#!/usr/bin/python3
"""Tracking-quality benchmark (issue 18 items 3 and 6): runs fuzzy_slam_offline
on the shared logs as a new user would (the options the logs need), on intel
with ten unreadable scans (a gap) and on intel with every beam turned by
88 deg, and prints one markdown row per run: ATE against the reference, the
odometry's ATE, the quality verdict of summary.json, the registration
failures and the CPU time per scan.

  run_quality.py --binary FUZZY_SLAM_OFFLINE [--data DIR] [--out DIR]
                 [--cases a,b] [--seed N] [--compare OLD_OUT]

--compare OLD_OUT also scores every trajectory against the one an earlier
run of this script left in OLD_OUT (how much a change moved it; the only
figure for the URG log, which has no reference).
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import faulty_logs  # noqa: E402
import score  # noqa: E402
from bench_common import pin_loop_closure  # noqa: E402

MRPT_SIMUL = '/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/simul.rawlog'


def cases(data, derived):
    """name, input, extra args, reference, reference offset."""
    def carmen(name, args):
        return dict(name=name, input='%s/%s.raw.log.gz' % (data, name), args=args,
                    ref='%s/%s.gt.tum' % (data, name), ref_offset=None)
    # Loop closure off (LOOP_OFF): the scan-to-map mapper's tracking.
    return pin_loop_closure([
        carmen('intel', []),
        carmen('infinite-corridor', ['--param', 'sensor/range_max=50.9']),
        carmen('belgioioso', ['--sensor', 'sick_lms']),
        carmen('freiburg-101', ['--sensor', 'sick_lms']),
        carmen('orebro', ['--sensor', 'sick_lms']),
        carmen('seattle', ['--sensor', 'sick_lms']),
        dict(name='exp2', input=data + '/urg04lx-mines-exp2.dat.gz', args=['--sensor', 'urg04lx'],
             ref=None, ref_offset=None),
        # simul.rawlog.GT.txt holds the robot base; the laser is 0.2 m ahead.
        dict(name='simul', input=MRPT_SIMUL, args=[], ref=MRPT_SIMUL + '.GT.txt',
             ref_offset=[0.2, 0.0, 0.0]),
        dict(name='intel_gap10', input=derived + '/intel_gap10.log', args=['--max-scans', '150'],
             ref=data + '/intel.gt.tum', ref_offset=None),
        dict(name='intel_rot88', input=derived + '/intel_rot88.log', args=[],
             ref=data + '/intel.gt.tum', ref_offset=None),
    ])


def ate(est, ref, offset=None):
    if not (est and ref and os.path.exists(est) and os.path.exists(ref)):
        return None
    return score.score(score.load(est), score.load(ref), 0.02, offset)['ate_rmse']


def fmt(v, spec='%.3f'):
    return '-' if v is None else spec % v


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--binary', required=True)
    ap.add_argument('--data', default=os.environ.get('FUZZY_SLAM_DATASETS', os.path.join(
        os.path.dirname(os.path.abspath(__file__)), '..', '..', 'shared', 'datasets')))
    ap.add_argument('--out', default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  'out', 'quality'))
    ap.add_argument('--cases', default='')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--compare', default=None)
    a = ap.parse_args()
    derived = os.path.join(a.out, 'derived')
    os.makedirs(derived, exist_ok=True)
    intel = a.data + '/intel.raw.log.gz'
    if os.path.exists(intel):
        faulty_logs.gap_log(intel, derived + '/intel_gap10.log', 70, 10)
        faulty_logs.rotated_log(intel, derived + '/intel_rot88.log', 88.0)
    wanted = set(filter(None, a.cases.split(',')))
    print('| log | ATE (m) | odometry ATE (m) | vs --compare (m) | verdict | failures | '
          'refused | re-acquired | dead-reckoned | CPU ms/scan |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for c in cases(a.data, derived):
        if wanted and c['name'] not in wanted:
            continue
        if not os.path.exists(c['input']):
            print('| %s | absent: %s |' % (c['name'], c['input']))
            continue
        out = os.path.join(a.out, c['name'])
        cmd = [a.binary, '--input', c['input'], '--output', out, '--seed', str(a.seed),
               '--quiet'] + c['args']
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            print('| %s | failed (%d): %s |' % (c['name'], p.returncode, p.stderr.strip()[:200]))
            continue
        with open(os.path.join(out, 'summary.json')) as f:
            s = json.load(f)
        q = s.get('quality', {})
        run = q.get('run', {})
        traj = os.path.join(out, 'trajectory.tum')
        # The run's own odometry.tum: the same scans as its trajectory.
        odom = os.path.join(out, 'odometry.tum')
        old = os.path.join(a.compare, c['name'], 'trajectory.tum') if a.compare else None
        print('| %s | %s | %s | %s | %s | %d | %s | %s | %s | %.2f |' % (
            c['name'], fmt(ate(traj, c['ref'], c['ref_offset'])),
            fmt(ate(odom, c['ref'], c['ref_offset'])), fmt(ate(traj, old)),
            q.get('verdict', '-'), s['registration_failures'],
            run.get('refused', '-'), run.get('reacquired', '-'), q.get('scans_dead_reckoned', '-'),
            s['cpu_ms_per_scan']), flush=True)
        for line in p.stderr.splitlines():
            if 'warning' in line:
                print('  stderr: ' + line, file=sys.stderr)


if __name__ == '__main__':
    main()
