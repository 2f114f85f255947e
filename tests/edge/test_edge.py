"""dfgap-edge end to end: replay of the shipped views (splits and the shipped recording) scored
by dfgap-eval, byte-identical results for the same input, a real Modbus client (pymodbus) reading
the results the running loop publishes, SIGTERM mid-frame, the configuration's errors."""
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "plc"))
import peer  # noqa: E402  (u32, f32 and the register addresses of docs/modbus.md)
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "dataset" / "python"))
from dfgap_dataset.views import CLASS_NAMES  # noqa: E402  (the register map's CLASS values index it)
from pymodbus.client import ModbusTcpClient  # noqa: E402

EDGE = os.environ.get("DFGAP_EDGE", "")
EVAL = os.environ.get("DFGAP_EVAL", "")
ROOT = Path(os.environ.get("DFGAP_SOURCE_DIR", Path(__file__).resolve().parents[2]))
TINY = ROOT / "tests/fixtures/tiny"
RECORDING = ROOT / "tests/fixtures/recordings/test-views.dfrec"
SPLITS = [TINY / "test-seen", TINY / "test-unseen"]
# At 0.01 the model fills all 16 records (max_parts) on every view: the worst case the arena and
# the register map hold, whatever the shipped weights score.
CONFIG = ('[model]\nscore_threshold = 0.01\n[modbus]\nport = 0\nbind = "127.0.0.1"\nwrite_allow = ["127.0.0.1"]\n'
          '[log]\nlevel = "info"\n')
INSTALLED_CONFIG = Path(os.environ.get("DFGAP_INSTALLED_CONFIG", ""))
INTRINSICS = "intrinsics = [507.455168378114, 507.455168378114, 159.5, 159.5]\n"
FRAMES_PROCESSED, FRAMES_DROPPED, SEGMENTATION_TIME, POSE_TIME = 22, 24, 28, 29


def edge(*args, timeout=600, **kw):
    return subprocess.run([EDGE, *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=ROOT, **kw)


class EdgeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not EDGE or not EVAL:
            raise RuntimeError("DFGAP_EDGE and DFGAP_EVAL must name the built tools (ctest sets them)")
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = Path(cls.tmp.name)
        cls.config = cls.dir / "edge.toml"
        cls.config.write_text(CONFIG)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def replay(self, out, *inputs, extra=()):
        r = edge("replay", "-c", self.config, *inputs, "-o", out, *extra)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r.stdout

    def test_replay_of_the_shipped_views_is_scored(self):
        out = self.dir / "splits"
        summary = self.replay(out, *SPLITS)
        print(summary.strip())
        m = re.search(r"replay: (\d+) frames, (\d+) parts found, 0 failed, latency median [\d.]+ ms p99 [\d.]+ ms, "
                      r"AP50 [\d.]+ \(seen [\d.]+, unseen [\d.]+\)", summary)
        self.assertIsNotNone(m, summary)
        self.assertEqual(int(m.group(1)), 4)
        self.assertEqual(int(m.group(2)), 64)  # 16 part masks (max_parts) on each view at 0.01
        lines = (out / "predictions.jsonl").read_text().splitlines()
        self.assertEqual(len(lines), 4)
        self.assertIn('"R":', lines[0])
        self.assertIn('"rotation_deg":', lines[0])
        self.assertEqual(sorted(p.name for p in (out / "overlays").iterdir()),
                         sorted(f"{n}.png" for s in SPLITS for n in (s / "index.txt").read_text().split()))
        ev = subprocess.run([EVAL, "--gt", SPLITS[0], "--gt", SPLITS[1], "--predictions", out / "predictions.jsonl"],
                            capture_output=True, text=True, timeout=120)
        self.assertEqual(ev.returncode, 0, ev.stderr)
        print(ev.stdout)
        self.assertIn("AP50", ev.stdout)

    def test_replay_is_deterministic_and_the_recording_gives_the_splits_results(self):
        a, b, rec = self.dir / "det-a", self.dir / "det-b", self.dir / "det-rec"
        self.replay(a, *SPLITS, extra=["--no-overlays"])
        self.replay(b, *SPLITS, extra=["--no-overlays"])
        first = (a / "predictions.jsonl").read_bytes()
        self.assertEqual(first, (b / "predictions.jsonl").read_bytes())
        # The shipped recording holds the same four views as PNG frames, in name order.
        names = self.dir / "names.txt"
        names.write_text("".join((s / "index.txt").read_text() for s in SPLITS))
        # The recording carries no camera: the pose stage gets the fixture's from the configuration.
        cfg = self.dir / "rec.toml"
        cfg.write_text(CONFIG + "[camera]\n" + INTRINSICS)
        r = edge("replay", "-c", cfg, RECORDING, "-o", rec, "--names", names, "--gt", SPLITS[0], "--gt", SPLITS[1],
                 "--no-overlays")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("AP50", r.stdout)
        self.assertEqual(first, (rec / "predictions.jsonl").read_bytes())

    def test_run_publishes_to_a_modbus_client_and_stops_safely_on_sigterm(self):
        recording = self.dir / "run-rec"
        cfg = self.dir / "run.toml"
        cfg.write_text(CONFIG.replace('level = "info"', 'level = "info"\nstats_interval_s = 1') +
                       f'[camera]\nsource = "replay:{RECORDING}"\nloop = true\nwidth = 320\nheight = 320\n'
                       + INTRINSICS +
                       f'[record]\nenabled = true\ndir = "{recording}"\n')
        proc = subprocess.Popen([EDGE, "run", "-c", cfg], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                cwd=ROOT)
        try:
            port = None
            log = []
            deadline = time.monotonic() + 60
            while port is None and time.monotonic() < deadline:
                line = proc.stdout.readline()
                log.append(line)
                m = re.search(r"modbus tcp on 127\.0\.0\.1:(\d+)", line)
                if m:
                    port = int(m.group(1))
            self.assertIsNotNone(port, "".join(log))
            c = ModbusTcpClient("127.0.0.1", port=port)
            self.assertTrue(c.connect())
            regs = None
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                r = c.read_holding_registers(0, 50, slave=1)
                self.assertFalse(r.isError(), r)
                if peer.u32(r.registers, peer.RESULT_ID) >= 1:
                    regs = r.registers
                    break
                time.sleep(0.05)
            self.assertIsNotNone(regs, "no result published")
            self.assertTrue(regs[peer.STATUS] & peer.ST_ONLINE)
            self.assertTrue(regs[peer.STATUS] & peer.ST_RESULT_VALID)
            self.assertEqual(regs[peer.PART_COUNT], 16)
            self.assertGreaterEqual(peer.u32(regs, FRAMES_PROCESSED), 1)
            self.assertGreater(peer.u32(regs, FRAMES_DROPPED), 0)  # the unpaced replay outruns the model: latest wins
            self.assertGreater(regs[SEGMENTATION_TIME], 0)
            self.assertGreater(regs[POSE_TIME], 0)
            rec = c.read_holding_registers(peer.FLOAT_RECORDS, 20, slave=1).registers
            self.assertEqual(peer.u32(rec, 0), peer.u32(regs, peer.RESULT_ID))  # the record's result id
            score = peer.f32(rec, 6)
            # Record 0 is the first part of the frame it came from, as replay finds it.
            firsts = self.first_parts_of_the_recording()
            self.assertTrue(any(rec[2] == CLASS_NAMES.index(c) and abs(score - s) <= 1e-6 * max(1.0, s) for c, s in firsts),
                            f"record 0: class {rec[2]} score {score}; replay's first parts {firsts}")
            z = peer.f32(rec, 12 + 4)  # camera-frame position z; the float array is in mm
            self.assertTrue(1000 < z < 10000, z)
            print(f"modbus: result {peer.u32(regs, peer.RESULT_ID)}, {regs[peer.PART_COUNT]} parts, first score "
                  f"{score:.4f}, z {z:.0f} mm, segmentation {regs[SEGMENTATION_TIME] / 10:.1f} ms, "
                  f"pose {regs[POSE_TIME] / 10:.1f} ms")
            c.close()
            # Mid-frame: the loop runs the model back to back on the looping recording.
            proc.send_signal(signal.SIGTERM)
            rest, _ = proc.communicate(timeout=60)
            log.append(rest)
        finally:
            if proc.poll() is None:
                proc.kill()
        text = "".join(log)
        self.assertEqual(proc.returncode, 0, text)
        self.assertIn("stopped by signal", text)
        self.assertIn("outputs safe", text)
        segments = sorted(p.name for p in recording.iterdir())
        self.assertTrue(segments, "nothing recorded")
        self.assertFalse([s for s in segments if s.endswith(".open")], segments)  # the segment was closed

    def first_parts_of_the_recording(self):
        """(class, score) of the first part of each of the recording's frames, as replay gives them."""
        out = self.dir / "first-parts"
        if not (out / "predictions.jsonl").exists():
            cfg = self.dir / "first-parts.toml"
            cfg.write_text(CONFIG + "[camera]\n" + INTRINSICS)
            r = edge("replay", "-c", cfg, RECORDING, "-o", out, "--no-overlays")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        views = [json.loads(line) for line in (out / "predictions.jsonl").read_text().splitlines()]
        return [(v["parts"][0]["class"], v["parts"][0]["score"]) for v in views if v["parts"]]

    def start_run(self, cfg):
        proc = subprocess.Popen([EDGE, "run", "-c", cfg], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                cwd=ROOT)
        log, port = [], None
        deadline = time.monotonic() + 60
        while port is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            log.append(line)
            m = re.search(r"modbus tcp on 127\.0\.0\.1:(\d+)", line)
            if m:
                port = int(m.group(1))
        self.assertIsNotNone(port, "".join(log))
        return proc, port, log

    def test_modbus_trigger_handshake_through_the_loop(self):
        cfg = self.dir / "trigger.toml"
        cfg.write_text(CONFIG + f'[camera]\nsource = "replay:{RECORDING}"\nloop = true\npaced = true\n'
                       + INTRINSICS +
                       '[trigger]\nmode = "modbus"\n')
        proc, port, log = self.start_run(cfg)
        try:
            c = ModbusTcpClient("127.0.0.1", port=port)
            self.assertTrue(c.connect())

            def status():
                return c.read_holding_registers(0, 50, slave=1).registers

            def await_bits(bits, clear=0):
                deadline = time.monotonic() + 60
                while time.monotonic() < deadline:
                    r = status()
                    if (r[peer.STATUS] & bits) == bits and not (r[peer.STATUS] & clear):
                        return r
                    time.sleep(0.02)
                self.fail(f"status {status()[peer.STATUS]:#x} never had {bits:#x} without {clear:#x}")

            en = peer.CTL_TRIGGER_ENABLE
            self.assertFalse(c.write_register(peer.CONTROL, en, slave=1).isError())
            await_bits(peer.ST_READY | peer.ST_ONLINE)
            for n in (1, 2):
                c.write_register(peer.CONTROL, en | peer.CTL_TRIGGER, slave=1)
                r = await_bits(peer.ST_RESULT_VALID, peer.ST_BUSY)
                self.assertEqual(peer.u32(r, peer.RESULT_TRIGGER_ID), n)
                self.assertEqual(peer.u32(r, peer.RESULT_ID), n)
                self.assertEqual(r[peer.PART_COUNT], 16)
                c.write_register(peer.CONTROL, en, slave=1)
                c.write_register(peer.CONTROL, en | peer.CTL_RESULT_ACK, slave=1)
                await_bits(peer.ST_READY, peer.ST_RESULT_VALID)
                c.write_register(peer.CONTROL, en, slave=1)
            # Not ready (a result latched, unacknowledged) -> the next trigger is missed and counted.
            c.write_register(peer.CONTROL, en | peer.CTL_TRIGGER, slave=1)
            await_bits(peer.ST_RESULT_VALID, peer.ST_BUSY)
            c.write_register(peer.CONTROL, en, slave=1)
            c.write_register(peer.CONTROL, en | peer.CTL_TRIGGER, slave=1)
            r = status()
            self.assertTrue(r[peer.STATUS] & peer.ST_MISSED)
            self.assertEqual(peer.u32(r, peer.MISSED_TRIGGERS), 1)
            c.close()
            proc.send_signal(signal.SIGTERM)
            rest, _ = proc.communicate(timeout=60)
            log.append(rest)
        finally:
            if proc.poll() is None:
                proc.kill()
        self.assertEqual(proc.returncode, 0, "".join(log))
        self.assertIn("triggers 3", "".join(log))

    def test_the_installed_configuration_refuses_writes_until_write_allow_names_the_plc(self):
        """The configuration the package installs (build/deploy/dfgap-edge.toml), with only what a
        test machine needs changed: a free port on the loopback, the repository's model, a replay."""
        text = INSTALLED_CONFIG.read_text()
        for line in ('bind = "0.0.0.0"', "port = 502", "write_allow = []", "allow = []",
                     'source = "v4l2:/dev/video0"', 'path = "/usr/share/dfgap-edge/dfgap-edge-int8.dfgap"'):
            self.assertIn(line, text)
        text = (text.replace('bind = "0.0.0.0"', 'bind = "127.0.0.1"').replace("port = 502", "port = 0")
                .replace('"/usr/share/dfgap-edge/dfgap-edge-int8.dfgap"', f'"{ROOT}/model/weights/dfgap-edge-int8.dfgap"')
                .replace('source = "v4l2:/dev/video0"', f'source = "replay:{RECORDING}"')
                .replace("loop = false", "loop = true").replace("paced = false", "paced = true"))
        plc_line = 'write_allow = ["127.0.0.1"]'  # docs/deployment.md's line, with the PLC's address
        for name, cfg_text, writes in (("as installed", text, False),
                                       ("with the PLC named", text.replace("write_allow = []", plc_line), True)):
            with self.subTest(name):
                cfg = self.dir / f"installed-{writes}.toml"
                cfg.write_text(cfg_text)
                proc, port, log = self.start_run(cfg)
                try:
                    c = ModbusTcpClient("127.0.0.1", port=port, timeout=5)
                    self.assertTrue(c.connect())
                    rr = c.read_holding_registers(peer.MAP_VERSION, 1, slave=1)
                    self.assertFalse(rr.isError(), rr)
                    self.assertEqual(rr.registers, [1])
                    for rr in (c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1),
                               c.write_registers(peer.CONTROL, [peer.CTL_TRIGGER_ENABLE, 0], slave=1)):
                        if writes:
                            self.assertFalse(rr.isError(), rr)
                        else:
                            self.assertTrue(rr.isError(), rr)
                            self.assertEqual(rr.exception_code, 1)  # ILLEGAL FUNCTION
                    control = c.read_holding_registers(peer.CONTROL, 1, slave=1).registers[0]
                    self.assertEqual(control, peer.CTL_TRIGGER_ENABLE if writes else 0)
                    c.close()
                    proc.send_signal(signal.SIGTERM)
                    rest, _ = proc.communicate(timeout=30)
                    log.append(rest)
                finally:
                    if proc.poll() is None:
                        proc.kill()
                self.assertEqual(proc.returncode, 0, "".join(log))

    def test_overwriting_the_model_file_in_place_while_running_changes_nothing(self):
        """An update copied over the model file in place (truncated, then written) while the service
        runs: the weights it validated at start are its own copy, so it neither crashes (a mapping
        of a truncated file faults with SIGBUS) nor runs on the new bytes."""
        model = self.dir / "overwritten.dfgap"
        model.write_bytes((ROOT / "model/weights/dfgap-edge-int8.dfgap").read_bytes())
        cfg = self.dir / "overwritten.toml"
        cfg.write_text(CONFIG.replace("[model]\n", f'[model]\npath = "{model}"\n') +
                       f'[camera]\nsource = "replay:{RECORDING}"\nloop = true\npaced = true\n' + INTRINSICS)
        proc, port, log = self.start_run(cfg)
        try:
            c = ModbusTcpClient("127.0.0.1", port=port, timeout=5)
            self.assertTrue(c.connect())

            def frames():
                return peer.u32(c.read_holding_registers(FRAMES_PROCESSED, 2, slave=1).registers, 0)

            def first_parts(n, distinct=0):
                """(part count, the first record's words) of n results after the current one, or
                until `distinct` different ones came."""
                seen = []
                last = peer.u32(c.read_holding_registers(peer.RESULT_ID, 2, slave=1).registers, 0)
                deadline = time.monotonic() + 120
                while (len(set(seen)) < distinct if distinct else len(seen) < n) and time.monotonic() < deadline:
                    r = c.read_holding_registers(peer.RESULT_ID, 16, slave=1).registers
                    rid = peer.u32(r, 0)
                    if rid != last:
                        last = rid
                        rec = c.read_holding_registers(peer.INT_RECORDS, 20, slave=1).registers
                        if peer.u32(rec, 0) == rid:  # one snapshot (docs/modbus.md)
                            seen.append((r[peer.PART_COUNT - peer.RESULT_ID], tuple(rec[2:20])))
                    time.sleep(0.01)
                return seen

            deadline = time.monotonic() + 120
            while frames() < 4 and time.monotonic() < deadline:
                time.sleep(0.1)
            before = set(first_parts(0, distinct=4))  # the recording's 4 views
            self.assertEqual(len(before), 4, before)
            with open(model, "r+b") as f:  # in place: the same inode, truncated and rewritten
                f.truncate(0)
                f.write(b"\xa5" * 4096)
            at = frames()
            after = set(first_parts(4))
            self.assertGreater(frames(), at)
            self.assertTrue(after, "no result after the overwrite")
            self.assertLessEqual(after, before, "results changed after the model file was overwritten")
            self.assertIsNone(proc.poll(), "the service died when its model file was overwritten")
            c.close()
            proc.send_signal(signal.SIGTERM)
            rest, _ = proc.communicate(timeout=30)
            log.append(rest)
        finally:
            if proc.poll() is None:
                proc.kill()
        self.assertEqual(proc.returncode, 0, "".join(log))
        print(f"model file overwritten in place at frame {at}: the service went on, {len(after)} distinct results "
              f"after it, all among the {len(before)} before")

    def test_looping_replay_of_unreadable_frames_idles_and_stops_on_sigterm(self):
        # The shipped recording with every payload corrupted (headers and their CRCs intact).
        bad = self.dir / "unreadable.dfrec"
        bad.mkdir()
        frames = 0
        for seg in sorted(RECORDING.iterdir()):
            data = bytearray(seg.read_bytes())
            at = 32
            while at + 64 <= len(data):
                payload = int.from_bytes(data[at + 48:at + 52], "little")
                data[at + 64 + payload // 2] ^= 0x5A
                at += 64 + payload
                frames += 1
            (bad / seg.name).write_bytes(data)
        self.assertEqual(frames, 4)
        cfg = self.dir / "unreadable.toml"
        # A long frame timeout: the stop must not wait for it.
        cfg.write_text(CONFIG + f'[camera]\nsource = "replay:{bad}"\nloop = true\nwidth = 320\nheight = 320\n'
                       'frame_timeout_ms = 20000\n' + INTRINSICS)
        proc, port, log = self.start_run(cfg)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and "none of the 4 frames could be read" not in log[-1]:
                log.append(proc.stdout.readline())
            self.assertIn("none of the 4 frames could be read in a whole pass", log[-1], "".join(log))
            # Idle, not spinning through the recording: well under a core over 1.5 s.
            tick = os.sysconf("SC_CLK_TCK")

            def cpu_s():
                fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
                return (int(fields[11]) + int(fields[12])) / tick

            before = cpu_s()
            time.sleep(1.5)
            used = cpu_s() - before
            self.assertLess(used, 0.5, f"{used:.2f} s of CPU in 1.5 s")
            c = ModbusTcpClient("127.0.0.1", port=port)
            self.assertTrue(c.connect())
            self.assertFalse(c.read_holding_registers(0, 10, slave=1).isError())  # the PLC side still answers
            c.close()
            t0 = time.monotonic()
            proc.send_signal(signal.SIGTERM)
            rest, _ = proc.communicate(timeout=30)
            took = time.monotonic() - t0
            log.append(rest)
        finally:
            if proc.poll() is None:
                proc.kill()
        text = "".join(log)
        self.assertEqual(proc.returncode, 0, text)
        self.assertLess(took, 2.0, text)
        self.assertIn("stopped by signal", text)
        self.assertEqual(text.count("payload CRC mismatch"), 4, text)  # each frame reported once
        print(f"unreadable looping replay: {used:.2f} s CPU in 1.5 s idle, stopped {took:.2f} s after SIGTERM")

    def test_record_then_replay(self):
        out = self.dir / "recorded.dfrec"
        cfg = self.dir / "record.toml"
        cfg.write_text(f'[camera]\nsource = "replay:{RECORDING}"\n')
        r = edge("record", "-c", cfg, "-o", out, "--frames", 3)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("record: 3 frames", r.stdout)
        r = edge("replay", "-c", self.config, out, "-o", self.dir / "recorded-replay", "--no-overlays")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("replay: 3 frames", r.stdout)

    def test_check_config_and_its_errors(self):
        r = edge("check-config", ROOT / "app/edge/example.toml")
        self.assertEqual(r.returncode, 0, r.stderr)
        bad = self.dir / "bad.toml"
        bad.write_text("[modbus]\nport = 70000\n[camera]\nfromat = \"YUYV\"\n")
        r = edge("check-config", bad)
        self.assertEqual(r.returncode, 2)
        self.assertIn(f"{bad}:2:8: modbus.port: must be 0..65535 (is 70000)", r.stderr)
        self.assertIn(f"{bad}:4:10: camera.fromat: unknown key", r.stderr)
        r = edge("run", "-c", bad)
        self.assertEqual(r.returncode, 2)
        self.assertIn("modbus.port", r.stderr)

    def test_check_config_refuses_what_run_refuses(self):
        cases = [
            ('[modbus.rtu]\ndevice = "/dev/null"\ndata_bits = 5\n', ":3:13: modbus.rtu.data_bits: 5: 7 or 8"),
            ('[modbus.rtu]\ndevice = "/dev/null"\ndata_bits = 6\n', ":3:13: modbus.rtu.data_bits: 6: 7 or 8"),
            ('[modbus]\nbind = "0.0.0.0x"\n', ":2:8: modbus.bind: '0.0.0.0x': not an IPv4 address"),
            ('[modbus]\nbind = "::1"\n', ":2:8: modbus.bind: '::1': not an IPv4 address"),
            ('[modbus]\nallow = ["10.0.0.0/33"]\n',
             ":2:9: modbus.allow: client address '10.0.0.0/33': prefix length must be 0..32"),
            ('[modbus]\nwrite_allow = ["127.0.0.1", "plc.local"]\n',
             ":2:15: modbus.write_allow: client address 'plc.local': not an IPv4 address"),
            ('[modbus]\nbyte_timeout_ms = 500\n',
             ":2:19: modbus.byte_timeout_ms: replaced by request_timeout_ms, the deadline for a whole request"),
        ]
        for text, message in cases:
            with self.subTest(text=text):
                cfg = self.dir / "refused.toml"
                cfg.write_text(text)
                checked = edge("check-config", cfg)
                self.assertEqual(checked.returncode, 2, checked.stdout + checked.stderr)
                self.assertIn(f"{cfg}{message}", checked.stderr)
                run = edge("run", "-c", cfg, timeout=60)
                self.assertEqual(run.returncode, 2, run.stdout + run.stderr)
                self.assertIn(f"{cfg}{message}", run.stderr)
        # What both accept: 7 data bits, an address and a network on the lists.
        cfg = self.dir / "accepted.toml"
        cfg.write_text('[modbus]\nbind = "127.0.0.1"\nallow = ["10.0.0.0/8", "127.0.0.1"]\n'
                       'write_allow = ["127.0.0.1"]\n[modbus.rtu]\ndevice = "/dev/null"\ndata_bits = 7\n')
        checked = edge("check-config", cfg)
        self.assertEqual(checked.returncode, 0, checked.stderr)

    def test_every_subcommand_has_help(self):
        for sub in ("run", "replay", "record", "check-config"):
            r = edge(sub, "--help")
            self.assertEqual(r.returncode, 0, sub)
            self.assertIn("Usage", r.stdout)


if __name__ == "__main__":
    unittest.main()
