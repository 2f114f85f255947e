"""Helpers for the Modbus peer tests: start dfgap-plc-demo, talk to it with mbpoll, pymodbus
(Debian's python3-pymodbus) and raw sockets, and decode the register map (docs/modbus.md)."""
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import threading
import time

DEMO = os.environ.get("DFGAP_PLC_DEMO", "")
# How much slower than a release build the server runs: deploy/sanitize.sh sets it for the
# sanitizer builds. Waits for the server to catch up scale with it; the deadlines it enforces do not.
TIME_SCALE = float(os.environ.get("DFGAP_TIME_SCALE", "1"))

# Addresses and bits of docs/modbus.md (hal/plc/register_map.h).
CONTROL, CLASS_FILTER = 0, 1
STATUS, ERROR_CODE, HEARTBEAT, MAP_VERSION, MAX_PARTS, WORD_ORDER = 10, 11, 12, 13, 14, 15
TRIGGER_ID, MISSED_TRIGGERS, RESULTS_REPLACED = 16, 18, 20
RESULT_ID, RESULT_TRIGGER_ID, FRAME_SEQ, CAPTURE_MS, LATENCY_US = 32, 34, 36, 38, 40
PART_COUNT, PARTS_DETECTED = 46, 47
INT_RECORDS, FLOAT_RECORDS, RECORD_STRIDE, RECORD_USED = 1000, 3000, 120, 104
CTL_TRIGGER_ENABLE, CTL_TRIGGER, CTL_RESULT_ACK, CTL_CLEAR_ERROR = 1, 2, 4, 8
ST_READY, ST_BUSY, ST_TRIGGER_ACK, ST_RESULT_VALID = 1, 2, 4, 8
ST_MISSED, ST_ERROR, ST_TRIGGER_ENABLED, ST_ONLINE = 16, 32, 64, 128


def require_tools(*names):
    """The peers are part of the project's packages (deploy/debian-packages.txt): missing ones
    mean deploy/setup.sh did not run, which is a failure, not a reason to skip."""
    missing = [n for n in names if shutil.which(n) is None]
    if missing:
        raise RuntimeError(f"missing {', '.join(missing)}: run deploy/setup.sh")
    if not DEMO or not os.access(DEMO, os.X_OK):
        raise RuntimeError("DFGAP_PLC_DEMO must name the built dfgap-plc-demo (ctest sets it)")


class Demo:
    """dfgap-plc-demo on 127.0.0.1 and a free port; stopped with SIGTERM on exit."""

    def __init__(self, *args, tcp=True):
        self.args = list(args)
        self.tcp = tcp
        self.port = None
        self.lines = []
        self.proc = None
        self._drainer = None

    def __enter__(self):
        cmd = [DEMO] + (["--port", "0"] if self.tcp else ["--no-tcp"]) + self.args
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line.rstrip("\n"))
            m = re.search(r"modbus tcp on [\d.]+:(\d+)", line)
            if m:
                self.port = int(m.group(1))
            if "online" in line:
                self._drainer = threading.Thread(target=self._drain, daemon=True)
                self._drainer.start()
                return self
        self.proc.kill()
        self.proc.wait()
        self.proc.stdout.close()
        raise RuntimeError("dfgap-plc-demo did not come up: " + " | ".join(self.lines))

    def _drain(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def alive(self):
        return self.proc.poll() is None

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._drainer.join(timeout=5)  # it ends at EOF, with the last lines read
        self.proc.stdout.close()
        return False

    def output(self):
        return "\n".join(self.lines)


def mbpoll(*args, timeout=20):
    """Runs mbpoll; returns (exit status, stdout + stderr)."""
    p = subprocess.run(["mbpoll", *map(str, args)], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def mbpoll_values(text):
    """{reference: value text} from mbpoll's '[ref]: \\tvalue' lines."""
    return {int(m.group(1)): m.group(2).strip() for m in re.finditer(r"^\[(\d+)\]:\s+(.*)$", text, re.M)}


def mbap(pdu, transaction=1, unit=1, protocol=0, length=None):
    """A Modbus TCP frame; length defaults to the true one (unit id + PDU)."""
    return struct.pack(">HHHB", transaction, protocol, len(pdu) + 1 if length is None else length, unit) + pdu


def read_pdu(address, count, function=3):
    return struct.pack(">BHH", function, address, count)


def crc16(frame):
    """Modbus RTU's CRC of a frame, as the two bytes that end it."""
    crc = 0xFFFF
    for b in frame:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return struct.pack("<H", crc)


def connect(port, timeout=3.0, source=None):
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout, source_address=source)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def recv_frame(s):
    """One Modbus TCP reply: (function, payload bytes) or None when the server closed."""
    head = _recv_exact(s, 8)
    if head is None:
        return None
    _, _, length, _, function = struct.unpack(">HHHBB", head)
    body = _recv_exact(s, length - 2) if length > 2 else b""
    return function, body


def _recv_exact(s, n):
    data = b""
    while len(data) < n:
        try:
            chunk = s.recv(n - len(data))
        except (ConnectionResetError, socket.timeout):
            return None
        if not chunk:
            return None
        data += chunk
    return data


def closed_by_peer(s, within):
    """True when the server closes s (recv returns EOF or reset) within `within` seconds."""
    s.settimeout(within)
    try:
        return s.recv(1) == b""
    except ConnectionResetError:
        return True
    except socket.timeout:
        return False


# 32-bit values of the map, in each word order (docs/modbus.md).
def join32(w0, w1, order="ABCD"):
    b = struct.pack(">HH", w0, w1)
    a, bb, c, d = b[0], b[1], b[2], b[3]
    if order == "ABCD":
        raw = bytes([a, bb, c, d])
    elif order == "CDAB":
        raw = bytes([c, d, a, bb])
    elif order == "BADC":
        raw = bytes([bb, a, d, c])
    else:  # DCBA
        raw = bytes([d, c, bb, a])
    return raw


def u32(regs, i, order="ABCD"):
    return struct.unpack(">I", join32(regs[i], regs[i + 1], order))[0]


def i32(regs, i, order="ABCD"):
    return struct.unpack(">i", join32(regs[i], regs[i + 1], order))[0]


def f32(regs, i, order="ABCD"):
    return struct.unpack(">f", join32(regs[i], regs[i + 1], order))[0]


def percentile(values, p):
    v = sorted(values)
    return v[min(len(v) - 1, int(round(p / 100 * (len(v) - 1))))]
