#!/usr/bin/env python3
"""Resume benchmark (issue 21): intel with loop closure mapped in two halves. The first half is
mapped and saved (--save-state), a fresh run loads the state and maps the second half
(--load-state --start-scan N): as the same log going on (--continue-log); as a new log from a known
pose (--initial-pose: the saved last pose moved by the log's odometry to the second half's first
scan; the saved odometry anchors and tracking forgotten); and as a new log from an unknown pose
(--load-state alone: its first scans placed by the global search in the saved map). Final ATE of
the whole trajectory against the uninterrupted run's (target within 10 %), the state file's size against the map images of the first half (target at most 2x), with
loop closure and without (the default: the first half mapped and saved again with loop closure off), peak
RSS (/usr/bin/time -v) of every run. Writes the section "## Resume (bench/run_resume.sh)" of
bench/RESULTS.md."""
import argparse
import datetime
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import LOOP_OFF, LOOP_ON, code_version, machine, replace_section, run_one  # noqa: E402
import score  # noqa: E402

import numpy as np  # noqa: E402

HEADING = '## Resume (bench/run_resume.sh)'


def known_pose(first_out, full_out):
    """The base pose at the second half's first scan: the saved last pose moved by the log's odometry
    from the last scan of the first half to it (intel's laser sits at the base: the log's laser and
    odometry poses coincide)."""
    last = score.load(os.path.join(first_out, 'trajectory.tum'))[-1]
    odom = score.load(os.path.join(full_out, 'odometry.tum'))
    k = int(np.searchsorted(odom[:, 0], last[0], side='right'))
    step = score.between(odom[k - 1, 1:4], odom[k, 1:4])
    return score.compose(last[1:4], step)


def ate(out, ref):
    return score.score(score.load(os.path.join(out, 'trajectory.tum')), score.load(ref))['ate_rmse']


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--binary', required=True)
    ap.add_argument('--data', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--results', required=True)
    ap.add_argument('--seeds', default='1')
    ap.add_argument('--command', default='bash bench/run_resume.sh')
    ap.add_argument('--section', default=HEADING)
    ap.add_argument('--jobs', default='1')  # runs are sequential (peak RSS, CPU clean)
    ap.add_argument('--cases', default='')
    a = ap.parse_args()
    log, ref = a.data + '/intel.raw.log.gz', a.data + '/intel.gt.tum'
    if not (os.path.exists(log) and os.path.exists(ref)):
        print('run_resume: %s or %s missing, nothing to run' % (log, ref))
        return 0
    rows = []
    for seed in [int(s) for s in a.seeds.split()]:
        base = {'input': log, 'args': list(LOOP_ON)}
        full_out, full = run_one(a.binary, dict(base, name='full'), seed, a.out, timed=True)
        half = full['scans_read'] // 2
        state = os.path.join(a.out, 'state_seed%d.fzs' % seed)
        half_out, first = run_one(a.binary, dict(base, name='first_half',
                                                 args=base['args'] + ['--max-scans', str(half),
                                                                      '--save-state', state]),
                                  seed, a.out, timed=True)
        # Loop closure off: the first half's state against its PNGs.
        state_off = os.path.join(a.out, 'state_off_seed%d.fzs' % seed)
        off_out, off = run_one(a.binary, {'input': log, 'name': 'first_half_loop_closure_off',
                                          'args': LOOP_OFF + ['--max-scans', str(half), '--save-state', state_off]},
                               seed, a.out, timed=True)
        resumed = {}
        pose = ','.join('%.9f' % v for v in known_pose(half_out, full_out))
        for name, extra in (('resumed_same_log', ['--continue-log']),
                            ('resumed_known_pose', ['--initial-pose', pose]),
                            ('resumed_unknown_pose', [])):
            out, s = run_one(a.binary, dict(base, name=name,
                                            args=base['args'] + ['--load-state', state,
                                                                 '--start-scan', str(half)] + extra),
                             seed, a.out, timed=True)
            resumed[name] = (out, s)
        images = sum(os.path.getsize(os.path.join(half_out, f))
                     for f in ('occupied.png', 'space.png', 'combined.png'))
        pgm = os.path.getsize(os.path.join(half_out, 'map.pgm'))
        images_off = sum(os.path.getsize(os.path.join(off_out, f))
                         for f in ('occupied.png', 'space.png', 'combined.png'))
        full_ate = ate(full_out, ref)
        row = {'seed': seed, 'half': half, 'scans': full['scans_read'], 'full_ate': full_ate,
               'state_bytes': os.path.getsize(state), 'png_bytes': images, 'pgm_bytes': pgm,
               'state_off_bytes': os.path.getsize(state_off), 'png_off_bytes': images_off,
               'rss_off': off['time_v']['max_rss_mb'],
               'rss': {'full': full['time_v']['max_rss_mb'], 'first_half': first['time_v']['max_rss_mb']},
               'wall': {'full': full['time_v']['wall_s'], 'first_half': first['time_v']['wall_s']}}
        for name, (out, s) in resumed.items():
            row[name] = ate(out, ref)
            row['rss'][name] = s['time_v']['max_rss_mb']
            row['wall'][name] = s['time_v']['wall_s']
            row[name + '_loops'] = s['loops_accepted']
        row['full_loops'] = full['loops_accepted']
        rows.append(row)
        print('seed %d: full ATE %.4f m, same log %.4f m, known pose %.4f m, unknown pose %.4f m; '
              'state %.2f MB, PNGs %.2f MB; loop closure off: state %.2f MB, PNGs %.2f MB' % (
                  seed, full_ate, row['resumed_same_log'], row['resumed_known_pose'],
                  row['resumed_unknown_pose'], row['state_bytes'] / 1e6, images / 1e6,
                  row['state_off_bytes'] / 1e6, images_off / 1e6))

    mb = 1024.0 * 1024.0
    lines = [a.section, '',
             'Machine: %s. Date: %s. Commit: %s. Command: `%s`.' % (
                 machine(), datetime.date.today().isoformat(), code_version(), a.command), '',
             'intel (`intel.raw.log.gz`, loop closure on, `--param loop_closure/enabled=true`), split at '
             'half its scans: the first half mapped with `--max-scans N --save-state FILE`, then a fresh '
             'process `--load-state FILE --start-scan N` maps the second half. *Known pose*: the second '
             'half as a new log from `--initial-pose`: the saved last pose moved by the log\'s odometry '
             'to the second half\'s first scan (the saved odometry anchors and tracking forgotten, '
             '`Mapper::resumeAt`); *unknown pose*: a new log with no pose given (no '
             '`--initial-pose`): its first scans are placed by the global search in the saved map '
             '(`Mapper::resumeByRelocalization`), then mapping goes on; *same log*: `--continue-log`, the '
             'saved tracking state goes on. ATE (RMSE, m) of the whole trajectory (both halves) against '
             '`intel.gt.tum`; target: within 10 % of the uninterrupted run. State file against the '
             'first half\'s three fuzzy layer PNGs (occupied, space, combined; `--save-map` writes the '
             'same) and its map.pgm; target: at most 2x the PNGs. *Loop closure off*: the first half mapped and '
             'saved again without loop closure (the default; the state keeps the integrated scans, the map is '
             'drawn from them on load), its state file against its PNGs, and the peak RSS of that run. Peak '
             'RSS: `/usr/bin/time -v`.', '',
             '| seed | scans (half) | ATE full | ATE same log (ratio) | ATE known pose (ratio) '
             '| ATE unknown pose (ratio) | loops full / same / known / unknown '
             '| state file MB | PNGs MB (ratio) | map.pgm MB | loop closure off: state file MB, PNGs MB (ratio), '
             'peak RSS MB | peak RSS MB full / first / same / known / unknown '
             '| wall s full / first / same / known / unknown |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        names = ('resumed_same_log', 'resumed_known_pose', 'resumed_unknown_pose')
        lines.append('| %d | %d (%d) | %.4f | %s | %s / %s | %.2f | %.2f (%.2fx) | %.2f | %.2f, %.2f (%.2fx), %.0f '
                     '| %s | %s |' % (
            r['seed'], r['scans'], r['half'], r['full_ate'],
            ' | '.join('%.4f (%.3f)' % (r[n], r[n] / r['full_ate']) for n in names),
            r['full_loops'], ' / '.join('%d' % r[n + '_loops'] for n in names),
            r['state_bytes'] / mb, r['png_bytes'] / mb, r['state_bytes'] / r['png_bytes'], r['pgm_bytes'] / mb,
            r['state_off_bytes'] / mb, r['png_off_bytes'] / mb, r['state_off_bytes'] / r['png_off_bytes'],
            r['rss_off'],
            ' / '.join('%.0f' % r['rss'][n] for n in ('full', 'first_half') + names),
            ' / '.join('%.1f' % r['wall'][n] for n in ('full', 'first_half') + names)))
    replace_section(a.results, a.section, '\n'.join(lines) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
