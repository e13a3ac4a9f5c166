#!/usr/bin/python3
"""rviz check: runs the demo (scripts/demo.sh) headless, opens rviz with the package's
config on an Xvfb display while the robot drives, takes screenshots (xwd + ImageMagick)
and checks that rviz draws the map: a real part of the window must have the colour that
rviz's Map display gives free cells (white blended over the background with the display's
alpha, both read from the .rviz config) and some must have the walls' colour, counted
inside the 3-D view only (an empty, black or panel-only window fails).
The last screenshot that passes is kept as test/artifacts/rviz_demo.png.

  scripts/rviz_screenshot.py [--config rviz/fuzzy_slam.rviz] [--out FILE] [--speedup 2]
Exit code 0 when a screenshot passed and the demo succeeded; 1 otherwise (the last
screenshot is still saved, and all of them are in .build/rviz_check/).
Environment is passed to demo.sh (SKIP_INSTALL=1 SKIP_BUILD=1 FUZZY_SLAM_WS=...).
"""

import argparse
import os
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import yaml

import process_groups  # scripts/, beside this file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Debian's tools (ROS, Xvfb, xwd, ImageMagick) before anything shadowing them.
os.environ["PATH"] = "/usr/bin:" + os.environ.get("PATH", "")


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def free_display():
    for n in range(90, 200):
        if not os.path.exists("/tmp/.X%d-lock" % n) and not os.path.exists("/tmp/.X11-unix/X%d" % n):
            return n
    raise RuntimeError("no free X display number")


def map_colours(config_path):
    """(free-cell, occupied-cell, background) colours rviz draws with this config."""
    with open(config_path) as f:
        cfg = yaml.safe_load(f)
    vm = cfg.get("Visualization Manager", {})
    bg = np.array([float(v) for v in str(vm.get("Global Options", {}).get(
        "Background Color", "48; 48; 48")).split(";")])
    maps = [d for d in vm.get("Displays", []) if d.get("Class") == "rviz/Map" and
            d.get("Enabled", True) and d.get("Color Scheme", "map") == "map"]
    if not maps:
        raise RuntimeError("%s has no enabled rviz/Map display with the 'map' colour scheme"
                           % config_path)
    alpha = float(maps[0].get("Alpha", 0.7))
    # The 'map' scheme draws free cells white and occupied ones black, blended with alpha.
    return alpha * 255 + (1 - alpha) * bg, (1 - alpha) * bg, bg


def screenshot(display, png_path):
    """Whole screen of `display` as an RGB array; also written to png_path."""
    env = dict(os.environ, DISPLAY=display)
    xwd = subprocess.run(["xwd", "-root", "-silent"], env=env, capture_output=True, check=True)
    subprocess.run(["convert", "xwd:-", png_path], input=xwd.stdout, check=True)
    size = subprocess.run(["identify", "-format", "%w %h", png_path], capture_output=True,
                          check=True, text=True).stdout.split()
    w, h = int(size[0]), int(size[1])
    rgb = subprocess.run(["convert", png_path, "-depth", "8", "rgb:-"], capture_output=True,
                         check=True).stdout
    return np.frombuffer(rgb, dtype=np.uint8)[: w * h * 3].reshape(h, w, 3)


def judge(img, colours, min_free_fraction, min_occupied_fraction=0.001):
    """(passed, description) for one screenshot. Only the 3-D view counts: the bounding
    box of the pixels in rviz's background colour (panels never have it). A drawn map
    puts free-cell and wall colours there; an empty view has neither."""
    free_c, occ_c, bg_c = colours
    px = img.astype(float)
    bg = np.all(np.abs(px - bg_c) <= 4, axis=2)
    rows, cols = np.nonzero(bg.sum(axis=1) > 20)[0], np.nonzero(bg.sum(axis=0) > 20)[0]
    if len(rows) == 0 or len(cols) == 0:
        return False, "no 3-D view (no background-coloured area) on the screen"
    view = px[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    free = np.all(np.abs(view - free_c) <= 12, axis=2).mean()
    occupied = np.all(np.abs(view - occ_c) <= 10, axis=2).mean()
    ok = free >= min_free_fraction and occupied >= min_occupied_fraction
    return ok, ("3-D view %dx%d px: free cells %.1f %%, walls %.2f %%"
                % (view.shape[1], view.shape[0], 100 * free, 100 * occupied))


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=os.path.join(ROOT, "rviz", "fuzzy_slam.rviz"))
    ap.add_argument("--out", default=os.path.join(ROOT, "test", "artifacts", "rviz_demo.png"))
    ap.add_argument("--speedup", default="2")
    ap.add_argument("--period", type=float, default=4.0, help="s between screenshots")
    ap.add_argument("--min-free-fraction", type=float, default=0.03,
                    help="share of the 3-D view that must show free map cells")
    ap.add_argument("--screen", default="1280x1024x24")
    args = ap.parse_args()
    if not os.path.exists(args.config):
        sys.exit("rviz_screenshot: %s not found" % args.config)
    colours = map_colours(args.config)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    work = os.path.join(ROOT, ".build", "rviz_check")  # logs and all screenshots
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    display = ":%d" % free_display()
    master_port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % master_port, ROS_IP="127.0.0.1")
    procs = []

    def start(cmd, log, extra_env=None):
        p = subprocess.Popen(cmd, stdout=open(os.path.join(work, log), "w"),
                             stderr=subprocess.STDOUT, env=dict(env, **(extra_env or {})),
                             start_new_session=True)
        procs.append(p)
        return p

    passed, last, demo = None, None, None
    try:
        start(["Xvfb", display, "-screen", "0", args.screen, "-nolisten", "tcp"], "xvfb.log")
        demo = start(["bash", os.path.join(ROOT, "scripts", "demo.sh")], "demo.log",
                     {"RVIZ": "false", "SPEEDUP": args.speedup,
                      "DEMO_MASTER_PORT": str(master_port),
                      "DEMO_OUT": os.path.join(work, "demo")})
        # rviz needs the demo's master; the demo script may first install and build.
        while demo.poll() is None and subprocess.run(
                ["rosparam", "get", "/run_id"], env=env, capture_output=True).returncode != 0:
            time.sleep(0.5)
        start(["rviz", "-d", args.config], "rviz.log", {"DISPLAY": display})
        shot = 0
        while demo.poll() is None:
            time.sleep(args.period)
            shot += 1
            png = os.path.join(work, "shot_%03d.png" % shot)
            try:
                img = screenshot(display, png)
            except subprocess.CalledProcessError as e:
                print("rviz_screenshot: screenshot failed: %s" % e, flush=True)
                continue
            ok, what = judge(img, colours, args.min_free_fraction)
            print("rviz_screenshot: shot %d: %s -> %s" % (shot, what, "map" if ok else "no map"),
                  flush=True)
            last = png
            if ok:
                passed = png
        print("rviz_screenshot: demo exited with %d (log: %s)" % (demo.returncode,
                                                                  os.path.join(work, "demo.log")))
    finally:
        process_groups.stop_groups(procs, timeout=10)
    keep = passed or last
    if keep:
        shutil.copy(keep, args.out)
        print("rviz_screenshot: saved %s (%s)" % (args.out, "passed" if passed else "FAILED"))
    else:
        print("rviz_screenshot: no screenshot taken (logs in %s)" % work)
    demo_rc = demo.returncode if demo else None
    if demo_rc != 0:
        print("rviz_screenshot: the demo itself failed (%s)" % demo_rc)
    return 0 if passed and demo_rc == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
