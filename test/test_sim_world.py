#!/usr/bin/python3
"""Unit tests of the virtual URG-04LX and the simulated world (scripts/fuzzy_slam_sim).
Run: /usr/bin/python3 test/test_sim_world.py, or as the rostest test/sim_world.test."""

import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))

from fuzzy_slam_sim import scip  # noqa: E402
from fuzzy_slam_sim.laser_model import UrgNoiseParams, beam_angles, render_sweep  # noqa: E402
from fuzzy_slam_sim.odometry import OdometryNoiseParams, WheelOdometry  # noqa: E402
from fuzzy_slam_sim.simulation import SimParams, Simulation  # noqa: E402
from fuzzy_slam_sim.transport import LineSplitter  # noqa: E402
from fuzzy_slam_sim.urg_log import UrgLogError, read_urg_log  # noqa: E402
from fuzzy_slam_sim.urg_device import Sweep, UrgSpec, Urg04lxDevice  # noqa: E402
from fuzzy_slam_sim.world import BAY_BOX, WORLDS, corridor_loop_world  # noqa: E402


class ScipEncodingTest(unittest.TestCase):
    def test_checksums_of_the_status_lines_in_the_spec(self):
        self.assertEqual(scip.status_line("00"), b"00P\n")
        self.assertEqual(scip.status_line("99"), b"99b\n")

    def test_three_and_two_character_round_trip(self):
        for v in (0, 20, 1000, 4095, 5600, scip.MAX_3CHAR):
            self.assertEqual(scip.decode(scip.encode(v, 3)), v)
        self.assertEqual(scip.encode(1234, 3), b"0CB")  # 1234 = 0*4096 + 19*64 + 18
        self.assertEqual(scip.encode_ranges([5000], 2), scip.encode(4095, 2))  # clamped
        with self.assertRaises(ValueError):
            scip.encode(1 << 12, 2)

    def test_data_lines_are_64_characters_with_sums(self):
        payload = scip.encode_ranges(range(100, 782), 3)  # 682 ranges = 2046 characters
        lines = scip.data_lines(payload).split(b"\n")[:-1]
        self.assertEqual(len(lines), 32)
        self.assertTrue(all(len(l) == 65 for l in lines[:-1]))
        self.assertEqual(len(lines[-1]), 2046 - 31 * 64 + 1)
        self.assertEqual(b"".join(l[:-1] for l in lines), payload)
        for l in lines:
            self.assertEqual(scip.checksum(l[:-1]), l[-1:])


class LineAndLogInputTest(unittest.TestCase):
    def test_commands_end_with_lf_cr_or_crlf_and_noise_is_dropped(self):
        dropped = []
        split = LineSplitter(dropped.append)
        self.assertEqual(split.feed(b"QT\nBM\r\nVV\rP"), [b"QT", b"BM", b"VV"])
        self.assertEqual(split.feed(b"P\n"), [b"PP"])
        self.assertEqual(split.feed(b"x" * 300), [])
        self.assertEqual(dropped, [300])
        self.assertEqual(split.feed(b"QT\n"), [b"QT"])

    def test_corrupt_log_line_names_file_and_line(self):
        import tempfile

        good = " ".join(["1"] * 24 + ["500"] * 682 + ["0"])
        with tempfile.NamedTemporaryFile("w", suffix=".dat", delete=False) as f:
            f.write(good + "\n" + good.replace("500", "5x0", 1) + "\n")
        try:
            with self.assertRaisesRegex(UrgLogError, r"\.dat:2: "):
                list(read_urg_log(f.name))
            with open(f.name, "w") as g:
                g.write(good + "\n1 2 3\n")
            with self.assertRaisesRegex(UrgLogError, r"\.dat:2: 3 tokens"):
                list(read_urg_log(f.name))
        finally:
            os.unlink(f.name)


class EmulatorLinkTest(unittest.TestCase):
    def test_unplug_closes_the_links_and_plug_restores_them(self):
        import socket
        import tempfile

        from fuzzy_slam_sim.emulator import UrgEmulator

        def ask_vv(port):
            with socket.create_connection(("127.0.0.1", port), timeout=5) as c:
                c.sendall(b"VV\n")
                data = b""
                while not data.endswith(b"\n\n"):
                    data += c.recv(4096)
                return scip.split_reply(data, info=True)[:2]

        link = os.path.join(tempfile.mkdtemp(), "ttyACM0")
        emu = UrgEmulator(log=lambda msg: None)
        try:
            port = emu.add_tcp(port=0).port
            emu.add_pty(link)
            self.assertEqual(ask_vv(port), (b"VV", "00"))
            self.assertTrue(os.path.islink(link))
            emu.unplug()
            with self.assertRaises(ConnectionRefusedError):
                ask_vv(port)
            self.assertFalse(os.path.exists(link))
            emu.plug()
            self.assertEqual(ask_vv(port), (b"VV", "00"))
            self.assertTrue(os.path.islink(link))
        finally:
            emu.stop()
        self.assertFalse(os.path.exists(link))


class UrgDeviceTest(unittest.TestCase):
    def setUp(self):
        self.spec = UrgSpec()
        self.dev = Urg04lxDevice(self.spec, boot_time=100.0)
        ranges = np.arange(self.spec.num_steps) + 500
        self.sweep = Sweep.from_measurable(100.25, ranges, self.spec)

    def reply(self, cmd, info=False):
        return scip.split_reply(self.dev.handle_command(cmd), info=info)

    def test_info_commands(self):
        echo, status, body = self.reply(b"PP", info=True)
        self.assertEqual((echo, status), (b"PP", "00"))
        fields = dict(l.decode().split(":", 1) for l in body)
        self.assertEqual(fields["AMIN"], "44")
        self.assertEqual(fields["AMAX"], "725")
        self.assertEqual(fields["ARES"], "1024")
        self.assertEqual(fields["MODL"][:8], "URG-04LX")
        self.assertEqual(self.reply(b"VV", info=True)[1], "00")
        self.assertIn(b"LASR:OFF", self.reply(b"II", info=True)[2])

    def test_md_stream_counts_down_and_switches_the_laser_off(self):
        self.assertEqual(self.reply(b"MD0044072501002;ab"), (b"MD0044072501002;ab", "00", []))
        packets = [self.dev.handle_scan(self.sweep) for _ in range(3)]
        self.assertEqual(packets[2], b"")  # two scans asked, two sent
        for remaining, packet in zip((1, 0), packets):
            echo, status, body = scip.split_reply(packet)
            self.assertEqual(echo, b"MD00440725010%02d;ab" % remaining)
            self.assertEqual(status, "99")
            self.assertEqual(scip.decode(body[0]), 250)  # ms since power-on
            data = b"".join(body[1:])
            ranges = [scip.decode(data[i:i + 3]) for i in range(0, len(data), 3)]
            self.assertEqual(ranges, list(range(500, 500 + 682)))
        self.assertFalse(self.dev.laser_on)

    def test_cluster_interval_and_two_character_encoding(self):
        self.reply(b"MS0044005503100")  # steps 44..55, clusters of 3, every 2nd sweep
        first = self.dev.handle_scan(self.sweep)
        self.assertEqual(self.dev.handle_scan(self.sweep), b"")  # skipped by the interval
        data = b"".join(scip.split_reply(first)[2][1:])
        self.assertEqual([scip.decode(data[i:i + 2]) for i in range(0, len(data), 2)],
                         [500, 503, 506, 509])

    def test_gd_needs_the_laser_and_errors_have_status_codes(self):
        self.dev.handle_scan(self.sweep)
        self.assertEqual(self.reply(b"GD0044072501")[1], "10")  # laser off
        self.assertEqual(self.reply(b"BM")[1], "00")
        self.assertEqual(self.reply(b"BM")[1], "02")  # already on
        echo, status, body = self.reply(b"GD0384038401")
        self.assertEqual((echo, status, scip.decode(body[1])), (b"GD0384038401", "00", 840))
        self.assertEqual(self.reply(b"MD0044080001000")[1], "04")  # end step beyond 768
        self.assertEqual(self.reply(b"MD0725004401000")[1], "05")  # end before start
        self.assertEqual(self.reply(b"MDx044072501000")[1], "01")
        self.assertEqual(self.reply(b"XY")[1], "0E")  # undefined command
        self.assertEqual(self.reply(b"SCIP2.0")[1], "0E")  # already in SCIP 2.0
        self.assertEqual(self.reply(b"QT")[1], "00")
        self.assertFalse(self.dev.laser_on)


class WorldAndLaserTest(unittest.TestCase):
    def setUp(self):
        self.world = corridor_loop_world()

    def test_corridor_walls_at_one_metre_from_the_start(self):
        r, cos_inc = self.world.cast((0.145, 0.0), np.array([math.pi / 2, -math.pi / 2, 0.0]), 4.095)
        np.testing.assert_allclose(r[:2], [1.0, 1.0], atol=1e-9)
        np.testing.assert_allclose(cos_inc[:2], [1.0, 1.0], atol=1e-9)
        self.assertTrue(np.isinf(r[2]))  # 10.9 m of corridor ahead: beyond the range

    def test_the_bay_world_moves_a_box_2_5_m_off_the_corridor(self):
        # Looking right from the south corridor's centre line at x = 5.5: the box by the wall
        # at 0.65 m; in corridor_bay the box in the bay at 2.5 m, its back wall at 3.5 m.
        down = np.array([-math.pi / 2])
        self.assertAlmostEqual(self.world.cast((5.5, 0.0), down, 4.095)[0][0], 0.65)
        bay = WORLDS["corridor_bay"]()
        self.assertAlmostEqual(bay.cast((5.5, 0.0), down, 4.095)[0][0], -BAY_BOX[3])
        self.assertAlmostEqual(bay.cast((4.5, 0.0), down, 4.095)[0][0], 3.5)
        # Everything else is the same building: the north corridor sees the same walls.
        angles = np.linspace(-math.pi, math.pi, 90)
        np.testing.assert_allclose(bay.cast((3.0, 7.0), angles, 4.095)[0],
                                   self.world.cast((3.0, 7.0), angles, 4.095)[0])

    def test_noise_bounds_dropouts_and_range_limits(self):
        rng = np.random.default_rng(5)
        exact, cos_inc = self.world.cast((3.0, 0.2), beam_angles() + 0.3, 4.095)
        exact_mm = exact * 1000
        samples = np.array([render_sweep(self.world, (3.0, 0.2, 0.3), rng) for _ in range(200)])
        hit = np.isfinite(exact_mm) & (cos_inc > 0.3)
        valid = samples > 0
        err = np.where(valid & hit, samples - np.nan_to_num(exact_mm, posinf=0), 0)
        bound = np.where(exact_mm < 1000, 10, 0.01 * np.nan_to_num(exact_mm, posinf=0)) + 0.5
        self.assertTrue((np.abs(err) <= bound)[:, hit].all())
        self.assertGreater(np.abs(err[:, hit]).std(), 2.0)  # there is noise
        drop = 1.0 - valid[:, hit].mean()
        self.assertGreater(drop, 0.001)
        self.assertLess(drop, 0.02)
        self.assertFalse(valid[:, ~np.isfinite(exact_mm)].any())  # beyond 4095 mm: no echo
        self.assertTrue(((samples == 0) | ((samples >= 20) & (samples <= 4095))).all())


class RobotTest(unittest.TestCase):
    def test_route_is_closed_smooth_and_clear_of_every_obstacle(self):
        sim = Simulation(SimParams())
        route, world = sim.route, sim.world
        np.testing.assert_allclose(route.pose_at(route.lap_length), (0, 0, 0), atol=1e-9)
        s = np.arange(0.0, route.length, 0.02)
        poses = np.array([route.pose_at(v) for v in s])
        self.assertLess(np.abs(np.diff(poses[:, :2], axis=0)).max(), 0.0201)
        # Clearance: no wall or obstacle within 0.45 m of the robot's path anywhere.
        angles = np.linspace(-math.pi, math.pi, 72, endpoint=False)
        for x, y, _ in poses[::10]:
            r, _ = world.cast((x, y), angles, 1.0)
            self.assertGreater(r.min(), 0.45, "too close to something at (%.2f, %.2f)" % (x, y))

    def test_noise_free_odometry_is_exact_and_default_odometry_drifts(self):
        exact = OdometryNoiseParams(left_scale=1, right_scale=1, track_scale=1, slip_sigma=0)
        for params, lo, hi in ((exact, 0.0, 1e-4), (OdometryNoiseParams(), 0.1, 5.0)):
            sim = Simulation(SimParams(odometry_noise=params))
            while not sim.finished:
                state = sim.tick()
            err = math.hypot(state.odom_pose[0] - state.true_pose[0],
                             state.odom_pose[1] - state.true_pose[1])
            self.assertGreaterEqual(err, lo)
            self.assertLessEqual(err, hi)

    def test_teleport_moves_the_truth_and_not_the_odometry(self):
        sim = Simulation(SimParams())
        for _ in range(500):  # 10 s: a few metres along the south leg (y = 0, heading +x)
            before = sim.tick()
        placed = sim.teleport(4.3, 6.8)  # onto the north leg, driven westwards (-x)
        np.testing.assert_allclose(placed, (4.3, 7.0, math.pi), atol=0.011)
        after = sim.tick()
        self.assertAlmostEqual(after.true_pose[1], 7.0, places=6)
        self.assertLess(after.true_pose[0], placed[0])  # driving on from there
        step = math.hypot(after.odom_pose[0] - before.odom_pose[0],
                          after.odom_pose[1] - before.odom_pose[1])
        self.assertLess(step, 0.02)  # one tick's motion (0.4 m/s * 20 ms), not the jump
        self.assertAlmostEqual(after.odom_pose[2], before.odom_pose[2], places=2)
        self.assertLess(abs(after.true_velocity[1]), 0.5)  # no turn rate from the jump

    def test_same_seed_same_run(self):
        a, b = Simulation(SimParams(seed=7)), Simulation(SimParams(seed=7))
        for _ in range(300):
            sa, sb = a.tick(), b.tick()
        self.assertEqual(sa.odom_pose, sb.odom_pose)
        np.testing.assert_array_equal(a.render(sa.true_pose), b.render(sb.true_pose))


def main(test_name="sim_world"):
    """Run the tests of the __main__ module: plain unittest when started by hand; under
    rostest (sim_world.test) into the XML file rostest asks for, so `make test` counts them."""
    flag = "--gtest_output=xml:"
    result_file = next((a[len(flag):] for a in sys.argv if a.startswith(flag)), None)
    if result_file is None:
        unittest.main()
        return
    import rosunit

    suite = unittest.TestLoader().loadTestsFromModule(sys.modules["__main__"])
    result = rosunit.create_xml_runner("fuzzy_slam", test_name, result_file).run(suite)
    rosunit.print_unittest_summary(result)
    sys.exit(0 if result.wasSuccessful() else 1)


if __name__ == "__main__":
    main()
