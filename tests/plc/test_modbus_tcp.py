"""Modbus TCP against real peers: mbpoll and pymodbus read and drive dfgap-plc-demo on
127.0.0.1 (docs/modbus.md). Run by ctest (plc_modbus_tcp) with DFGAP_PLC_DEMO set."""
import re
import resource
import selectors
import socket
import struct
import subprocess
import threading
import time
import unittest

from pymodbus.client import ModbusTcpClient

import peer
from peer import Demo, mbpoll, mbpoll_values

peer.require_tools("mbpoll")


def client(port, **kw):
    c = ModbusTcpClient("127.0.0.1", port=port, timeout=3, retries=0, **kw)
    assert c.connect(), "pymodbus could not connect"
    return c


def regs(c, address, count):
    rr = c.read_holding_registers(address, count, slave=1)
    assert not rr.isError(), f"read {address}+{count}: {rr}"
    return rr.registers


def wait_status(c, want_set, want_clear=0, timeout=5.0):
    deadline = time.monotonic() + timeout
    while True:
        st = regs(c, peer.STATUS, 1)[0]
        if (st & want_set) == want_set and not (st & want_clear):
            return st
        if time.monotonic() > deadline:
            raise AssertionError(f"status {st:#06x}: wanted set {want_set:#x}, clear {want_clear:#x}")
        time.sleep(0.005)


class MbpollReads(unittest.TestCase):
    def test_status_block_and_a_result_in_both_arrays(self):
        with Demo("--trigger-enabled", "--process-ms", "10") as d:
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-r", 10, "-c", 6, "127.0.0.1")
            self.assertEqual(rc, 0, out)
            v = mbpoll_values(out)
            self.assertEqual(int(v[10]), peer.ST_READY | peer.ST_TRIGGER_ENABLED | peer.ST_ONLINE)
            self.assertEqual(v[13], "1")   # map version
            self.assertEqual(v[14], "16")  # max parts
            self.assertEqual(v[15], "0")   # ABCD
            # Trigger (write 3 = TRIGGER_ENABLE | TRIGGER to address 0), then read part 0.
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-r", 0, "127.0.0.1", 3)
            self.assertEqual(rc, 0, out)
            c = client(d.port)
            wait_status(c, peer.ST_RESULT_VALID, peer.ST_BUSY)
            c.close()
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-B", "-t", "4:int", "-r", 1012, "-c", 3,
                             "127.0.0.1")
            self.assertEqual(rc, 0, out)
            v = mbpoll_values(out)
            self.assertEqual([v[1012], v[1014], v[1016]], ["-20000", "-10000", "80000"])  # 0.01 mm
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-B", "-t", "3:float", "-r", 3012, "-c", 3,
                             "127.0.0.1")
            self.assertEqual(rc, 0, out)  # input registers (function 4) read the same words
            v = mbpoll_values(out)
            self.assertEqual([float(v[3012]), float(v[3014]), float(v[3016])], [-200.0, -100.0, 800.0])  # mm

    def test_low_word_first_is_mbpolls_default(self):
        with Demo("--trigger-enabled", "--process-ms", "1", "--word-order", "CDAB") as d:
            mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-r", 0, "127.0.0.1", 3)
            c = client(d.port)
            wait_status(c, peer.ST_RESULT_VALID)
            self.assertEqual(regs(c, peer.WORD_ORDER, 1)[0], 1)
            c.close()
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-t", "4:float", "-r", 3012, "-c", 3,
                             "127.0.0.1")
            v = mbpoll_values(out)
            self.assertEqual([float(v[3012]), float(v[3014]), float(v[3016])], [-200.0, -100.0, 800.0], out)

    def test_exceptions_reach_mbpoll(self):
        with Demo() as d:
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-r", 5000, "-c", 2, "127.0.0.1")
            self.assertNotEqual(rc, 0)
            self.assertIn("Illegal data address", out)
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-r", 10, "127.0.0.1", 1)
            self.assertIn("Illegal data address", out)  # status is read-only
            rc, out = mbpoll("-m", "tcp", "-p", d.port, "-0", "-1", "-t", 0, "-r", 0, "127.0.0.1")
            self.assertIn("Illegal function", out)  # no coils


class PymodbusDecodes(unittest.TestCase):
    def test_every_word_order_gives_the_same_numbers(self):
        for order in ("ABCD", "CDAB", "BADC", "DCBA"):
            with self.subTest(order=order), Demo("--trigger-enabled", "--process-ms", "1", "--word-order", order,
                                                  "--max-parts", "4") as d:
                c = client(d.port)
                c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_TRIGGER, slave=1)
                wait_status(c, peer.ST_RESULT_VALID)
                head = regs(c, peer.RESULT_ID, 17)
                self.assertEqual(peer.u32(head, 0, order), 1)
                self.assertEqual(peer.u32(head, 2, order), 1)  # trigger id
                ints = regs(c, peer.INT_RECORDS, peer.RECORD_USED)
                floats = regs(c, peer.FLOAT_RECORDS, peer.RECORD_USED)
                self.assertEqual(peer.u32(ints, 0, order), 1)
                self.assertEqual(peer.u32(floats, 0, order), 1)
                self.assertEqual(ints[2], floats[2])  # class: a plain word in both arrays
                self.assertEqual(peer.i32(ints, 6, order), 9500)  # score 0.95 in 1e-4
                self.assertAlmostEqual(peer.f32(floats, 6, order), 0.95, places=6)
                for k in range(3):
                    self.assertAlmostEqual(peer.i32(ints, 12 + 2 * k, order) / 100,
                                           peer.f32(floats, 12 + 2 * k, order), places=3)
                c.close()


class Handshake(unittest.TestCase):
    def test_trigger_busy_result_valid_acknowledge(self):
        with Demo("--process-ms", "300", "--parts", "3") as d:
            c = client(d.port)
            st = regs(c, peer.STATUS, 1)[0]
            self.assertEqual(st, peer.ST_ONLINE)  # not ready until the PLC enables triggers
            c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1)
            wait_status(c, peer.ST_READY | peer.ST_TRIGGER_ENABLED)
            for cycle in (1, 2):
                t0 = time.monotonic()
                c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_TRIGGER, slave=1)
                st = regs(c, peer.STATUS, 1)[0]
                self.assertTrue(st & peer.ST_BUSY and st & peer.ST_TRIGGER_ACK, hex(st))
                self.assertFalse(st & (peer.ST_READY | peer.ST_RESULT_VALID), hex(st))
                self.assertEqual(peer.u32(regs(c, peer.TRIGGER_ID, 2), 0), cycle)
                # A second trigger while busy is missed, and counted.
                c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1)
                self.assertEqual(regs(c, peer.STATUS, 1)[0] & peer.ST_TRIGGER_ACK, 0)
                if cycle == 1:
                    c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_TRIGGER, slave=1)
                    c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1)
                    self.assertTrue(regs(c, peer.STATUS, 1)[0] & peer.ST_MISSED)
                    self.assertEqual(peer.u32(regs(c, peer.MISSED_TRIGGERS, 2), 0), 1)
                wait_status(c, peer.ST_RESULT_VALID, peer.ST_BUSY)
                elapsed = time.monotonic() - t0
                self.assertGreaterEqual(elapsed, 0.29)
                # The read procedure: header, then records; every block carries the result id.
                head = regs(c, peer.RESULT_ID, 17)
                rid = peer.u32(head, 0)
                self.assertEqual(rid, cycle)
                self.assertEqual(peer.u32(head, 2), cycle)  # answers this trigger
                count = head[peer.PART_COUNT - peer.RESULT_ID]
                self.assertEqual(count, 3)
                for i in range(count):
                    r = regs(c, peer.INT_RECORDS + i * peer.RECORD_STRIDE, peer.RECORD_USED)
                    self.assertEqual(peer.u32(r, 0), rid)
                    self.assertEqual(r[2], i % 9)  # class
                    self.assertEqual(r[3] & 1, 1)  # valid
                st = regs(c, peer.STATUS, 1)[0]
                self.assertFalse(st & peer.ST_READY)  # latched until acknowledged
                c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_RESULT_ACK, slave=1)
                st = wait_status(c, peer.ST_READY, peer.ST_RESULT_VALID)
                c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE | peer.CTL_CLEAR_ERROR, slave=1)
                c.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1)
                self.assertEqual(regs(c, peer.STATUS, 1)[0] & (peer.ST_MISSED | peer.ST_ERROR), 0)
            c.close()

    def test_heartbeat_counts(self):
        with Demo("--heartbeat-ms", "50") as d:
            c = client(d.port)
            a = regs(c, peer.HEARTBEAT, 1)[0]
            time.sleep(0.5)
            b = regs(c, peer.HEARTBEAT, 1)[0]
            self.assertGreaterEqual((b - a) & 0xFFFF, 5)
            c.close()


class ManyClients(unittest.TestCase):
    def test_200_concurrent_clients(self):
        n, reads = 200, 10
        with Demo("--mode", "continuous", "--period-ms", "5", "--no-latch") as d:  # the default limit
            barrier = threading.Barrier(n)
            latencies, errors = [], []
            lock = threading.Lock()

            def run():
                try:
                    c = client(d.port)
                    barrier.wait(timeout=60)  # all 200 connected at once
                    mine = []
                    for _ in range(reads):
                        t = time.perf_counter()
                        r = regs(c, peer.INT_RECORDS, 125)
                        mine.append(time.perf_counter() - t)
                        if peer.u32(r, 0) == 0:
                            raise AssertionError("no result id in record 0")
                    barrier.wait(timeout=60)  # still all connected
                    c.close()
                    with lock:
                        latencies.extend(mine)
                except Exception as e:  # noqa: BLE001 - reported below
                    with lock:
                        errors.append(repr(e))
                    barrier.abort()

            threads = [threading.Thread(target=run) for _ in range(n)]
            t0 = time.monotonic()
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            wall = time.monotonic() - t0
            self.assertEqual(errors, [])
            self.assertEqual(len(latencies), n * reads)
        self.assertRegex(d.output(), r"tcp accepted 2\d\d, requests 2\d\d\d, exceptions 0, refused 0")
        print(f"\n200 concurrent clients x {reads} reads of 125 registers: {wall:.2f} s; latency ms "
              f"p50 {peer.percentile(latencies, 50) * 1e3:.2f}, p99 {peer.percentile(latencies, 99) * 1e3:.2f}, "
              f"max {max(latencies) * 1e3:.2f}", flush=True)

    def test_allow_list_and_write_permission(self):
        with Demo("--allow", "127.0.0.2", "--allow", "127.0.1.0/24", "--write-allow", "127.0.1.0/24") as d:
            outsider = peer.connect(d.port)  # from 127.0.0.1
            self.assertTrue(peer.closed_by_peer(outsider, 2.0))
            outsider.close()
            reader = client(d.port, source_address=("127.0.0.2", 0))
            self.assertEqual(len(regs(reader, peer.STATUS, 2)), 2)
            rr = reader.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1)
            self.assertTrue(rr.isError())
            self.assertEqual(rr.exception_code, 1)  # ILLEGAL FUNCTION: this client may not write
            writer = client(d.port, source_address=("127.0.1.7", 0))
            self.assertFalse(writer.write_register(peer.CONTROL, peer.CTL_TRIGGER_ENABLE, slave=1).isError())
            self.assertEqual(regs(reader, peer.CONTROL, 1)[0], peer.CTL_TRIGGER_ENABLE)
            reader.close()
            writer.close()

    def test_read_only_server(self):
        with Demo("--read-only") as d:
            c = client(d.port)
            for rr in (c.write_register(peer.CONTROL, 1, slave=1), c.write_registers(peer.CONTROL, [1, 0], slave=1)):
                self.assertTrue(rr.isError())
                self.assertEqual(rr.exception_code, 1)
            self.assertEqual(regs(c, peer.CONTROL, 1)[0], 0)
            c.close()


def served_in(port, timeout=3.0):
    """Seconds from connect to the reply of one read on a new connection."""
    t = time.perf_counter()
    s = peer.connect(port, timeout=timeout)
    s.sendall(peer.mbap(peer.read_pdu(peer.MAP_VERSION, 1)))
    reply = peer.recv_frame(s)
    took = time.perf_counter() - t
    s.close()
    assert reply == (3, bytes([2, 0, 1])), f"no reply to a new client: {reply}"
    return took


class StaleConnections(unittest.TestCase):
    """Idle and half-open connections (a PLC that power-cycled leaves them) never lock a client out."""

    def test_a_new_client_takes_the_longest_idle_slot(self):
        with Demo("--max-connections", "4") as d:
            held = [client(d.port) for _ in range(4)]
            for c in held:
                regs(c, peer.STATUS, 1)
            for i in (0, 1, 3):  # held[2] is now the longest idle
                regs(held[i], peer.STATUS, 1)
            extra = client(d.port)
            self.assertEqual(regs(extra, peer.MAP_VERSION, 1), [1])
            self.assertTrue(peer.closed_by_peer(held[2].socket, 2.0), "the longest-idle connection should go")
            for i in (0, 1, 3):
                self.assertEqual(regs(held[i], peer.MAP_VERSION, 1), [1], f"connection {i} should stay")
            for c in held + [extra]:
                c.close()
        self.assertRegex(d.output(), r"evicted 1\b")

    def test_1100_idle_connections_do_not_lock_a_new_client_out(self):
        n = 1100
        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        if soft < n + 100:
            resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 4096), hard))
        with Demo() as d:  # the defaults
            t0 = time.monotonic()
            held = [peer.connect(d.port) for _ in range(n)]
            opened = time.monotonic() - t0
            first = served_in(d.port, timeout=5 * peer.TIME_SCALE)  # while the server may still be taking the 1100
            # Held: the server has taken every one, and closed those that made room (256 slots).
            sel = selectors.DefaultSelector()
            for s in held:
                sel.register(s, selectors.EVENT_READ)
            dropped, deadline = 0, time.monotonic() + 10 * peer.TIME_SCALE
            while dropped < n - 256 and time.monotonic() < deadline:
                for key, _ in sel.select(timeout=0.5):
                    sel.unregister(key.fileobj)
                    dropped += 1
            caught_up = time.monotonic() - t0
            sel.close()
            later = [served_in(d.port) for _ in range(20)]
            for s in held:
                s.close()
            print(f"\n{n} connections opened in {opened:.2f} s; a new client right after served in "
                  f"{first * 1e3:.1f} ms; the server held 256 and had dropped {dropped} idle ones "
                  f"{caught_up:.2f} s after the first connect; then 20 new clients: max "
                  f"{max(later) * 1e3:.1f} ms", flush=True)
            self.assertGreaterEqual(dropped, n - 256)
            self.assertLess(max(later), 0.1 * peer.TIME_SCALE)
            self.assertLess(first, 1.0 * peer.TIME_SCALE)
        m = re.search(r"tcp accepted (\d+), .*evicted (\d+)", d.output())
        self.assertIsNotNone(m, d.output())
        self.assertEqual(int(m.group(1)), n + 21)
        self.assertGreaterEqual(int(m.group(2)), n - 256)  # 256 slots by default: the others made room

    def test_idle_connections_are_dropped(self):
        with Demo("--idle-timeout-s", "1") as d:
            s = peer.connect(d.port)
            t = time.monotonic()
            self.assertTrue(peer.closed_by_peer(s, 5.0), "an idle client should be dropped")
            took = time.monotonic() - t
            s.close()
            self.assertGreater(took, 0.9)
            self.assertLess(took, 2.0)
        self.assertRegex(d.output(), r"dropped: idle 1\b")

    def test_keepalive_is_on(self):
        with Demo() as d:
            c = client(d.port)
            regs(c, peer.STATUS, 1)
            # ss -o prints the server socket's timer: keepalive, due within the 10 s idle time.
            out = subprocess.run(["ss", "-tnoH", "state", "established", f"( sport = :{d.port} )"],
                                 capture_output=True, text=True, check=True).stdout
            c.close()
        self.assertRegex(out, r"timer:\(keepalive,\d+(\.\d+)?(ms|sec),0\)", out)

    def test_a_dribbling_client_is_dropped_at_the_request_deadline(self):
        with Demo() as d:  # request_timeout_ms 1000 by default
            frame = peer.mbap(peer.read_pdu(peer.STATUS, 4))
            s = peer.connect(d.port)
            t = time.monotonic()
            sent, closed = 0, False
            for b in frame:
                try:
                    s.sendall(bytes([b]))
                except (BrokenPipeError, ConnectionResetError):
                    closed = True
                    break
                sent += 1
                if peer.closed_by_peer(s, 0.4):  # one byte every 400 ms, listening meanwhile
                    closed = True
                    break
            took = time.monotonic() - t
            s.close()
            self.assertLess(served_in(d.port), 0.1)  # nobody else waited on it
            print(f"\na client sending one byte every 400 ms dropped after {took:.2f} s and {sent} of "
                  f"{len(frame)} bytes (request deadline 1 s)", flush=True)
            self.assertTrue(closed, "the dribbling client was never dropped")
            self.assertGreater(took, 0.95)
            self.assertLess(took, 1.5)
        self.assertRegex(d.output(), r"timeout 1\b")


class SlowAndStalledClients(unittest.TestCase):
    def _latencies(self, port, n=200):
        c = client(port)
        out = []
        for _ in range(n):
            t = time.perf_counter()
            regs(c, peer.RESULT_ID, 100)
            out.append(time.perf_counter() - t)
        c.close()
        return out

    def test_a_half_frame_does_not_delay_another_client(self):
        for cut in (5, 9):  # inside the MBAP header; after the function code
            with self.subTest(bytes_sent=cut):
                self._stall(cut)

    def _stall(self, cut):
        # The request deadline (3 s) is long against the reads, so the reads below happen while the
        # stalled client is still connected; their latency is what the stall costs others.
        with Demo("--request-timeout-ms", "3000") as d:
            baseline = self._latencies(d.port)
            stalled = peer.connect(d.port)
            frame = peer.mbap(peer.read_pdu(peer.STATUS, 4))
            stalled.sendall(frame[:cut])  # part of a 12-byte request, then silence
            t_stall = time.monotonic()
            during = self._latencies(d.port)
            reads_took = time.monotonic() - t_stall
            self.assertFalse(peer.closed_by_peer(stalled, 0.001), "dropped before the reads were done")
            closed = peer.closed_by_peer(stalled, 10.0)
            dropped_after = time.monotonic() - t_stall
            stalled.close()
            print(f"\nwhile a client stalls after {cut} of 12 bytes, another's 200 reads of 100 registers "
                  f"({reads_took:.2f} s): latency ms p50 {peer.percentile(during, 50) * 1e3:.3f}, "
                  f"p99 {peer.percentile(during, 99) * 1e3:.3f}, max {max(during) * 1e3:.3f} "
                  f"(alone: p50 {peer.percentile(baseline, 50) * 1e3:.3f}, max {max(baseline) * 1e3:.3f}); "
                  f"stalled client dropped after {dropped_after:.2f} s (request deadline 3 s)", flush=True)
            self.assertTrue(closed, "the stalled client should be dropped at the request deadline")
            self.assertGreaterEqual(dropped_after, 2.9)
            # Bounds for a loaded machine: far below the 3 s a serialised server would add.
            self.assertLess(peer.percentile(during, 99), 0.25)
            self.assertLess(max(during), 1.0)

    def test_a_client_that_stops_reading_does_not_delay_another(self):
        with Demo("--send-timeout-ms", "300") as d:
            hog = peer.connect(d.port)
            hog.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            request = peer.mbap(peer.read_pdu(peer.INT_RECORDS, 125))
            hog.settimeout(5)
            sent = 0
            try:  # requests without reading the 259-byte replies, until the pipes are full
                for _ in range(20000):
                    hog.sendall(request)
                    sent += 1
            except (socket.timeout, ConnectionResetError, BrokenPipeError):
                pass  # full, or the server has already dropped it
            during = self._latencies(d.port)
            print(f"\nwith a client that stopped reading ({sent} requests queued), another's 200 reads: latency ms "
                  f"p50 {peer.percentile(during, 50) * 1e3:.3f}, max {max(during) * 1e3:.3f}", flush=True)
            self.assertLess(max(during), 1.0)
            time.sleep(0.6)  # past the send timeout: the server has given up on the hog
            hog.close()
            self.assertTrue(d.alive())
        self.assertRegex(d.output(), r"not reading 1\b")


class MalformedFrames(unittest.TestCase):
    def exchange(self, port, frame):
        s = peer.connect(port)
        s.sendall(frame)
        reply = peer.recv_frame(s)
        return s, reply

    def expect_exception(self, port, pdu, function, code, still_usable=True):
        s, reply = self.exchange(port, peer.mbap(pdu))
        self.assertEqual(reply, (function | 0x80, bytes([code])), pdu.hex())
        if still_usable:  # the stream stays in step: a good request gets a good reply
            s.sendall(peer.mbap(peer.read_pdu(peer.MAP_VERSION, 1), transaction=2))
            self.assertEqual(peer.recv_frame(s), (3, bytes([2, 0, 1])), pdu.hex())
        s.close()

    def test_illegal_function(self):
        with Demo() as d:
            self.expect_exception(d.port, bytes([0x01, 0, 0, 0, 1]), 0x01, 1)  # read coils
            self.expect_exception(d.port, bytes([0x02, 0, 0, 0, 1]), 0x02, 1)  # discrete inputs
            self.expect_exception(d.port, bytes([0x05, 0, 0, 0xFF, 0]), 0x05, 1)  # write coil
            self.expect_exception(d.port, bytes([0x2B, 0x0E, 0x01, 0x00]), 0x2B, 1)  # device identification
            self.expect_exception(d.port, bytes([0x11]), 0x11, 1)  # report server id
            self.expect_exception(d.port, bytes([0x17, 0, 0, 0, 1, 0, 0, 0, 1, 2, 0, 1]), 0x17, 1)
            self.expect_exception(d.port, bytes([0x64, 1, 2, 3, 4, 5, 6]), 0x64, 1)  # unknown, with a body

    def test_illegal_address_and_value(self):
        with Demo("--max-parts", "4") as d:
            size = 3000 + 4 * 120
            self.expect_exception(d.port, peer.read_pdu(size, 1), 3, 2)
            self.expect_exception(d.port, peer.read_pdu(size - 1, 2), 3, 2)
            self.expect_exception(d.port, peer.read_pdu(65535, 2, function=4), 4, 2)
            self.expect_exception(d.port, peer.read_pdu(0, 0), 3, 3)
            self.expect_exception(d.port, peer.read_pdu(0, 126), 3, 3)
            self.expect_exception(d.port, struct.pack(">BHH", 6, peer.STATUS, 1), 6, 2)  # status is read-only
            self.expect_exception(d.port, struct.pack(">BHH", 6, 5, 0), 6, 2)  # reserved control word
            self.expect_exception(d.port, struct.pack(">BHH", 6, peer.CONTROL, 0x0100), 6, 3)  # reserved bit
            self.expect_exception(d.port, struct.pack(">BHH", 6, peer.CLASS_FILTER, 0x0200), 6, 3)  # class 9
            self.expect_exception(d.port, struct.pack(">BHHBHHH", 16, 0, 3, 6, 1, 0, 0), 16, 2)  # past control
            self.expect_exception(d.port, struct.pack(">BHHBHH", 16, 0, 2, 3, 1, 0)[:-1] + b"\0", 16, 3)  # count
            # A correct two-word write still works.
            s, reply = self.exchange(d.port, peer.mbap(struct.pack(">BHHBHH", 16, 0, 2, 4, 1, 0x01FF)))
            self.assertEqual(reply, (16, struct.pack(">HH", 0, 2)))
            s.close()

    def test_broken_frames_close_only_their_connection(self):
        with Demo() as d:
            good = peer.connect(d.port)
            cases = {
                "protocol id 1": peer.mbap(peer.read_pdu(0, 1), protocol=1),
                "length shorter than the frame": peer.mbap(peer.read_pdu(0, 1), length=3),
                "length 0": peer.mbap(peer.read_pdu(0, 1), length=0),
                "byte count beyond the largest frame": struct.pack(">HHHB", 1, 0, 7, 1) + bytes([16, 0, 0, 0, 125, 250]),
                "garbage": bytes(range(256)) * 2,
            }
            for name, frame in cases.items():
                with self.subTest(name):
                    s = peer.connect(d.port)
                    s.sendall(frame)
                    self.assertTrue(peer.closed_by_peer(s, 3.0), name)
                    s.close()
                    good.sendall(peer.mbap(peer.read_pdu(peer.MAP_VERSION, 1)))
                    self.assertEqual(peer.recv_frame(good), (3, bytes([2, 0, 1])))
            good.close()
            self.assertTrue(d.alive())

    def test_clients_that_vanish_mid_reply_do_not_kill_the_server(self):
        with Demo() as d:
            for _ in range(50):  # SIGPIPE is ignored; writes to reset sockets fail quietly
                s = peer.connect(d.port)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                s.sendall(peer.mbap(peer.read_pdu(peer.INT_RECORDS, 125)) * 20)
                s.close()  # RST
            time.sleep(0.2)
            self.assertTrue(d.alive())
            c = client(d.port)
            self.assertEqual(regs(c, peer.MAP_VERSION, 1), [1])
            c.close()


if __name__ == "__main__":
    unittest.main()
