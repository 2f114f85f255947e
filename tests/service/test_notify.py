"""dfgap-edge run against a notify socket, as systemd gives one (NOTIFY_SOCKET, WATCHDOG_USEC):
READY=1 only after the model is loaded and the camera's first frame, WATCHDOG=1 while frames
flow and none while the process is stopped (SIGSTOP), again after SIGCONT, STOPPING=1 on SIGTERM;
a refused set-up never reports ready; triggered and untriggered the keep-alives go on; nothing
is sent without NOTIFY_SOCKET. The camera is the shipped recording replayed in a loop."""
import os
import signal
import socket
import subprocess
import tempfile
import threading
import time
import unittest
from pathlib import Path

EDGE = os.environ.get("DFGAP_EDGE", "")
ROOT = Path(os.environ.get("DFGAP_SOURCE_DIR", Path(__file__).resolve().parents[2]))
RECORDING = ROOT / "tests/fixtures/recordings/test-views.dfrec"
WATCHDOG_S = 3.0  # keep-alives every 1.5 s; a frame takes 0.25-1.3 s here
CONFIG = (f'[modbus]\nport = 0\nbind = "127.0.0.1"\n[camera]\nsource = "replay:{RECORDING}"\nloop = true\n'
          'width = 320\nheight = 320\n')


class NotifySocket:
    """The manager's end: every datagram with the time it came."""

    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(str(path))
        self.sock.settimeout(0.1)
        self.messages = []  # (monotonic time, text)
        self.lock = threading.Lock()
        self.running = True
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        while self.running:
            try:
                data = self.sock.recv(4096)
            except socket.timeout:
                continue
            with self.lock:
                self.messages.append((time.monotonic(), data.decode()))

    def snapshot(self):
        with self.lock:
            return list(self.messages)

    def wait_for(self, prefix, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for t, m in self.snapshot():
                if m.startswith(prefix):
                    return t, m
            time.sleep(0.05)
        return None

    def close(self):
        self.running = False
        self.thread.join()
        self.sock.close()


class NotifyTest(unittest.TestCase):
    def setUp(self):
        if not EDGE:
            raise RuntimeError("DFGAP_EDGE must name the built dfgap-edge (ctest sets it)")
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = Path(self.tmp.name)
        self.manager = NotifySocket(self.dir / "notify")

    def tearDown(self):
        self.manager.close()
        self.tmp.cleanup()

    def start(self, config, notify=True):
        cfg = self.dir / "edge.toml"
        cfg.write_text(config)
        env = dict(os.environ)
        env.pop("NOTIFY_SOCKET", None)
        env.pop("WATCHDOG_USEC", None)
        if notify:
            env.update(NOTIFY_SOCKET=str(self.dir / "notify"), WATCHDOG_USEC=str(int(WATCHDOG_S * 1e6)))
        log = open(self.dir / "edge.log", "w")
        self.addCleanup(log.close)
        proc = subprocess.Popen([EDGE, "run", "-c", cfg], env=env, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
        self.addCleanup(lambda: proc.poll() is None and proc.kill())
        return proc

    def stop(self, proc):
        proc.send_signal(signal.SIGTERM)
        self.assertEqual(proc.wait(timeout=60), 0, self.log())

    def log(self):
        return (self.dir / "edge.log").read_text()

    def keepalives(self, since=0.0, until=float("inf")):
        return [t for t, m in self.manager.snapshot() if m.startswith("WATCHDOG=1") and since <= t <= until]

    def test_ready_after_the_model_and_the_first_frame_then_keepalives_that_stop_with_the_loop(self):
        proc = self.start(CONFIG)
        ready = self.manager.wait_for("READY=1", 120)
        self.assertIsNotNone(ready, self.log())
        texts = [m for _, m in self.manager.snapshot()]
        order = [next(i for i, m in enumerate(texts) if m.startswith(p)) for p in
                 ("STATUS=loading the model", "STATUS=waiting for the first frame", "READY=1")]
        self.assertEqual(order, sorted(order), texts)
        self.assertIn("model model/weights/dfgap-edge-int8.dfgap", self.log())  # loaded before READY

        time.sleep(4 * WATCHDOG_S)
        flowing = self.keepalives(since=ready[0])
        gaps = [b - a for a, b in zip([ready[0]] + flowing, flowing)]
        print(f"keep-alives while frames flow: {len(flowing)} in {4 * WATCHDOG_S:.0f} s, "
              f"gaps {min(gaps):.2f}-{max(gaps):.2f} s (watchdog {WATCHDOG_S:.1f} s)")
        self.assertGreaterEqual(len(flowing), 3, self.manager.snapshot())
        self.assertLess(max(gaps), WATCHDOG_S)
        last = [m for _, m in self.manager.snapshot() if m.startswith("WATCHDOG=1")][-1]
        self.assertRegex(last, r"STATUS=serving: [\d.]+ frames/s, \d+ parts in the last frame, \d+ frames, "
                               r"\d+ parts in all; last error: none")

        proc.send_signal(signal.SIGSTOP)
        stopped_at = time.monotonic()
        time.sleep(2 * WATCHDOG_S)
        resumed_at = time.monotonic()  # before SIGCONT: a keep-alive before it came while stopped
        proc.send_signal(signal.SIGCONT)
        self.assertEqual(self.keepalives(since=stopped_at + 0.2, until=resumed_at), [], "keep-alives while stopped")
        self.assertIsNotNone(self._first_keepalive_after(resumed_at, 2 * WATCHDOG_S), "no keep-alive after SIGCONT")
        self.stop(proc)
        self.assertTrue(any(m.startswith("STOPPING=1") for _, m in self.manager.snapshot()))

    def _first_keepalive_after(self, t0, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            after = self.keepalives(since=t0)
            if after:
                print(f"first keep-alive {after[0] - t0:.2f} s after SIGCONT")
                return after[0]
            time.sleep(0.05)
        return None

    def test_triggered_and_no_trigger_keepalives_go_on(self):
        # No PLC triggers: no frame goes through the model, but the camera streams and the
        # inference thread comes back from each trigger wait: healthy.
        proc = self.start(CONFIG + '[trigger]\nmode = "modbus"\n')
        ready = self.manager.wait_for("READY=1", 120)
        self.assertIsNotNone(ready, self.log())
        time.sleep(3 * WATCHDOG_S)
        self.assertGreaterEqual(len(self.keepalives(since=ready[0])), 2, self.manager.snapshot())
        self.assertIn(", 0 frames, 0 parts in all", [m for _, m in self.manager.snapshot()][-1])
        self.stop(proc)

    def test_a_refused_setup_never_reports_ready(self):
        missing = self.dir / "missing.dfgap"
        proc = self.start(CONFIG + f'[model]\npath = "{missing}"\n')
        self.assertEqual(proc.wait(timeout=60), 2, self.log())
        time.sleep(0.3)
        texts = [m for _, m in self.manager.snapshot()]
        self.assertFalse(any(m.startswith("READY=1") for m in texts), texts)
        refused = [m for m in texts if m.startswith("STATUS=refused: ")]
        self.assertEqual(len(refused), 1, texts)
        self.assertIn(str(missing), refused[0])

    def test_from_a_shell_nothing_is_sent(self):
        proc = self.start(CONFIG, notify=False)
        deadline = time.monotonic() + 60
        while "online" not in self.log() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(2)
        self.stop(proc)
        self.assertEqual(self.manager.snapshot(), [])
        self.assertNotIn("service manager", self.log())


if __name__ == "__main__":
    unittest.main()
