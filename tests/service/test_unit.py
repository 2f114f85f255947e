"""systemd/dfgap-edge.service checked by this machine's systemd (252): `systemd-analyze verify`
clean (no message at all, the built binary standing in for /usr/bin/dfgap-edge) and the
exposure of `systemd-analyze security --offline=yes` at most 3.0 (printed), with the unit's
contract with dfgap-edge run (Type=notify, the watchdog, the ExecStart the package installs)."""
import os
import re
import subprocess
import tempfile
import unittest
from pathlib import Path

EDGE = os.environ.get("DFGAP_EDGE", "")
ROOT = Path(os.environ.get("DFGAP_SOURCE_DIR", Path(__file__).resolve().parents[2]))
UNIT = ROOT / "systemd/dfgap-edge.service"
EXPOSURE_GOAL = 3.0


def settings(text):
    out = {}
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            k, v = line.split("=", 1)
            out.setdefault(k.strip(), []).append(v.strip())
    return out


class UnitTest(unittest.TestCase):
    def test_verify_is_clean(self):
        with tempfile.TemporaryDirectory() as d:
            unit = Path(d) / "dfgap-edge.service"
            # Quoted: systemd splits ExecStart at spaces, and a checkout's path may hold one.
            unit.write_text(UNIT.read_text().replace("/usr/bin/dfgap-edge", f'"{EDGE}"'))
            r = subprocess.run(["systemd-analyze", "verify", "--man=no", unit], capture_output=True, text=True,
                               timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(r.stdout + r.stderr, "", "systemd-analyze verify says something")

    def test_verify_would_catch_a_wrong_binary_path(self):
        with tempfile.TemporaryDirectory() as d:
            unit = Path(d) / "dfgap-edge.service"
            unit.write_text(UNIT.read_text().replace("/usr/bin/dfgap-edge", str(Path(d) / "no-such-binary")))
            r = subprocess.run(["systemd-analyze", "verify", "--man=no", unit], capture_output=True, text=True,
                               timeout=120)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no-such-binary", r.stderr)

    def test_security_exposure_is_at_most_the_goal(self):
        r = subprocess.run(["systemd-analyze", "security", "--offline=yes", "--no-pager", UNIT], capture_output=True,
                           text=True, timeout=120)
        m = re.search(r"Overall exposure level for dfgap-edge\.service: ([\d.]+)", r.stdout)
        self.assertIsNotNone(m, r.stdout + r.stderr)
        exposure = float(m.group(1))
        print(f"systemd-analyze security --offline=yes systemd/dfgap-edge.service: exposure {exposure}")
        print("\n".join(line for line in r.stdout.splitlines() if line.startswith("✗")))
        self.assertLessEqual(exposure, EXPOSURE_GOAL)

    def test_the_contract_with_dfgap_edge_run(self):
        s = settings(UNIT.read_text())
        self.assertEqual(s["Type"], ["notify"])
        self.assertEqual(s["NotifyAccess"], ["main"])
        self.assertEqual(s["ExecStart"], ["/usr/bin/dfgap-edge run --config /etc/dfgap-edge/dfgap-edge.toml"])
        self.assertEqual(s["Restart"], ["on-failure"])
        self.assertEqual(s["WantedBy"], ["multi-user.target"])
        self.assertEqual(s["User"], ["dfgap-edge"])
        self.assertEqual(s["SupplementaryGroups"], ["video gpio dialout"])
        self.assertTrue(s["WatchdogSec"])
        # The CLI takes what ExecStart gives it.
        r = subprocess.run([EDGE, "run", "--help"], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("--config", r.stdout)


if __name__ == "__main__":
    unittest.main()
