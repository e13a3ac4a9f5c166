"""Stopping the process groups a script started (roscore, nodelet managers, rosbag, rviz,
the demo): SIGINT to each group first, newest first, as Ctrl-C would, so ROS nodes shut down
cleanly; SIGKILL to a group still running after `timeout` seconds."""

import os
import signal
import subprocess


def _signal(p, sig):
    try:
        os.killpg(p.pid, sig)
    except ProcessLookupError:
        pass  # the group is gone already


def stop_groups(procs, timeout):
    """Stops the groups of `procs` (each started with start_new_session=True)."""
    for p in reversed(procs):
        if p.poll() is None:
            _signal(p, signal.SIGINT)
    for p in reversed(procs):
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            _signal(p, signal.SIGKILL)
            p.wait()
