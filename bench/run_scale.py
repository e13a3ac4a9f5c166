#!/usr/bin/python3
"""Scale benchmark (issue 20): runs fuzzy_slam_offline with loop closure on every shared log
with a reference, the URG-04LX log, MRPT's simul.rawlog and harder logs made from them;
measures accuracy (score.py), CPU per scan, peak RSS, map memory and loop edges
(check_loops.py) against the issue's targets and writes the section
"## Scale (bench/run_scale.sh)" of bench/RESULTS.md (other sections are kept). Called by
run_scale.sh after the build; see there for the environment variables.

Every case NAME (loop closure on) has a twin NAME_off (loop closure off) for comparison.
"""
import argparse
import concurrent.futures
import datetime
import glob
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import repeat_log  # noqa: E402
import score  # noqa: E402
from bench_common import (LOOP_OFF, LOOP_ON, MRPT_DATASETS, REPO, code_version, fmt, judge_loops,  # noqa: E402
                          loop_closure_on, machine, med_worst, median, replace_section, run_one)

SECTION = '## Scale (bench/run_scale.sh)'

# What each log's header, PARAM lines and ranges say, in one place. The runs pass no sensor
# options: the runner picks the profile and the no-return value from the first scans (as a new
# user gets it); `sensor` is the profile it must pick (a run that picks another fails). `args`:
# what the reader does not find by itself; the laser's mount on the robot base as the reader
# takes it (the references are laser poses, the loop anchors base poses).
LOGS = {
    'intel': dict(sensor='sick_lms', args=[],
                  why='180 beams over 180 deg; no-return 81.83 m (beyond sick_lms\'s 80 m)'),
    'infinite-corridor': dict(
        sensor='sick_lms', args=[],
        why='180 beams over 180 deg, no PARAM lines; its no-returns read 51.01-51.16 m (about 4,700; '
            'real readings end at 50.86 m): found by the runner in the first scans'),
    'belgioioso': dict(
        sensor='sick_lms', args=[], laser_on_base=[-0.04, 0.0, 0.0],
        why='361 beams, PARAM laser_front_laser_resolution 0.5 (180 deg); no-return 81.91 m; '
            'PARAM robot_frontlaser_offset 0.0, then -0.04 (the reader takes the last)'),
    'freiburg-101': dict(
        sensor='sick_lms', args=[], laser_on_base=[-0.04, 0.0, 0.0],
        why='360 beams, PARAM laser_front_laser_resolution 0.5; no-return 81.83 / 81.91 m; '
            'PARAM robot_frontlaser_offset -0.04'),
    'orebro': dict(
        sensor='sick_lms', args=[],
        why='181 beams, no PARAM lines (180 deg, 1 deg apart); its no-returns read 32.759-32.767 m '
            '(968 of them; 32767 mm): found by the runner in the first scans'),
    'seattle': dict(sensor='sick_lms', args=[],
                    why='361 beams, no PARAM lines (180 deg, 0.5 deg apart); no-return 81.87-81.91 m'),
    'urg04lx': dict(sensor='urg04lx', args=[], why='682 beams over 240 deg, 0 = no return'),
    'simul': dict(sensor='sick_lms', args=[],
                  why='MRPT\'s simulated laser: 361 beams over 180 deg, maxRange 80 m, 0.2 m ahead of '
                      'the base (its truth holds the base)'),
    'sim': dict(sensor='urg04lx', args=[], laser_on_base=[0.145, 0.0, 0.0],
                why='scripts/fuzzy_slam_sim\'s URG-04LX, 0.145 m ahead of the base'),
    'sim_campus': dict(sensor='sick_lms', args=[], laser_on_base=[0.2, 0.0, 0.0],
                       why='scripts/fuzzy_slam_sim\'s SICK LMS on the campus: 361 beams, PARAM '
                           'laser_front_laser_resolution 0.5 and fov 180; no-return 81.91 m; PARAM '
                           'robot_frontlaser_offset 0.2'),
    'sim_corridors': dict(sensor='sick_lms', args=[],
                          why='scripts/fuzzy_slam_sim\'s SICK LMS as on infinite-corridor: 180 beams, PARAM '
                              'laser_front_laser_resolution 1 and fov 179, robot_front_laser_max 50.86; no-return '
                              '51.1 m: found by the runner in the first scans'),
}

SHARED = ['intel', 'infinite_corridor', 'belgioioso', 'freiburg_101', 'orebro', 'seattle', 'urg', 'simul']
# The cases whose loop-closure-off twin runs by default: every one but the repeated log (the
# evidence for loop closure on by default).
OFF_TWINS = SHARED + ['ic_half', 'ic_odom2', 'sim_loop', 'sim_campus', 'sim_corridors']
LAPS, PASSES = 10, 5


# Targets: (text, check(stats of the case, stats of every case) -> True / False / None).
def t_ate_median(limit):
    return ('ATE median <= %g m' % limit, lambda s, _: median(s['ate']) <= limit if s['ate'] else None)


def t_ate_every(limit):
    return ('ATE every seed <= %g m' % limit, lambda s, _: max(s['ate']) <= limit if s['ate'] else None)


def t_rpe5(limit_m, limit_deg):
    return ('RPE 5 m <= %g m / %g deg' % (limit_m, limit_deg),
            lambda s, _: median(s['rpe5t']) <= limit_m and median(s['rpe5r']) <= limit_deg if s['rpe5t'] else None)


def t_rpe5_vs_off(name):
    # Judged at the table's precision (0.001 m, 0.01 deg): medians of 3 seeds differ below it by chance.
    def check(s, every):
        off = every.get(name + '_off')
        if not off or not off['rpe5t'] or not s['rpe5t']:
            return None
        return (round(median(s['rpe5t']), 3) <= round(median(off['rpe5t']), 3) and
                round(median(s['rpe5r']), 2) <= round(median(off['rpe5r']), 2))
    return ('RPE 5 m no worse than loop closure off', check)


def t_rss(limit):
    return ('peak RSS <= %g MB' % limit, lambda s, _: max(s['rss']) <= limit)


def t_cpu(limit):
    return ('CPU <= %g ms/scan' % limit, lambda s, _: median(s['cpu']) <= limit)


def t_map_memory(limit):
    return ('map memory <= %g MB' % limit, lambda s, _: max(s['mem']) <= limit)


def t_memory_ratio(limit):
    return ('map memory <= %gx of one pass' % limit, lambda s, _: max(s['ratio']) <= limit if s['ratio'] else None)


T_NO_WRONG_LOOP = ('no wrong loop (by content)', lambda s, _: sum(s['wrong_c']) == 0 if s['wrong_c'] else None)


def cases(data, derived):
    """Loop closure on. Keys: name, label, log (LOGS), input, ref (None: no reference),
    ref_offset, odom (the odometry baseline; None: the run's odometry.tum), seeds (default),
    args (beyond the log's), targets; pass_of: the log repeated (its first pass is also run alone)."""
    out = []

    def add(name, label, log, inp, ref=None, odom=None, seeds=(1, 2, 3), args=(), ref_offset=None, targets=(),
            **extra):
        out.append(dict(name=name, label=label, log=log, input=inp, ref=ref, odom=odom, seeds=list(seeds),
                        args=list(args), ref_offset=ref_offset, targets=list(targets), **extra))

    def radish(log):
        return data + '/%s.raw.log.gz' % log, data + '/%s.gt.tum' % log, data + '/%s.odom.tum' % log

    ic, intel = radish('infinite-corridor'), radish('intel')
    add('intel', 'intel', 'intel', *intel, seeds=range(1, 6),
        targets=[t_ate_median(0.06), t_rpe5(0.06, 0.8), t_rss(150), T_NO_WRONG_LOOP])
    add('infinite_corridor', 'infinite-corridor', 'infinite-corridor', *ic,
        targets=[t_ate_median(0.3), t_ate_every(0.5), t_rss(300), t_cpu(1.5), T_NO_WRONG_LOOP])
    for name, log in (('belgioioso', 'belgioioso'), ('freiburg_101', 'freiburg-101'), ('orebro', 'orebro'),
                      ('seattle', 'seattle')):
        add(name, log, log, *radish(log),
            targets=[t_ate_median(0.10), t_rpe5_vs_off(name), t_rss(200), t_cpu(3), T_NO_WRONG_LOOP])
    add('urg', 'URG-04LX exp2 (no reference)', 'urg04lx', data + '/urg04lx-mines-exp2.dat.gz',
        targets=[t_cpu(1), t_map_memory(20)])
    # simul.rawlog.GT.txt holds the robot base; the laser is 0.2 m ahead.
    add('simul', 'MRPT simul.rawlog', 'simul', MRPT_DATASETS + '/simul.rawlog', MRPT_DATASETS + '/simul.rawlog.GT.txt',
        ref_offset=[0.2, 0.0, 0.0], targets=[T_NO_WRONG_LOOP])
    # Harder cases made from the data (bench/out, never committed).
    add('ic_half', 'infinite-corridor, every second scan', 'infinite-corridor', *ic, args=['--keep-every', '2'],
        targets=[T_NO_WRONG_LOOP])
    add('ic_odom2', 'infinite-corridor, odometry error doubled', 'infinite-corridor',
        derived + '/ic_odom2.log.gz', ic[1], derived + '/ic_odom2.odom.tum', targets=[T_NO_WRONG_LOOP],
        make=(['double_odometry_error.py', ic[0], ic[1], derived + '/ic_odom2.log.gz'],
              [ic[0], ic[1]], ['.log.gz', '.odom.tum']))
    # The simulated logs are made by the simulator and bench/sim_log.py.
    sim_sources = glob.glob(os.path.join(REPO, 'scripts', 'fuzzy_slam_sim', '*.py')) + \
        [os.path.join(REPO, 'bench', 'sim_log.py')]
    sim = derived + '/sim_loop%d' % LAPS
    add('sim_loop', 'simulated corridor loop, %d laps' % LAPS, 'sim', sim + '.log.gz', sim + '.gt.tum',
        sim + '.odom.tum', targets=[T_NO_WRONG_LOOP],
        make=(['sim_long_loop.py', sim, '--laps', str(LAPS), '--odometry-error', '2'], sim_sources,
              ['.log.gz', '.gt.tum', '.odom.tum']))
    campus = derived + '/sim_campus'
    add('sim_campus', 'simulated outdoor campus, SICK LMS 80 m, 1.6 km', 'sim_campus', campus + '.log.gz',
        campus + '.gt.tum', campus + '.odom.tum', targets=[t_ate_median(0.3), t_rss(300), t_cpu(1.5), T_NO_WRONG_LOOP],
        make=(['sim_campus.py', campus, '--seed', '1'], sim_sources, ['.log.gz', '.gt.tum', '.odom.tum']))
    corridors = derived + '/sim_corridors'
    add('sim_corridors', 'simulated infinite-corridor (exact truth), 1.9 km', 'sim_corridors', corridors + '.log.gz',
        corridors + '.gt.tum', corridors + '.odom.tum', targets=[t_ate_median(0.3), T_NO_WRONG_LOOP],
        make=(['sim_corridors.py', corridors, '--seed', '1'], sim_sources, ['.log.gz', '.gt.tum', '.odom.tum']))
    x5 = derived + '/intel_x%d' % PASSES
    add('intel_x5', 'intel played %d times in a row' % PASSES, 'intel', x5 + '.log.gz', x5 + '.gt.tum',
        x5 + '.odom.tum', targets=[t_memory_ratio(1.3), T_NO_WRONG_LOOP],
        pass_of=intel[0],
        make=(['repeat_log.py', intel[0], intel[1], x5, '--passes', str(PASSES)],
              [intel[0], intel[1]], ['.log.gz', '.gt.tum', '.odom.tum']))
    return out


def with_twins(on_cases):
    """Each case with loop closure on, and its twin NAME_off without it (no targets)."""
    every = []
    for c in on_cases:
        settings = LOGS[c['log']]
        on = dict(c, args=settings['args'] + c['args'] + LOOP_ON,
                  laser_on_base=settings.get('laser_on_base'))
        off = dict(on, name=c['name'] + '_off', label=c['label'] + ', loop closure off', targets=[],
                   args=settings['args'] + c['args'] + LOOP_OFF)
        every += [on, off]
    return every


def make_derived(case):
    """Writes the case's derived log unless it is there and newer than what it is made from."""
    script, deps, suffixes = case['make']
    cmd = [sys.executable, os.path.join(REPO, 'bench', script[0])] + script[1:]
    prefix = case['input'][:-len('.log.gz')]
    outputs = [prefix + s for s in suffixes]
    deps = deps + [cmd[1], os.path.join(REPO, 'bench', 'score.py')]
    if all(os.path.exists(o) for o in outputs) and \
            min(os.path.getmtime(o) for o in outputs) > max(os.path.getmtime(d) for d in deps):
        return
    os.makedirs(os.path.dirname(prefix), exist_ok=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def known_cells(pgm_path):
    """Cells the runner's map.pgm (P5, one comment line, width height, 255, then the pixels) shows
    free or occupied: not 205 (unknown, or between the thresholds)."""
    with open(pgm_path, 'rb') as f:
        magic, _, size, _, pixels = f.read().split(b'\n', 4)
    width, height = (int(v) for v in size.split())
    if magic != b'P5' or len(pixels) != width * height:
        raise ValueError('%s: not the P5 map the runner writes' % pgm_path)
    return int(np.count_nonzero(np.frombuffer(pixels, dtype=np.uint8) != 205))


def measure(case, out, summary):
    """The figures of one run."""
    if summary['sensor_profile'] != LOGS[case['log']]['sensor']:
        raise RuntimeError('the runner picked sensor profile %s, not %s' % (summary['sensor_profile'],
                                                                           LOGS[case['log']]['sensor']))
    fed = summary['scans_used'] + summary['scans_rejected']
    tv = summary['time_v']
    m = dict(fed=fed, cpu=summary['cpu_ms_per_scan'], process_cpu=1e3 * (tv['user_s'] + tv['sys_s']) / max(fed, 1),
             wall=tv['wall_s'], rss=tv['max_rss_mb'], mem=summary['map_memory_mb'],
             global_mem=summary.get('global_map_memory_mb'), known=known_cells(os.path.join(out, 'map.pgm')),
             failures=summary['registration_failures'], submaps=summary['submaps'],
             slowest=summary.get('ms_per_scan_max'), slowest_at=summary.get('slowest_scan'),
             candidates=summary['loop_candidates'], accepted=summary['loops_accepted'], loops=None, sc=None)
    traj = score.load(os.path.join(out, 'trajectory.tum'))
    if case['ref']:
        m['sc'] = score.score(traj, score.load(case['ref']), ref_offset=case['ref_offset'])
    m['loops'] = judge_loops(case, out, traj)
    return m


def aggregate(per_seed, pass1):
    """Lists over the seeds, as the targets read them."""
    s = dict(ate=[], rpe5t=[], rpe5r=[], cpu=[], rss=[], mem=[], ratio=[], wrong_a=[], wrong_c=[], accepted=[],
             bytes_global=[], bytes_all=[], pass1_mem=[])
    for seed, m in per_seed.items():
        if m['sc']:
            s['ate'].append(m['sc']['ate_rmse'])
            s['rpe5t'].append(m['sc']['rpe_5m_trans'])
            s['rpe5r'].append(m['sc']['rpe_5m_rot_deg'])
        s['cpu'].append(m['cpu'])
        s['rss'].append(m['rss'])
        s['mem'].append(m['mem'])
        s['accepted'].append(m['accepted'])
        if m['loops']:
            s['wrong_a'].append(m['loops'][1])
            s['wrong_c'].append(m['loops'][4])
        if m['known']:
            s['bytes_all'].append(m['mem'] * 2 ** 20 / m['known'])
            if m['global_mem'] is not None:
                s['bytes_global'].append(m['global_mem'] * 2 ** 20 / m['known'])
        if seed in pass1:
            s['pass1_mem'].append(pass1[seed]['mem'])
            s['ratio'].append(m['mem'] / pass1[seed]['mem'])
    return s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--binary', required=True)
    ap.add_argument('--data', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--results', required=True)
    ap.add_argument('--seeds', default='', help='seeds of every case (default: intel 1-5, the others 1-3)')
    ap.add_argument('--jobs', type=int, default=1)
    ap.add_argument('--command', default='bash bench/run_scale.sh')
    ap.add_argument('--section', default=SECTION, help='heading of the section written')
    ap.add_argument('--extra-args', default='', help='arguments added to every run, e.g. '
                    '"--param registration/prior_weight=0.1" (default: none)')
    ap.add_argument('--cases', default='', help='case names to run (default: every loop closure case and '
                    'the loop-closure-off twins of the shared logs and the campus)')
    a = ap.parse_args()
    commit = code_version()
    load_start = os.getloadavg()[0]

    derived = os.path.join(a.out, 'derived')
    every = with_twins(cases(a.data, derived))
    wanted = a.cases.split() or [c['name'] for c in every if not c['name'].endswith('_off')] + \
        [n + '_off' for n in OFF_TWINS]
    unknown = sorted(set(wanted) - {c['name'] for c in every})
    if unknown:
        sys.exit('run_scale.py: unknown case(s) %s (known: %s)' % (' '.join(unknown),
                                                                  ' '.join(c['name'] for c in every)))
    todo, skipped = [], []
    for c in every:
        if c['name'] not in wanted:
            continue
        # A derived log needs what it is made from; the others their input, reference and odometry.
        needs = c['make'][1] if 'make' in c else [c['input'], c['ref'], c['odom']]
        missing = [p for p in needs if p and not os.path.exists(p)]
        if missing or not needs:
            skipped.append('%s (missing %s)' % (c['label'], ', '.join(missing) or 'its sources'))
            continue
        if 'make' in c:
            make_derived(c)
        if a.seeds:
            c['seeds'] = [int(s) for s in a.seeds.split()]
        c['args'] = c['args'] + a.extra_args.split()
        todo.append(c)

    # Every run, one at a time unless --jobs; the first pass of a repeated log alone as well.
    runs = []
    for c in todo:
        first = None
        if c.get('pass_of'):
            scans = len(repeat_log.read_log(c['pass_of'])[1])
            first = dict(c, name=c['name'] + '_pass1', args=c['args'] + ['--max-scans', str(scans)])
        for s in c['seeds']:
            runs.append((c, s, c['name']))
            if first:
                runs.append((first, s, first['name']))
    results, failed = {}, []
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = {pool.submit(run_one, a.binary, c, s, a.out, True): (c, s, key) for c, s, key in runs}
        for fut in concurrent.futures.as_completed(futures):
            c, s, key = futures[fut]
            try:
                out, summary = fut.result()
                results[(key, s)] = measure(c, out, summary)
                print('done %s seed %d' % (key, s), flush=True)
            except Exception as e:  # a run that fails (out of memory, ...) is reported, the others kept
                failed.append('%s seed %d: %s' % (key, s, str(e).splitlines()[-1] if str(e) else type(e).__name__))
                print('FAILED %s seed %d: %s' % (key, s, e), flush=True)
    load_end = os.getloadavg()[0]

    stats = {}
    for c in todo:
        per_seed = {s: results[(c['name'], s)] for s in c['seeds'] if (c['name'], s) in results}
        pass1 = {s: results[(c['name'] + '_pass1', s)] for s in c['seeds'] if (c['name'] + '_pass1', s) in results}
        if per_seed:
            stats[c['name']] = aggregate(per_seed, pass1)

    rows, detail, odom_cache = [], [], {}
    for c in todo:
        if c['name'] not in stats:
            continue
        s = stats[c['name']]
        odom = '-'
        if c['ref']:
            key = (c['odom'], c['ref'])
            if key not in odom_cache:
                path = c['odom'] or os.path.join(a.out, c['name'], 'seed%d' % c['seeds'][0], 'odometry.tum')
                odom_cache[key] = score.score(score.load(path), score.load(c['ref']), ref_offset=c['ref_offset'])
            odom = fmt(odom_cache[key]['ate_rmse'])
        memory = fmt(max(s['mem']), 1)
        if s['ratio']:
            memory = 'pass 1 %s -> %d passes %s: %sx (worst %sx)' % (
                fmt(max(s['pass1_mem']), 1), PASSES, memory, fmt(median(s['ratio']), 2), fmt(max(s['ratio']), 2))
        loops = '-'
        if loop_closure_on(c['args']):
            loops = '%s; %s / %s' % (fmt(median(s['accepted']), 0), sum(s['wrong_a']) if s['wrong_a'] else '-',
                                     sum(s['wrong_c']) if s['wrong_c'] else '-')
        verdicts = []
        for text, check in c['targets']:
            ok = check(s, stats)
            verdicts.append('%s: %s' % (text, 'not judged' if ok is None else 'met' if ok else 'NOT met'))
        rows.append('| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |' % (
            c['label'], ' '.join(map(str, sorted(set(c['seeds'])))), med_worst(s['ate']),
            '%s / %s' % (fmt(median(s['rpe5t'])), fmt(median(s['rpe5r']), 2)) if s['rpe5t'] else '-',
            fmt(median(s['cpu']), 2), fmt(max(s['rss']), 0), memory,
            '%s (%s)' % (fmt(median(s['bytes_global']), 0), fmt(median(s['bytes_all']), 0)) if s['bytes_all'] else '-',
            loops, odom, '; '.join(verdicts) or '-'))
        for key in (c['name'], c['name'] + '_pass1'):
            for seed in c['seeds']:
                m = results.get((key, seed))
                if not m:
                    continue
                lo = m['loops']
                detail.append('| %s | %d | %d | %d | %.2f | %.2f | %s | %.1f | %.0f | %.1f | %s | %d | %d | %d | %d | %s | %s |'
                              % (key, seed, m['fed'], m['failures'], m['cpu'], m['process_cpu'],
                                 '%.0f (%d)' % (m['slowest'], m['slowest_at']) if m['slowest'] is not None else '-',
                                 m['wall'], m['rss'],
                                 m['mem'], fmt(m['global_mem'], 1), m['known'], m['submaps'], m['candidates'],
                                 m['accepted'], '%d / %d' % (lo[1], lo[4]) if lo else '-',
                                 fmt(m['sc']['ate_rmse']) if m['sc'] else '-'))

    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    seeds = ('seeds %s for every case' % a.seeds) if a.seeds else 'seeds 1-5 on intel, 1-3 on the others'
    lines = [
        a.section, '',
        'Machine: %s. Date: %s. Code: %s. Load average (1 min) at the start / end: %.1f / %.1f: the machine is '
        'shared, so the CPU times were taken while other work ran.' % (machine(), now, commit, load_start, load_end),
        'Command: `%s` (%s; %s; each run `fuzzy_slam_offline --input LOG --output DIR --seed N '
        '[the log\'s settings below] --param loop_closure/enabled=true` (its twin: `=false`) under `/usr/bin/time -v`).'
        % (a.command, seeds, 'one run at a time' if a.jobs == 1 else '%d runs at a time' % a.jobs),
        '',
        'ATE RMSE and RPE 5 m (m / deg): `bench/score.py`, the median (worst) of the seeds, RPE the median. '
        'CPU: summary.json\'s cpu_ms_per_scan, the process CPU time from the first scan to after '
        '`Mapper::finish()` (the last submap\'s loops, the final optimization and map rebuild) per scan given to '
        'the mapper, median of the seeds; it leaves out writing the output files (the per-run table shows the '
        'whole process too, from `/usr/bin/time -v`). Peak RSS: `/usr/bin/time -v` Maximum resident set size, '
        'the worst seed. Map memory: summary.json map_memory_mb (the global map and every submap\'s grid, '
        '`FuzzyGrid::memoryBytes`), the worst seed; on the repeated log also the first pass alone (the same '
        'log with `--max-scans`), and their ratio, median (worst). Bytes per known cell: global_map_memory_mb '
        '(all of map_memory_mb) over the cells map.pgm shows free or occupied (not 205), median of the seeds. '
        'Loops: accepted edges (median of the seeds); wrong ones summed over the seeds, by anchors / by content '
        '(`bench/check_loops.py`, more than 0.3 m or 5 deg off, as in the accuracy section). Odometry: the log\'s '
        'own odometry scored the same way. Targets: issue 20\'s.',
        '',
        '| case | seeds | ATE m | RPE 5 m | CPU ms/scan | peak RSS MB | map memory MB | bytes per known cell: '
        'global (all) | loops: accepted; wrong by anchors / content | odometry ATE m | targets (issue 20) |',
        '|---|---|---|---|---|---|---|---|---|---|---|'] + rows
    if skipped:
        lines += ['', 'Skipped: ' + '; '.join(skipped) + '.']
    if failed:
        lines += ['', 'Failed: ' + '; '.join(failed) + '.']
    used = sorted({c['log'] for c in todo})
    lines += ['', 'The logs\' settings (`LOGS` in bench/run_scale.py: what each log\'s header, PARAM lines and '
              'ranges say):', '', '| log | sensor profile, arguments | why |', '|---|---|---|']
    for log in used:
        st = LOGS[log]
        lines.append('| %s | %s (picked) %s | %s |' % (log, st['sensor'], ' '.join('`%s`' % x for x in st['args']),
                                                    st['why']))
    lines += ['', 'Harder cases, made from the data under bench/out (never committed): every second scan dropped '
              '(`--keep-every 2`); the odometry error doubled (`bench/double_odometry_error.py`); %d laps of the '
              'simulated corridor loop with twice the simulator\'s odometry error (`bench/sim_long_loop.py`); '
              'a 1.6 km figure-of-eight drive on a simulated outdoor campus seen by a SICK LMS (`bench/sim_campus.py`); '
              '1.9 km round a simulated corridor like infinite-corridor\'s, with exact truth (`bench/sim_corridors.py`); '
              'intel played %d times in a row (`bench/repeat_log.py`: the same scans, the odometry carried on '
              'across the joins). The accepted edges on the map: loops.png in each run\'s directory, e.g. '
              'bench/out/scale/infinite_corridor/seed1/loops.png.' % (LAPS, PASSES),
              '', 'Per run (CPU: summary.json / the whole process by `/usr/bin/time -v`; a repeated log\'s first '
              'pass alone is NAME_pass1):', '',
              '| run | seed | scans | registration failures | CPU ms/scan | process CPU ms/scan | slowest scan ms (its '
              'index) | wall s | peak RSS MB '
              '| map memory MB | global map MB | known cells | submaps | loop candidates | accepted | wrong by '
              'anchors / content | ATE m |',
              '|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|'] + detail + ['']
    section = '\n'.join(lines) + '\n'
    replace_section(a.results, a.section, section)
    print(section)
    if failed:
        sys.exit(1)


if __name__ == '__main__':
    main()
