"""dfgap-edge's status page and /metrics, end to end: a replay of the shipped recording held up
after its last frame and a running loop (`run` on the recording, looping), each loaded in
Debian's headless Chromium (the page's script run, the DOM read back: the frame's image loaded
and a table row per part), /metrics parsed by prometheus_client's text parser, and the Modbus
request counter moved by a real pymodbus client. DFGAP_STATUS_SCREENSHOT=FILE also keeps a
screenshot of the running loop's page there, its Modbus client connected (docs/status-page.png)."""
import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import unittest
import urllib.error
import urllib.request
from html.parser import HTMLParser
from pathlib import Path

from prometheus_client.parser import text_string_to_metric_families
from pymodbus.client import ModbusTcpClient

EDGE = os.environ.get("DFGAP_EDGE", "")
ROOT = Path(os.environ.get("DFGAP_SOURCE_DIR", Path(__file__).resolve().parents[2]))
RECORDING = ROOT / "tests/fixtures/recordings/test-views.dfrec"
INTRINSICS = "intrinsics = [507.455168378114, 507.455168378114, 159.5, 159.5]\n"
CHROMIUM = shutil.which("chromium")
STAGES = ["capture", "preprocess", "segmentation", "pose", "publish"]


class Service:
    """dfgap-edge started with its log read on a thread; waits for lines by pattern."""

    def __init__(self, args):
        self.proc = subprocess.Popen([EDGE, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, cwd=ROOT, env={**os.environ, "OMP_NUM_THREADS": "1"})
        self.lines, self.lock = [], threading.Lock()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stdout:
            with self.lock:
                self.lines.append(line)

    def log(self):
        with self.lock:
            return "".join(self.lines)

    def wait_for(self, pattern, timeout=300):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            m = re.search(pattern, self.log())
            if m:
                return m
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"no /{pattern}/ in the log:\n{self.log()}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        rc = self.proc.wait(timeout=60)
        self.reader.join(timeout=5)
        self.proc.stdout.close()
        return rc


def get(url, timeout=10):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.status, r.headers.get("Content-Type"), r.read()


class PageDom(HTMLParser):
    """The frame image's attributes and the part table's rows from Chromium's --dump-dom."""

    def __init__(self):
        super().__init__()
        self.frame, self.rows, self.row, self.cell = None, [], None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img" and a.get("id") == "frame":
            self.frame = a
        elif tag == "tr" and a.get("class") == "part":
            self.row = []
        elif tag == "td" and self.row is not None:
            self.cell = ""

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data

    def handle_endtag(self, tag):
        if tag == "td" and self.row is not None and self.cell is not None:
            self.row.append(self.cell)
            self.cell = None
        elif tag == "tr" and self.row is not None:
            self.rows.append(self.row)
            self.row = None


def chromium(url, workdir, *args, size="1400,1000"):
    flags = ["--headless", "--disable-gpu", "--hide-scrollbars", "--no-first-run", f"--window-size={size}",
             f"--user-data-dir={workdir / 'chromium-profile'}", "--virtual-time-budget=6000"]
    if os.geteuid() == 0:
        flags.append("--no-sandbox")  # Chromium refuses to run as root with its sandbox
    r = subprocess.run([CHROMIUM, *flags, *args, url], capture_output=True, text=True, timeout=180)
    if r.returncode != 0:
        raise AssertionError(f"chromium exited {r.returncode}: {r.stderr[-2000:]}")
    return r.stdout


def metric_families(base):
    status, ctype, body = get(base + "metrics")
    assert status == 200 and ctype.startswith("text/plain; version=0.0.4"), (status, ctype)
    return {f.name: f for f in text_string_to_metric_families(body.decode())}, body.decode()


def sample(families, family, name, **labels):
    for s in families[family].samples:
        if s.name == name and all(s.labels.get(k) == v for k, v in labels.items()):
            return s.value
    raise AssertionError(f"no {name}{labels}")


@unittest.skipUnless(CHROMIUM, "Debian's chromium is not installed (deploy/debian-packages.txt)")
class StatusPageTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not EDGE:
            raise RuntimeError("DFGAP_EDGE must name the built dfgap-edge (ctest sets it)")
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = Path(cls.tmp.name)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_page(self, base, status, shot=None):
        """Chromium loads the page: its image is the drawn frame, and it shows one row per part."""
        dom = PageDom()
        dom.feed(chromium(base, self.dir, "--dump-dom"))
        self.assertIsNotNone(dom.frame, "no frame image on the page")
        self.assertIn("frame.jpg?id=", dom.frame.get("src", ""))
        scale = max(1, 640 // status["frame"]["width"])
        self.assertEqual(dom.frame.get("data-loaded"),
                         f"{status['frame']['width'] * scale}x{status['frame']['height'] * scale}",
                         "the frame's JPEG did not load in the browser")
        parts = status["frame"]["parts"]
        self.assertGreater(len(parts), 0)
        # The shown frame may be newer than the status read before: compare the rows' shape.
        self.assertGreater(len(dom.rows), 0)
        for row in dom.rows:
            self.assertRegex(row[0], r"^\d+$")
            self.assertRegex(row[1], r"^[A-Z][a-z]\.[A-Za-z.]+ \([a-z_]+\)$")
            self.assertRegex(row[2], r"^[01]\.\d{3}$")
        if shot:
            png = self.dir / "shot.png"
            chromium(base, self.dir, f"--screenshot={png}", size="1700,960")
            data = png.read_bytes()
            self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
            self.assertGreater(len(data), 20000)
            shutil.copyfile(png, shot)
        return dom

    def check_metrics(self, base, published_at_least):
        families, text = metric_families(base)
        for name, kind in [("dfgap_edge_frames_captured", "counter"), ("dfgap_edge_frames_processed", "counter"),
                           ("dfgap_edge_frames_published", "counter"), ("dfgap_edge_frames_dropped", "counter"),
                           ("dfgap_edge_frames_failed", "counter"), ("dfgap_edge_parts", "counter"),
                           ("dfgap_edge_watchdog_keepalives", "counter"), ("dfgap_edge_modbus_requests", "counter"),
                           ("dfgap_edge_modbus_errors", "counter"), ("dfgap_edge_stage_duration_seconds", "histogram"),
                           ("dfgap_edge_frame_latency_seconds", "histogram"), ("dfgap_edge_camera_state", "gauge")]:
            self.assertIn(name, families, text)
            self.assertEqual(families[name].type, kind, name)
        published = sample(families, "dfgap_edge_frames_published", "dfgap_edge_frames_published_total")
        self.assertGreaterEqual(published, published_at_least)
        for stage in STAGES + [None]:
            family = "dfgap_edge_frame_latency_seconds" if stage is None else "dfgap_edge_stage_duration_seconds"
            labels = {} if stage is None else {"stage": stage}
            buckets = [(float(s.labels["le"]), s.value) for s in families[family].samples
                       if s.name == family + "_bucket" and all(s.labels.get(k) == v for k, v in labels.items())]
            self.assertGreater(len(buckets), 10, (family, stage))
            self.assertEqual([b for b, _ in buckets], sorted(b for b, _ in buckets))
            self.assertEqual(buckets[-1][0], float("inf"))
            values = [v for _, v in buckets]
            self.assertEqual(values, sorted(values), f"{family} {stage}: buckets not cumulative")
            count = sample(families, family, family + "_count", **labels)
            self.assertEqual(values[-1], count)
            # Each histogram has seen about every published frame (the scrape is not atomic).
            self.assertGreaterEqual(count, published_at_least)
            self.assertGreater(sample(families, family, family + "_sum", **labels), 0)
        return families

    def test_replay_held_up_in_chromium_and_its_metrics(self):
        cfg = self.dir / "replay.toml"
        cfg.write_text("[camera]\n" + INTRINSICS + "[status_page]\nenabled = true\nport = 0\n")
        svc = Service(["replay", RECORDING, "-c", cfg, "-o", self.dir / "replay-out", "--no-modbus", "--hold"])
        try:
            base = "http://" + svc.wait_for(r"status page: http://(127\.0\.0\.1:\d+)/").group(1) + "/"
            svc.wait_for(r"replay done; the status page stays up")
            # The page's renderer takes the last frame within its next pass (50 ms and a drawing).
            deadline = time.monotonic() + 30
            while True:
                status = json.loads(get(base + "status.json")[2])
                if (status["frame"] or {}).get("id") == 4 or time.monotonic() > deadline:
                    break
                time.sleep(0.05)
            self.assertEqual(status["mode"], "replay")
            self.assertEqual(status["camera"]["state"], "ended")
            self.assertEqual(status["counters"]["published"], 4)
            frame = status["frame"]
            self.assertEqual(frame["id"], 4)
            self.assertEqual((frame["width"], frame["height"]), (320, 320))
            posed = [p for p in frame["parts"] if p["has_pose"]]
            self.assertGreater(len(posed), 0)
            self.assertEqual(len(posed[0]["camera"]["grasp"]), 3)
            self.assertEqual(len(posed[0]["camera"]["rotation_wxyz"]), 4)
            dom = self.check_page(base, status)
            self.assertEqual(len(dom.rows), len(frame["parts"]))  # held: the frame does not change
            self.assertEqual([r[0] for r in dom.rows], [str(p["index"]) for p in frame["parts"]])
            families = self.check_metrics(base, 4)
            self.assertEqual(sample(families, "dfgap_edge_frames_published", "dfgap_edge_frames_published_total"), 4)
            self.assertEqual(sample(families, "dfgap_edge_parts", "dfgap_edge_parts_total"),
                             status["counters"]["parts"])
            self.assertEqual(sample(families, "dfgap_edge_camera_state", "dfgap_edge_camera_state", state="ended"), 1)
            # Read-only: a write is refused and changes nothing.
            with self.assertRaises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(urllib.request.Request(base + "status.json", data=b"{}", method="POST"),
                                       timeout=10)
            self.assertEqual(refused.exception.code, 405)
        finally:
            rc = svc.stop()
        self.assertEqual(rc, 0, svc.log())

    def test_running_loop_in_chromium_with_a_modbus_client(self):
        cfg = self.dir / "run.toml"
        cfg.write_text(f'[camera]\nsource = "replay:{RECORDING}"\nloop = true\nwidth = 320\nheight = 320\n'
                       + INTRINSICS + '[modbus]\nport = 0\nbind = "127.0.0.1"\n'
                       '[status_page]\nenabled = true\nport = 0\n')
        svc = Service(["run", "-c", cfg])
        try:
            modbus_port = int(svc.wait_for(r"modbus tcp on 127\.0\.0\.1:(\d+)").group(1))
            base = "http://" + svc.wait_for(r"status page: http://(127\.0\.0\.1:\d+)/").group(1) + "/"
            deadline, status = time.monotonic() + 300, None
            while time.monotonic() < deadline:
                status = json.loads(get(base + "status.json")[2])
                if status["counters"]["published"] >= 3 and status["frames_per_second"] > 0 and status["frame"]:
                    break
                time.sleep(0.2)
            self.assertGreaterEqual(status["counters"]["published"], 3, status)
            self.assertEqual(status["mode"], "run")
            self.assertEqual(status["camera"]["state"], "streaming")
            self.assertTrue(status["plc"]["online"])
            self.assertGreater(status["frames_per_second"], 0)
            self.check_page(base, status)

            before = self.check_metrics(base, 3)
            requests_before = sample(before, "dfgap_edge_modbus_requests", "dfgap_edge_modbus_requests_total",
                                     transport="tcp")
            client = ModbusTcpClient("127.0.0.1", port=modbus_port)
            self.assertTrue(client.connect())
            for _ in range(5):
                self.assertFalse(client.read_holding_registers(0, 10, slave=1).isError())
            exceptions_before = sample(before, "dfgap_edge_modbus_exceptions", "dfgap_edge_modbus_exceptions_total",
                                       transport="tcp")
            self.assertTrue(client.read_coils(0, 1, slave=1).isError())  # exception 1: no coils here
            after = self.check_metrics(base, 3)
            live = json.loads(get(base + "status.json")[2])
            if os.environ.get("DFGAP_STATUS_SCREENSHOT"):  # the client still connected, as the page shows it
                self.check_page(base, live, shot=os.environ["DFGAP_STATUS_SCREENSHOT"])
            client.close()
            self.assertGreaterEqual(sample(after, "dfgap_edge_modbus_requests", "dfgap_edge_modbus_requests_total",
                                           transport="tcp") - requests_before, 6)
            # Counted before its reply went out, so the metrics read after the answer hold it.
            self.assertEqual(sample(after, "dfgap_edge_modbus_exceptions", "dfgap_edge_modbus_exceptions_total",
                                    transport="tcp") - exceptions_before, 1)
            self.assertEqual(live["modbus"]["tcp"]["clients"], 1)
            self.assertGreaterEqual(sample(after, "dfgap_edge_frames_published", "dfgap_edge_frames_published_total"),
                                    sample(before, "dfgap_edge_frames_published", "dfgap_edge_frames_published_total"))
            self.assertEqual(sample(after, "dfgap_edge_camera_state", "dfgap_edge_camera_state", state="streaming"), 1)
        finally:
            rc = svc.stop()
        self.assertEqual(rc, 0, svc.log())


if __name__ == "__main__":
    unittest.main()
