"""The Python client (api/python/graspd_client.py) against a real `graspd serve`: sessions,
subscriptions, every command acknowledged, refusals raised with the server's code, the CSV
recording, push() picking its point from the object's pose, and the push example end to end."""
import csv
import os
import re
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "api", "python"))
from graspd_client import GraspdError, Server, object_radius_m, push  # noqa: E402

GRASPD = os.environ.get("GRASPD_BIN", os.path.join(SOURCE, "build", "server", "graspd"))


def start_server(*extra):
    config = ["--config", os.environ["GRASPD_CONFIG"]] if os.environ.get("GRASPD_CONFIG") else []
    proc = subprocess.Popen([GRASPD, "serve", "--host", "127.0.0.1", "--port", "0", *config, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        m = re.search(r"listening on (http://[^/\s]+)/", line)
        if m:
            return proc, m.group(1)
        if proc.poll() is not None:
            break
    proc.kill()
    raise RuntimeError("graspd serve did not start: " + proc.stderr.read())


class ClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.proc, cls.url = start_server("--max-sessions", "8")
        cls.server = Server(cls.url)

    @classmethod
    def tearDownClass(cls):
        cls.proc.terminate()
        cls.proc.wait(10)

    def test_rest(self):
        self.assertEqual(self.server.health()["status"], "ok")
        self.assertIn("lift", [s["name"] for s in self.server.scenarios()])
        self.assertTrue(any(p["key"] == "sim.dt_s" for p in self.server.params()))
        with self.assertRaises(GraspdError) as e:
            self.server.create_session("no_such_scenario", connect=False)
        self.assertIn("no_such_scenario", e.exception.message)

    def test_every_command_is_acknowledged(self):
        with self.server.create_session("fig12") as s:
            self.assertEqual(s.hello["op"], "hello")
            self.assertEqual(s.subscribe(["telemetry", "events"], rate_hz=50)["op"], "subscribed")
            self.assertGreater(s.latest()["t_s"], 0)
            obj = s.latest()["object"]["p"]
            for reply in (s.pause(), s.step(5), s.resume(), s.set_params({"planner.gamma_c": 1.0}),
                          s.time_scale(0.5), s.time_scale(1.0), s.drag_start(obj), s.drag_move([obj[0], obj[1], obj[2] + 0.01]),
                          s.drag_end(), s.disturb("force", [0, 0.5, 0], obj, duration_s=0.05),
                          s.move_object([obj[0], obj[1], obj[2]]), s.reset("fig12"), s.ping()):
                self.assertIn(reply["op"], ("ack", "pong"))
            with self.assertRaises(GraspdError) as e:
                s.set_params({"no.such.key": 1})
            self.assertIn("no.such.key", e.exception.message)
            with self.assertRaises(GraspdError):
                s.command("fly")
            self.assertEqual(s.unsubscribe(["telemetry"])["op"], "unsubscribed")

    def test_estop_recover_and_push_on_a_physical_session(self):
        with self.server.create_session("hold", physics="ode") as s:
            s.subscribe(["telemetry", "events"], rate_hz=100)
            s.wait_for_event("touch", timeout_s=30)
            ack = push(s, impulse_N_s=0.02, direction=(0, 2, 0))
            self.assertEqual(ack["op"], "ack")
            impulse = s.wait_for_event("impulse", timeout_s=5)
            # The impulse acts along +y, at the object's side facing the push (its -y side).
            self.assertAlmostEqual(impulse["values"][1], 0.02, places=6)
            centre_y = s.latest()["object"]["p"][1]
            self.assertLess(impulse["values"][4], centre_y + 1e-3)
            self.assertEqual(s.estop()["op"], "ack")
            self.assertEqual(s.recover()["op"], "ack")

    def test_record_csv_is_pandas_friendly(self):
        with self.server.create_session("fig12") as s:
            s.subscribe(["telemetry"], rate_hz=50)
            with tempfile.TemporaryDirectory() as d:
                path = os.path.join(d, "rec.csv")
                n = s.record_csv(path, seconds=1.0)
                self.assertGreater(n, 25)
                with open(path) as f:
                    rows = list(csv.DictReader(f))
                self.assertEqual(len(rows), n)
                for col in ("t_s", "eps_contact", "eps_grasp", "object_x", "theta_0"):
                    self.assertIn(col, rows[0])
                times = [float(r["t_s"]) for r in rows]
                self.assertEqual(times, sorted(times))
                window = s.telemetry_csv(os.path.join(d, "window.csv"))
                with open(window) as f:
                    self.assertTrue(f.readline().startswith("t,eps_grasp,eps_contact"))

    def test_object_radius_along_a_direction(self):
        self.assertEqual(object_radius_m({"type": "sphere", "radius_m": 0.03}, (0, 1, 0)), 0.03)
        self.assertAlmostEqual(object_radius_m({"type": "box", "half_extents_m": [0.01, 0.02, 0.03]}, (0, 1, 0)), 0.02)

    def test_the_push_example_writes_the_eps_contact_curve(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "push.csv")
            r = subprocess.run([sys.executable, os.path.join(SOURCE, "api", "python", "examples", "push.py"),
                                self.url, out], capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(out) as f:
                rows = list(csv.DictReader(f))
            self.assertGreater(len(rows), 100)  # 2 s at 100 Hz, less what a busy machine drops
            values = [float(r["eps_contact"]) for r in rows]
            self.assertTrue(all(v == v for v in values))


if __name__ == "__main__":
    unittest.main()
