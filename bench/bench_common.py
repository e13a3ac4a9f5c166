#!/usr/bin/python3
"""What the benchmark runners (run_accuracy.py, run_scale.py) share: running
fuzzy_slam_offline on a case, judging its loop edges against the reference,
number formatting, the machine and code lines of a section, and replacing one
section of bench/RESULTS.md while keeping the others."""
import json
import os
import platform
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_loops  # noqa: E402
import score  # noqa: E402

MRPT_DATASETS = '/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map'
LOOP_ON = ['--param', 'loop_closure/enabled=true']
# The scan-to-map mapper alone: loop closure is on by default, so a run meant
# without it says so.
LOOP_OFF = ['--param', 'loop_closure/enabled=false']
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def loop_closure_on(args):
    """Whether a run given these arguments closes loops (the default, unless switched off)."""
    return LOOP_OFF[1] not in ' '.join(args)


def pin_loop_closure(cases):
    """Each case's runs without LOOP_ON switched off explicitly (LOOP_OFF), whatever the default is."""
    for c in cases:
        if LOOP_ON[1] not in ' '.join(c['args']) and LOOP_OFF[1] not in ' '.join(c['args']):
            c['args'] = c['args'] + LOOP_OFF
    return cases


def parse_time_v(path):
    """user + sys CPU seconds, wall seconds and peak RSS (MB) from /usr/bin/time -v's report."""
    out = {}
    with open(path) as f:
        for line in f:
            key, _, value = line.strip().rpartition(': ')
            if key == 'User time (seconds)':
                out['user_s'] = float(value)
            elif key == 'System time (seconds)':
                out['sys_s'] = float(value)
            elif key == 'Maximum resident set size (kbytes)':
                out['max_rss_mb'] = float(value) / 1024.0
            elif key.startswith('Elapsed (wall clock) time'):
                secs = 0.0
                for part in value.split(':'):
                    secs = 60.0 * secs + float(part)
                out['wall_s'] = secs
    return out


def run_one(binary, case, seed, out_root, timed=False):
    """Runs the case with one seed into out_root/NAME/seedN; returns (out dir, summary.json).
    timed: under /usr/bin/time -v, its figures in summary['time_v'] (parse_time_v)."""
    out = os.path.join(out_root, case['name'], 'seed%d' % seed)
    cmd = [binary, '--input', case['input'], '--output', out, '--seed', str(seed), '--quiet'] + case['args']
    if timed:
        os.makedirs(out, exist_ok=True)
        cmd = ['/usr/bin/time', '-v', '-o', os.path.join(out, 'time_v.txt')] + cmd
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError('%s failed (%d): %s' % (' '.join(cmd), p.returncode, p.stderr.strip()))
    with open(os.path.join(out, 'summary.json')) as f:
        summary = json.load(f)
    if timed:
        summary['time_v'] = parse_time_v(os.path.join(out, 'time_v.txt'))
    return out, summary


def judge_loops(case, out, traj):
    """The run's accepted loop edges against the case's reference, by anchors and by content
    (check_loops.py): (accepted, wrong, median m, max m, wrong by content, median m, max m),
    or None without a reference or loops.csv. case: ref, and the laser on the robot base
    (laser_on_base) or the reference's offset (ref_offset: simul's truth is the base)."""
    loops_csv = os.path.join(out, 'loops.csv')
    if not case['ref'] or not loop_closure_on(case['args']) or not os.path.exists(loops_csv):
        return None
    # The anchors are base poses. The reference is the laser (laser_on_base from it to the
    # base) or the base itself (ref_offset).
    ref = score.load(case['ref'])
    off = np.asarray(case.get('laser_on_base') or [0.0, 0.0, 0.0])
    base = np.column_stack([ref[:, 0], score.compose(ref[:, 1:4], score.between(off, np.zeros(3)))])
    acc, wrong, med, mx = check_loops.check(loops_csv, base, verbose=False)
    # The same edges judged by the submaps' content: our base poses are the laser's minus its
    # mount (simul: ref_offset).
    mount = np.asarray(case.get('laser_on_base') or case.get('ref_offset') or [0.0, 0.0, 0.0])
    ours = np.column_stack([traj[:, 0], score.compose(traj[:, 1:4], score.between(mount, np.zeros(3)))])
    frames = check_loops.content_frames(os.path.join(out, 'submaps.csv'), ours, base)
    _, wrong_c, med_c, mx_c = check_loops.check(loops_csv, base, verbose=False, frames=frames)
    return acc, wrong, med, mx, wrong_c, med_c, mx_c


def fmt(v, digits=3):
    return '-' if v is None else ('%.*f' % (digits, v))


def med_worst(values, digits=3):
    if not values:
        return '-'
    return '%s (%s)' % (fmt(float(np.median(values)), digits), fmt(float(np.max(values)), digits))


def median(values):
    return float(np.median(values)) if values else None


def machine():
    model = platform.processor() or 'unknown CPU'
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    model = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return '%s, %d cores (`nproc`)' % (model, os.cpu_count())


def code_version():
    """The commit built, and whether the code differed from it."""
    def git(*args):
        try:
            return subprocess.run(['git', '-C', REPO] + list(args), capture_output=True, text=True).stdout.strip()
        except OSError:
            return ''

    commit = git('rev-parse', '--short', 'HEAD') or '?'
    if git('status', '--porcelain', '--', 'src', 'include', 'CMakeLists.txt'):
        commit += ' with uncommitted changes in src/ or include/'
    return commit


def replace_section(results, heading, section):
    """Puts `section` (starting with its `heading` line) into the results file in place of the
    section of that heading, or at the end; the other sections stay."""
    text = ''
    if os.path.exists(results):
        with open(results) as f:
            text = f.read()
    if not text:
        text = '# Benchmark results\n\n'
    start = text.find(heading + '\n')
    if start >= 0:
        end = text.find('\n## ', start + len(heading))
        text = text[:start] + section + (text[end + 1:] if end >= 0 else '')
    else:
        text = text.rstrip('\n') + '\n\n' + section
    with open(results, 'w') as f:
        f.write(text)
