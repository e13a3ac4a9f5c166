#!/usr/bin/python3
"""How long scans wait in the nodelet while the map is drawn and published (issue: map
output and the mapper lock). A CARMEN log is converted to a rosbag (log_to_rosbag) and
played with /clock through the nodelet (manager + load, as the rostests do) with loop closure
on, at each rate asked (`--compress`: a bag whose stamps are compressed RATE times, played at -r 1,
a sensor RATE times as fast; without it the bag at -r RATE, where tf's 10 s buffer is 10 s / RATE
of wall time); at the end `dynamic_map` is called once. Per run it records:

- scans in the bag, scans the nodelet received, scans lost before its callback (diagnostics
  "scan input": header.seq gaps, the subscription queue overflowing), skipped for want of tf and
  placed;
- a scan's longest wait for the mapper lock, its longest mapping and callback, and an output's
  longest hold of the lock, with what that hold did (diagnostics "mapping");
- the wall time from a scan reaching this script to its pose coming back (/pose): median,
  99th percentile and largest (that includes the scan's own mapping);
- the `map` messages received and the `dynamic_map` call's wall time;
- with `--save-state-at F`: `~save_state` called once while the bag plays, F of the way through
  it (the scans waiting meanwhile show in the longest wait and latency), its wall time and the
  state file's size.

Run from a built workspace (scripts/build.sh); it starts its own roscore on --port:

    FUZZY_SLAM_DATASETS=/path/to/datasets python3 bench/run_nodelet_latency.py \
        --cases infinite-corridor --rates 10,40,75 --compress --label "after, a faster sensor"

and writes the table as the section "## Nodelet latency: LABEL" of bench/RESULTS.md."""
import argparse
import os
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_common  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(HERE), 'scripts'))
import process_groups  # noqa: E402

CASES = {'infinite-corridor': 'infinite-corridor.raw.log.gz', 'intel': 'intel.raw.log.gz'}


def workspace():
    ws = os.environ.get('FUZZY_SLAM_WS')
    if ws:
        return ws
    out = subprocess.run(['bash', '-c', 'source "%s/scripts/workspace.sh" && echo "$FUZZY_SLAM_WS"'
                          % REPO], capture_output=True, text=True).stdout.strip()
    return out


def ros_env(ws, port):
    """The environment of the workspace's devel space, Debian's python first, our master."""
    out = subprocess.run(['bash', '-c', 'source "%s/devel/setup.bash" && env -0' % ws],
                         capture_output=True).stdout
    env = dict(kv.split('=', 1) for kv in out.decode().split('\0') if '=' in kv)
    env['PATH'] = '/usr/bin:' + env.get('PATH', '')
    env['ROS_MASTER_URI'] = 'http://localhost:%d' % port
    return env


class Recorder:
    """Wall times of /scan and /pose by stamp, the last fuzzy_slam diagnostics, maps received."""

    def __init__(self):
        import rospy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from sensor_msgs.msg import LaserScan
        self.lock = threading.Lock()
        self.reset()
        rospy.Subscriber('/scan', LaserScan, self._scan, queue_size=5000)
        rospy.Subscriber('/pose', PoseWithCovarianceStamped, self._pose, queue_size=5000)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self._diag, queue_size=100)
        # Counted, not decoded: decoding a large map in Python takes a core for seconds, which
        # rosbag play then lacks (it catches up in bursts that overflow the nodelet's queue).
        rospy.Subscriber('/map', rospy.AnyMsg, self._map, queue_size=5)

    def reset(self):
        with getattr(self, 'lock', threading.Lock()):
            self.scans, self.poses, self.status, self.maps = {}, {}, {}, 0
            self.last_pose_wall = 0.0

    def _scan(self, m):
        with self.lock:
            self.scans[m.header.stamp.to_nsec()] = time.time()

    def _pose(self, m):
        with self.lock:
            self.poses[m.header.stamp.to_nsec()] = time.time()
            self.last_pose_wall = time.time()

    def _diag(self, m):
        with self.lock:
            for s in m.status:
                if s.name.startswith('fuzzy_slam'):
                    self.status[s.name.split(': ', 1)[-1]] = {v.key: v.value for v in s.values}

    def _map(self, m):
        with self.lock:
            self.maps += 1


def faster_bag(src, dst, factor):
    """`src` with every stamp (message times, scan and tf headers, the scans' timing) compressed
    `factor` times towards its start: the same drive by a sensor `factor` times as fast, whose
    scans played at -r 1 keep tf's buffer (10 s) as long in scans as on a robot."""
    import rosbag
    import rospy
    with rosbag.Bag(src) as b, rosbag.Bag(dst, 'w') as out:
        t0 = b.get_start_time()

        def scale(t):
            return rospy.Time.from_sec(t0 + (t.to_sec() - t0) / factor)

        for topic, msg, t in b.read_messages():
            if topic == '/scan':
                msg.header.stamp = scale(msg.header.stamp)
                msg.scan_time /= factor
                msg.time_increment /= factor
            elif topic == '/tf':
                for tr in msg.transforms:
                    tr.header.stamp = scale(tr.header.stamp)
            out.write(topic, msg, scale(t))


def wait_service(env, name, timeout):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if subprocess.run(['rosservice', 'list'], env=env, capture_output=True,
                          text=True).stdout.count(name):
            return
        time.sleep(0.5)
    raise RuntimeError('no service %s after %d s' % (name, timeout))


def save_state_later(delay, path, result):
    """Calls ~save_state `delay` s of wall time from now; its wall time goes into `result`."""
    import rospy
    from fuzzy_slam.srv import SaveState
    time.sleep(delay)
    rospy.wait_for_service('/fuzzy_slam/save_state', timeout=30)
    t0 = time.time()
    answer = rospy.ServiceProxy('/fuzzy_slam/save_state', SaveState)(path)
    result['save_state_s'] = time.time() - t0
    result['state_mb'] = os.path.getsize(path) / 1e6 if answer.success else float('nan')


def run_one(env, rec, bag, scans_in_bag, rate, queue, out_dir, case, play_rate, bag_s,
            save_at):
    import rospy
    from nav_msgs.srv import GetMap
    subprocess.run(['rosparam', 'delete', '/fuzzy_slam'], env=env, capture_output=True)
    params = {'loop_closure/enabled': 'true', 'sensor/profile': 'sick_lms', 'tf_timeout': '1.0'}
    if queue:
        params['scan_queue_size'] = str(queue)
    for k, v in params.items():
        subprocess.run(['rosparam', 'set', '/fuzzy_slam/' + k, v], env=env, check=True)
    log = open(os.path.join(out_dir, '%s_r%g.log' % (case, rate)), 'w')
    procs = [subprocess.Popen(['rosrun', 'nodelet', 'nodelet', 'manager', '__name:=manager'],
                              env=env, stdout=log, stderr=subprocess.STDOUT,
                              start_new_session=True)]
    procs.append(subprocess.Popen(['rosrun', 'nodelet', 'nodelet', 'load',
                                   'fuzzy_slam/FuzzySlamNodelet', 'manager', '__name:=fuzzy_slam'],
                                  env=env, stdout=log, stderr=subprocess.STDOUT,
                                  start_new_session=True))
    try:
        wait_service(env, '/fuzzy_slam/pause', 60)
        rec.reset()
        saved = {}
        saver = None
        if save_at:
            path = os.path.join(out_dir, '%s_r%g.fzs' % (case, rate))
            saver = threading.Thread(target=save_state_later,
                                     args=(2.0 + save_at * bag_s / play_rate, path, saved))
            saver.start()
        subprocess.run(['rosbag', 'play', '--clock', '-q', '-d', '2', '-r', str(play_rate), bag],
                       env=env, check=True, stdout=subprocess.DEVNULL)
        if saver:
            saver.join()
        # Mapping catches up, then diagnostics (1 Hz) carry the counts.
        while time.time() - max(rec.last_pose_wall, 0) < 3.0:
            time.sleep(0.5)
        time.sleep(1.5)
        with rec.lock:
            played = dict(rec.status.get('mapping', {}))
        rospy.wait_for_service('/dynamic_map', timeout=30)
        t0 = time.time()
        rospy.ServiceProxy('/dynamic_map', GetMap)()
        dynamic_map_s = time.time() - t0
        time.sleep(2.5)
    finally:
        process_groups.stop_groups(procs, timeout=20)
        log.close()
    with rec.lock:
        lat = sorted(rec.poses[k] - rec.scans[k] for k in rec.poses if k in rec.scans)
        inp = rec.status.get('scan input', {})
        mapping = rec.status.get('mapping', {})
        maps = rec.maps
    pct = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))] * 1e3 if lat else float('nan')
    return {
        'rate': rate, 'bag': scans_in_bag, 'received': inp.get('scans received', '?'),
        'lost': inp.get('scans lost (header.seq gaps)', 'n/a'),
        'tf_skipped': inp.get('scans skipped (tf)', '?'),
        'placed': mapping.get('scans placed', '?'),
        'proc_max': played.get('processing time max (ms)', 'n/a'),
        'callback_max': played.get('longest scan callback (ms)', 'n/a'),
        'wait': mapping.get('longest wait of a scan for the mapper (ms)', 'n/a'),
        'hold': played.get('longest hold of the mapper by an output', 'n/a'),
        'hold_service': mapping.get('longest hold of the mapper by an output', 'n/a'),
        'lat50': pct(0.5), 'lat99': pct(0.99), 'latmax': lat[-1] * 1e3 if lat else float('nan'),
        'maps': maps, 'dynamic_map_s': dynamic_map_s,
        'save_state_s': saved.get('save_state_s', float('nan')) if save_at else None,
        'state_mb': saved.get('state_mb', float('nan')),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cases', default='infinite-corridor', help='comma-separated: ' +
                    ', '.join(CASES))
    ap.add_argument('--rates', default='10,40', help='rosbag play rates (comma-separated)')
    ap.add_argument('--compress', action='store_true',
                    help='play at -r 1 a bag with its stamps compressed RATE times (faster_bag): '
                    'a faster sensor, tf\'s buffer as long in scans as on a robot; without it '
                    'the bag is played at -r RATE, where a scan queued 10 s / RATE of wall time '
                    'finds its odometry gone from tf\'s buffer')
    ap.add_argument('--queue', type=int, default=0, help='scan_queue_size (0: the default)')
    ap.add_argument('--save-state-at', type=float, default=0.0,
                    help='call ~save_state once, this fraction of the way through the bag (0: not)')
    ap.add_argument('--label', default='', help='the section heading\'s label (e.g. before)')
    ap.add_argument('--code', default='', help='what the code line says (default: the commit '
                    'of this checkout; set it when FUZZY_SLAM_WS is another build)')
    ap.add_argument('--port', type=int, default=11531, help='port of the roscore it starts')
    ap.add_argument('--data', default=os.environ.get('FUZZY_SLAM_DATASETS') or
                    os.path.join(REPO, '..', 'shared', 'datasets'))
    ap.add_argument('--out', default=os.path.join(REPO, 'bench', 'out', 'nodelet_latency'))
    ap.add_argument('--results', default=os.path.join(REPO, 'bench', 'RESULTS.md'))
    args = ap.parse_args()
    ws = workspace()
    env = ros_env(ws, args.port)
    os.makedirs(args.out, exist_ok=True)
    env['ROS_HOME'] = os.path.join(args.out, 'ros_home')
    os.environ.update(env)
    for p in reversed(env.get('PYTHONPATH', '').split(':')):  # the package's services (SaveState)
        if p and p not in sys.path:
            sys.path.insert(0, p)
    core = subprocess.Popen(['roscore', '-p', str(args.port)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.STDOUT, start_new_session=True)
    rows = []
    try:
        time.sleep(3)
        subprocess.run(['rosparam', 'set', '/use_sim_time', 'true'], env=env, check=True)
        import rosbag
        import rospy
        rospy.init_node('nodelet_latency_bench', disable_signals=True)
        rec = Recorder()
        for case in args.cases.split(','):
            bag = os.path.join(args.out, case + '.bag')
            if not os.path.exists(bag):
                subprocess.run([os.path.join(ws, 'devel', 'lib', 'fuzzy_slam', 'log_to_rosbag'),
                                os.path.join(args.data, CASES[case]), bag], env=env, check=True,
                               stdout=subprocess.DEVNULL)
            with rosbag.Bag(bag) as b:
                n = b.get_message_count('/scan')
                bag_s = max(1e-9, b.get_end_time() - b.get_start_time())
                hz = n / bag_s
            for rate in [float(r) for r in args.rates.split(',')]:
                played, play_rate = bag, rate
                if args.compress:
                    played, play_rate = os.path.join(args.out, '%s_x%g.bag' % (case, rate)), 1.0
                    if not os.path.exists(played):
                        faster_bag(bag, played, rate)
                r = run_one(env, rec, played, n, rate, args.queue, args.out, case, play_rate,
                            bag_s / (rate if args.compress else 1.0), args.save_state_at)
                r['case'], r['scan_hz'] = case, hz * rate
                print(r, flush=True)
                rows.append(r)
    finally:
        process_groups.stop_groups([core], timeout=30)
    f = bench_common.fmt
    lines = ['| case | rate (scans/s) | scans in bag / received / lost (seq gaps) / skipped (tf) / '
             'placed | longest scan wait for the lock (ms) | longest mapping of one scan / scan '
             'callback (ms) | longest output hold of the lock while playing | scan -> pose ms: '
             'median / p99 / max | maps | dynamic_map at the end: call (s), longest hold then |',
             '|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        counts = ' / '.join(str(r[k]) for k in ('bag', 'received', 'lost', 'tf_skipped', 'placed'))
        cells = [r['case'], '%s (-r %g)' % (f(r['scan_hz']), r['rate']), counts, r['wait'],
                 '%s / %s' % (r['proc_max'], r['callback_max']), r['hold'],
                 '%s / %s / %s' % (f(r['lat50']), f(r['lat99']), f(r['latmax'])), str(r['maps']),
                 '%s; %s' % (f(r['dynamic_map_s']), r['hold_service'])]
        if args.save_state_at:
            cells.append('%s; %s' % (f(r['save_state_s']), f(r['state_mb'])))
        lines.append('| %s |' % ' | '.join(str(c) for c in cells))
    if args.save_state_at:
        lines[0] += ' ~save_state at %g of the bag: call (s); file (MB) |' % args.save_state_at
        lines[1] += '---|'
    heading = '## Nodelet latency: %s' % (args.label or 'run')
    if args.compress:
        lines = [l.replace(' (-r ', ' (stamps / ') for l in lines]
    ws = 'FUZZY_SLAM_WS=%s ' % os.environ['FUZZY_SLAM_WS'] if 'FUZZY_SLAM_WS' in os.environ else ''
    cmd = ws + 'python3 bench/run_nodelet_latency.py --cases %s --rates %s%s%s%s --label "%s"' % (
        args.cases, args.rates, ' --queue %d' % args.queue if args.queue else '',
        ' --compress' if args.compress else '',
        ' --save-state-at %g' % args.save_state_at if args.save_state_at else '', args.label)
    section = '\n'.join([heading, '', '- Machine: %s; date %s; commit %s' % (
        bench_common.machine(), time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()),
        args.code or bench_common.code_version()), '- Command: `%s`' % cmd, ''] + lines) + '\n'
    bench_common.replace_section(args.results, heading, section)
    print(section)


if __name__ == '__main__':
    main()
