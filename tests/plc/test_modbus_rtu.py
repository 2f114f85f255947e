"""Modbus RTU against real peers over a socat pseudo-terminal pair: dfgap-plc-demo serves one
end, mbpoll and pymodbus's serial client talk on the other (docs/modbus.md). Run by ctest
(plc_modbus_rtu) with DFGAP_PLC_DEMO set."""
import os
import signal
import subprocess
import tempfile
import time
import unittest

from pymodbus.client import ModbusSerialClient

import peer
from peer import Demo, crc16, mbpoll, mbpoll_values

peer.require_tools("mbpoll", "socat")


class PtyPair:
    """socat joins two pseudo-terminals: what is written to one is read from the other."""

    def __enter__(self):
        self.dir = tempfile.TemporaryDirectory()
        self.server = os.path.join(self.dir.name, "server")
        self.client = os.path.join(self.dir.name, "client")
        self.proc = subprocess.Popen(["socat", f"pty,raw,echo=0,link={self.server}",
                                      f"pty,raw,echo=0,link={self.client}"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 10
        while not (os.path.exists(self.server) and os.path.exists(self.client)):
            if time.monotonic() > deadline or self.proc.poll() is not None:
                raise RuntimeError("socat made no pty pair: " + self.proc.stderr.read().decode())
            time.sleep(0.02)
        return self

    def __exit__(self, *exc):
        self.proc.terminate()
        self.proc.wait()
        self.proc.stderr.close()
        self.dir.cleanup()
        return False


def serial_client(path, **kw):
    # Parity "N" on the client end whatever the server uses: a pty carries bytes, not bits, and
    # recent kernels keep no PARENB on a pty, so pyserial's second tcsetattr with PARENB set fails
    # with EINVAL (libmodbus and mbpoll set the port once and are not affected).
    c = ModbusSerialClient(port=path, baudrate=kw.pop("baudrate", 19200), parity=kw.pop("parity", "N"),
                           stopbits=kw.pop("stopbits", 1), bytesize=8, timeout=1, retries=0, **kw)
    assert c.connect(), "pymodbus could not open " + path
    return c


def regs(c, address, count, slave=1):
    rr = c.read_holding_registers(address, count, slave=slave)
    assert not rr.isError(), f"read {address}+{count}: {rr}"
    return rr.registers


class Rtu(unittest.TestCase):
    def test_mbpoll_reads_and_gets_exceptions(self):
        with PtyPair() as pty, Demo("--rtu", pty.server, tcp=False) as d:
            common = ["-m", "rtu", "-b", 19200, "-P", "even", "-a", 1, "-0", "-1"]
            rc, out = mbpoll(*common, "-r", 10, "-c", 6, pty.client)
            self.assertEqual(rc, 0, out)
            v = mbpoll_values(out)
            self.assertEqual(int(v[10]), peer.ST_ONLINE)
            self.assertEqual((v[13], v[14], v[15]), ("1", "16", "0"))
            rc, out = mbpoll(*common, "-r", 5000, "-c", 2, pty.client)
            self.assertIn("Illegal data address", out)
            rc, out = mbpoll(*common, "-t", 0, "-r", 0, pty.client)
            self.assertIn("Illegal function", out)
            # Another slave's address: nobody answers, and the line is fine afterwards.
            rc, out = mbpoll("-m", "rtu", "-b", 19200, "-P", "even", "-a", 7, "-0", "-1", "-o", "0.3", "-r", 10,
                             pty.client)
            self.assertNotEqual(rc, 0)
            self.assertIn("timed out", out.lower())
            rc, out = mbpoll(*common, "-r", 13, pty.client)
            self.assertEqual(mbpoll_values(out)[13], "1", out)
        self.assertIn("modbus rtu on " + pty.server + ", 19200 8E1, slave 1", d.output())

    def test_handshake_with_pymodbus(self):
        # Processing takes 1 s so that BUSY is still up when the next request arrives: with 100 ms
        # the check failed once on a machine loaded with builds (the read came after the result).
        with PtyPair() as pty, Demo("--rtu", pty.server, "--slave", "17", "--baud", "115200", "--parity", "N",
                                     "--stop-bits", "2", "--process-ms", "1000", tcp=False) as d:
            c = serial_client(pty.client, baudrate=115200, parity="N", stopbits=2)
            c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=17)
            self.assertTrue(regs(c, peer.STATUS, 1, 17)[0] & peer.ST_READY)
            c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_TRIGGER, slave=17)
            st = regs(c, peer.STATUS, 1, 17)[0]
            self.assertTrue(st & peer.ST_BUSY, hex(st))
            deadline = time.monotonic() + 10
            while not regs(c, peer.STATUS, 1, 17)[0] & peer.ST_RESULT_VALID:
                self.assertLess(time.monotonic(), deadline)
                time.sleep(0.01)
            head = regs(c, peer.RESULT_ID, 17, 17)
            self.assertEqual(peer.u32(head, 0), 1)
            self.assertEqual(head[peer.PART_COUNT - peer.RESULT_ID], 3)
            rec = regs(c, peer.FLOAT_RECORDS, peer.RECORD_USED, 17)
            self.assertEqual(peer.u32(rec, 0), 1)
            self.assertAlmostEqual(peer.f32(rec, 12 + 4), 800.0)  # z of part 0, mm
            c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_RESULT_ACK, slave=17)
            self.assertFalse(regs(c, peer.STATUS, 1, 17)[0] & peer.ST_RESULT_VALID)
            c.close()
        self.assertIn("115200 8N2, slave 17", d.output())

    def test_broadcast_writes_are_applied_silently(self):
        with PtyPair() as pty, Demo("--rtu", pty.server, tcp=False) as d:
            c = serial_client(pty.client)
            line = c.socket  # pymodbus's pyserial port, for raw frames
            line.timeout = 0.3
            frame = bytes([0, 6, 0, 0, 0, 1])  # slave 0: TRIGGER_ENABLE
            line.write(frame + crc16(frame))
            self.assertEqual(line.read(8), b"")  # no reply to a broadcast
            frame = bytes([0, 6, 0, 10, 0, 1])  # an illegal broadcast: no exception either
            line.write(frame + crc16(frame))
            self.assertEqual(line.read(5), b"")
            self.assertEqual(regs(c, peer.CONTROL, 1), [peer.CTL_TRIGGER_ENABLE])
            c.close()
            self.assertTrue(d.alive())

    def test_bad_crc_and_cut_frames_are_dropped(self):
        with PtyPair() as pty, Demo("--rtu", pty.server, tcp=False) as d:
            c = serial_client(pty.client)
            line = c.socket
            line.timeout = 0.3
            frame = bytes([1, 3, 0, 13, 0, 1])
            line.write(frame + b"\x00\x00")  # wrong CRC
            self.assertEqual(line.read(7), b"")
            line.write(frame[:4])  # cut short: the byte timeout ends it
            self.assertEqual(line.read(7), b"")
            time.sleep(0.2)
            line.write(frame + crc16(frame))
            reply = line.read(7)
            self.assertEqual(reply[:5], bytes([1, 3, 2, 0, 1]))
            self.assertEqual(reply[5:], crc16(reply[:5]))
            # Another slave's request right before ours: ours is still answered. A pty has no line
            # timing: the server sees the gap between the two only if it reads the first before the
            # second arrives, so the pause is long against a loaded machine's scheduling (10 ms
            # failed at load 8), not against the 1.75 ms frame gap.
            other = bytes([9, 3, 0, 13, 0, 1])
            line.write(other + crc16(other))
            time.sleep(0.3)
            line.write(frame + crc16(frame))
            self.assertEqual(line.read(7)[:5], bytes([1, 3, 2, 0, 1]))
            c.close()
        self.assertRegex(d.output(), r"rtu requests 2, exceptions 0, bad frames 2")

    def test_stop_is_heard_on_a_line_that_never_falls_silent(self):
        # At 300 baud a frame gap is 128 ms: a loaded machine's scheduling pauses in the noise stay
        # shorter than that, so the line never falls silent for the server (a pty carries bytes at
        # any speed; only the server's gap follows the baud rate).
        with PtyPair() as pty, Demo("--rtu", pty.server, "--baud", "300", tcp=False) as d:
            def noise():
                # cat writes zeros as fast as the line takes them: never a frame gap of silence.
                with open(pty.client, "wb", buffering=0) as line:
                    return subprocess.Popen(["cat", "/dev/zero"], stdout=line)

            cat = noise()
            try:
                time.sleep(1.0)
                self.assertTrue(d.alive())
            finally:
                cat.terminate()
                cat.wait()
            # Quiet again: the server skipped the noise and still answers.
            time.sleep(0.3)
            c = serial_client(pty.client, baudrate=300)  # mbpoll goes no lower than 1200
            self.assertEqual(regs(c, 13, 1), [1])
            c.close()
            cat = noise()
            try:
                time.sleep(0.5)
                t0 = time.monotonic()
                d.proc.send_signal(signal.SIGTERM)
                try:
                    d.proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    pass
                took = time.monotonic() - t0
            finally:
                cat.terminate()
                cat.wait()
            self.assertLess(took, 2.0, "dfgap-plc-demo took %.1f s to stop on a noisy line" % took)
            self.assertEqual(d.proc.returncode, 0)
        self.assertRegex(d.output(), r"rtu requests 1, exceptions 0, bad frames [1-9]")

    def test_rs485_mode_on_a_driver_without_it_is_a_setup_error(self):
        with PtyPair() as pty:
            p = subprocess.run([peer.DEMO, "--no-tcp", "--rtu", pty.server, "--rs485"], capture_output=True,
                               text=True, timeout=20)
            self.assertEqual(p.returncode, 1)
            self.assertIn("no RS-485 mode", p.stderr)
            p = subprocess.run([peer.DEMO, "--no-tcp", "--rtu", pty.server + ".missing"], capture_output=True,
                               text=True, timeout=20)
            self.assertEqual(p.returncode, 1)
            self.assertIn("cannot open", p.stderr)


if __name__ == "__main__":
    unittest.main()
