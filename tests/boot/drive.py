"""The host side of the boot test (tests/boot/boot_test.sh): boots the emulated machine, follows
the service's systemd state on the guest reporter's serial port (tests/boot/image/report.sh),
reads the register map with a real Modbus TCP client (pymodbus) through qemu's port forward, and
sends SIGSTOP through the reporter to see the watchdog restart the service. Prints BOOT-MEASURE
lines; exit 0 when every check held, 1 otherwise."""
import argparse
import os
import queue
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "plc"))
import peer  # noqa: E402  (addresses of docs/modbus.md, u32)
from pymodbus.client import ModbusTcpClient  # noqa: E402
from pymodbus.exceptions import ModbusException  # noqa: E402

FRAMES_PROCESSED = 22
GUEST_MODBUS_PORT = 502  # the shipped configuration's


class Failed(Exception):
    pass


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Guest:
    """qemu with the console in a file and the reporter's port on a unix socket."""

    def __init__(self, args, port):
        self.dir = Path(args.dir)
        self.console = self.dir / "console.log"
        self.ctl_path = self.dir / "ctl.sock"
        self.lines = queue.Queue()
        self.state = {}
        self.history = []
        cmd = ["qemu-system-x86_64", "-accel", "tcg", "-cpu", "max", "-m", "2048", "-smp", "2",
               "-machine", "q35", "-display", "none", "-monitor", "none", "-no-reboot",
               "-kernel", args.kernel, "-initrd", args.initrd,
               "-append", "console=ttyS0 root=/dev/vda rw panic=-1 systemd.show_status=1",
               "-drive", f"file={args.disk},format=qcow2,if=virtio",
               "-netdev", f"user,id=n0,hostfwd=tcp:127.0.0.1:{port}-:{GUEST_MODBUS_PORT}",
               "-device", "virtio-net-pci,netdev=n0",
               "-serial", f"file:{self.console}",
               "-chardev", f"socket,id=ctl,path={self.ctl_path},server=on,wait=off", "-serial", "chardev:ctl"]
        self.start = time.monotonic()
        self.qemu = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 30
        while not self.ctl_path.exists():
            if self.qemu.poll() is not None or time.monotonic() > deadline:
                raise Failed("qemu did not start: " + self.qemu.stdout.read())
            time.sleep(0.1)
        self.ctl = socket.socket(socket.AF_UNIX)
        self.ctl.connect(str(self.ctl_path))
        threading.Thread(target=self._read, daemon=True).start()

    def elapsed(self):
        return time.monotonic() - self.start

    def _read(self):
        buf = b""
        while True:
            data = self.ctl.recv(4096)
            if not data:
                self.lines.put(None)
                return
            buf += data
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                self.lines.put(line.decode(errors="replace").rstrip("\r"))

    def send(self, command):
        self.ctl.sendall(command.encode() + b"\n")

    def next_line(self, deadline):
        """The reporter's next line (the state parsed when it is one), None at the deadline."""
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        try:
            line = self.lines.get(timeout=left)
        except queue.Empty:
            return None
        if line is None:
            raise Failed(f"the guest's reporter went away at {self.elapsed():.0f} s (qemu exit {self.qemu.poll()})")
        print(f"[{self.elapsed():6.1f}] {line}", flush=True)
        if line.startswith("BOOT: state "):
            fields = line.split(" ", 3)[3]
            self.state = dict(f.split("=", 1) for f in fields.split("|") if "=" in f)
            self.history.append((time.monotonic(), dict(self.state)))
        return line

    def ask(self, command, prefix, timeout):
        """The reporter's answer to a command: its first line starting with prefix."""
        self.send(command)
        deadline = time.monotonic() + timeout
        while True:
            line = self.next_line(deadline)
            if line is None and time.monotonic() >= deadline:
                raise Failed(f"no answer to {command} in {timeout} s")
            if line and line.startswith(prefix):
                return line

    def wait_state(self, what, until, timeout):
        deadline = time.monotonic() + timeout
        while not until(self.state):
            if self.next_line(deadline) is None and time.monotonic() >= deadline:
                raise Failed(f"{what}: not within {timeout} s; last state {self.state}")
        return time.monotonic()

    def stop(self):
        try:
            self.send("poweroff")
            self.qemu.wait(timeout=90)
        except (OSError, subprocess.TimeoutExpired):
            self.qemu.kill()
            self.qemu.wait()


def running(st):
    return st.get("ActiveState") == "active" and st.get("SubState") == "running"


def read_status(client):
    """Registers 0-49, or None while the server does not answer (not listening yet, a connection
    reset by the forward while the service restarts)."""
    try:
        if not client.connected and not client.connect():
            return None
        r = client.read_holding_registers(0, 50, slave=1)
    except (ModbusException, OSError):
        client.close()
        return None
    if r.isError():
        client.close()
        return None
    return r.registers


def stage_ms(word):
    """A stage-time word (0.1 ms, saturating: under emulation a frame takes longer than it holds)."""
    return "over 6553 ms" if word == 65535 else f"{word / 10:.0f} ms"


def check_modbus(port, timeout):
    """Read from the host through the port forward: map version 1, then the heartbeat and
    FRAMES_PROCESSED advancing past their first values with ONLINE set; returns the frame count."""
    deadline = time.monotonic() + timeout
    client = ModbusTcpClient("127.0.0.1", port=port, timeout=10)
    try:
        first = None
        while first is None:
            first = read_status(client)
            if first is None:
                if time.monotonic() > deadline:
                    raise Failed(f"no Modbus TCP answer on 127.0.0.1:{port} (guest port {GUEST_MODBUS_PORT}) "
                                 f"in {timeout} s")
                time.sleep(1)
        t0 = time.monotonic()
        if first[peer.MAP_VERSION] != 1:
            raise Failed(f"MAP_VERSION {first[peer.MAP_VERSION]}, expected 1")
        regs = first
        while True:
            regs = read_status(client) or regs
            frames = peer.u32(regs, FRAMES_PROCESSED)
            beats = (regs[peer.HEARTBEAT] - first[peer.HEARTBEAT]) % 65536
            if frames > peer.u32(first, FRAMES_PROCESSED) and beats > 0 and regs[peer.STATUS] & peer.ST_ONLINE:
                print(f"BOOT-MEASURE modbus: heartbeat +{beats} in {time.monotonic() - t0:.1f} s, frames processed "
                      f"{peer.u32(first, FRAMES_PROCESSED)} -> {frames}, result id {peer.u32(regs, peer.RESULT_ID)}, "
                      f"status 0x{regs[peer.STATUS]:02x}, segmentation {stage_ms(regs[28])}, pose {stage_ms(regs[29])}",
                      flush=True)
                return frames
            if time.monotonic() > deadline:
                raise Failed(f"over Modbus: frames processed {peer.u32(first, FRAMES_PROCESSED)} -> {frames}, heartbeat +{beats}, "
                             f"status 0x{regs[peer.STATUS]:02x}, error {regs[peer.ERROR_CODE]} after {timeout} s")
            time.sleep(1)
    finally:
        client.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--kernel", required=True)
    ap.add_argument("--initrd", required=True)
    ap.add_argument("--disk", required=True)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--ready-timeout", type=float, default=float(os.environ.get("DFGAP_BOOT_READY_S", 900)))
    args = ap.parse_args()
    port = free_port()
    guest = Guest(args, port)
    ok = False
    try:
        t_ready = guest.wait_state("the service active (READY=1)", running, args.ready_timeout)
        print(f"BOOT-MEASURE boot to READY: {guest.elapsed():.1f} s (NRestarts {guest.state.get('NRestarts')})",
              flush=True)
        if guest.state.get("NRestarts") != "0":
            raise Failed(f"the service restarted before the test stopped it: {guest.state}")
        board = guest.ask("board", "BOOT: board ", 60)
        for want in ("vivid", "gpio_sim", "video0=vivid", "dfgap-trigger,dfgap-ready,dfgap-busy,dfgap-valid,dfgap-error"):
            if want not in board:
                raise Failed(f"the board as booted lacks {want}: {board}")
        frames = check_modbus(port, 600)
        print(f"BOOT-MEASURE READY to the frame counter advancing over Modbus: {time.monotonic() - t_ready:.1f} s",
              flush=True)

        restarts = int(guest.state["NRestarts"])
        pid = guest.state["MainPID"]
        guest.send("stop")
        t_stop = time.monotonic()
        t_killed = guest.wait_state("the watchdog's kill after SIGSTOP", lambda st: st.get("MainPID") != pid or
                                    st.get("Result") == "watchdog", 300)
        seen = [st for _, st in guest.history if st.get("Result") == "watchdog"]
        if not seen:
            raise Failed(f"the stopped service ended without Result=watchdog: {guest.state}")
        guest.wait_state("active again after the watchdog restart", lambda st: running(st) and
                         int(st.get("NRestarts", 0)) == restarts + 1, 600)
        print(f"BOOT-MEASURE SIGSTOP to watchdog kill: {t_killed - t_stop:.1f} s; to READY again: "
              f"{time.monotonic() - t_stop:.1f} s (NRestarts {guest.state['NRestarts']}, pid {pid} -> "
              f"{guest.state['MainPID']})", flush=True)
        check_modbus(port, 600)
        print(f"previous process counted {frames} frames; the restarted one answers and counts again", flush=True)

        # Removal: dpkg --purge under the running systemd stops the service and leaves nothing.
        purge = guest.ask("purge", "BOOT: purge ", 300)
        print(f"BOOT-MEASURE {purge[len('BOOT: '):]}", flush=True)
        if "rc=0 " not in purge or "process=none" not in purge or "unit=not-found" not in purge or \
                not purge.endswith("left=none"):
            raise Failed(f"dpkg --purge did not remove the package cleanly: {purge}")
        ok = True
    except Failed as e:
        print(f"boot: FAIL: {e}", flush=True)
    finally:
        try:  # the unit's journal, for the log (the watchdog's kill and the restart, or what failed)
            guest.send("journal")
            deadline = time.monotonic() + 15
            while guest.next_line(deadline) is not None:
                pass
        except (OSError, Failed):
            pass
        if not ok:
            print("---- console (last 80 lines)")
            print("\n".join(guest.console.read_text(errors="replace").splitlines()[-80:]))
        guest.stop()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
