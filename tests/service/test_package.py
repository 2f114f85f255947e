"""The dfgap-edge .deb as CPack makes it from this build: its files, conffiles, Depends
(dpkg-shlibdeps: libsystemd0, XNNPACK, libcamera ...) and maintainer scripts (dpkg-deb -c / -I),
lintian without errors, and unpacked into a throwaway root: the packaged (stripped) binary
checks the installed configuration and replays two shipped views with the packaged model. The
real install under systemd is the boot test's (tests/hil)."""
import os
import re
import subprocess
import tempfile
import unittest
from pathlib import Path

BUILD = Path(os.environ.get("DFGAP_BUILD_DIR", ""))
ROOT = Path(os.environ.get("DFGAP_SOURCE_DIR", Path(__file__).resolve().parents[2]))
FILES = {
    "./usr/bin/dfgap-edge",
    "./usr/share/dfgap-edge/dfgap-edge-int8.dfgap",
    "./etc/dfgap-edge/dfgap-edge.toml",
    "./lib/systemd/system/dfgap-edge.service",
    "./lib/udev/rules.d/60-dfgap-edge-gpio.rules",
    "./usr/share/doc/dfgap-edge/deployment.md",
    "./usr/share/doc/dfgap-edge/copyright",
    "./usr/share/doc/dfgap-edge/changelog.gz",
    "./usr/share/man/man1/dfgap-edge.1.gz",
}


def run(*args, **kw):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=300, **kw)
    if r.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, args))}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    return r.stdout


class PackageTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not (BUILD / "CPackConfig.cmake").exists():
            raise RuntimeError("DFGAP_BUILD_DIR must name the configured build folder (ctest sets it)")
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = Path(cls.tmp.name)
        run("cpack", "-G", "DEB", "--config", BUILD / "CPackConfig.cmake", "-B", cls.dir, cwd=BUILD)
        debs = list(cls.dir.glob("dfgap-edge_*.deb"))
        assert len(debs) == 1, debs
        cls.deb = debs[0]
        cls.arch = run("dpkg", "--print-architecture").strip()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_name_and_files(self):
        self.assertRegex(self.deb.name, rf"^dfgap-edge_\d+\.\d+\.\d+_{self.arch}\.deb$")
        listing = run("dpkg-deb", "-c", self.deb)
        files = {line.split()[-1] for line in listing.splitlines() if not line.startswith("d")}
        self.assertEqual(files, FILES, listing)
        self.assertRegex(listing, r"-rwxr-xr-x root/root .* \./usr/bin/dfgap-edge")

    def test_control_conffiles_depends_and_scripts(self):
        info = run("dpkg-deb", "-I", self.deb)
        print(info)
        for name in ("conffiles", "postinst", "prerm", "postrm"):
            self.assertRegex(info, rf"\s{name}\s", name)
        self.assertEqual(run("dpkg-deb", "-f", self.deb, "Package").strip(), "dfgap-edge")
        self.assertEqual(run("dpkg-deb", "-f", self.deb, "Architecture").strip(), self.arch)
        depends = run("dpkg-deb", "-f", self.deb, "Depends")
        for package in ("adduser", "init-system-helpers", "libsystemd0", "libxnnpack0", "libcamera0.0.3",
                        "libmodbus5", "libgpiod2", "libc6"):
            self.assertRegex(depends, rf"(^|, ){re.escape(package)}( \(|,|$)", package)
        control = self.dir / "control"
        run("dpkg-deb", "-e", self.deb, control)
        self.assertEqual((control / "conffiles").read_text().split(), ["/etc/dfgap-edge/dfgap-edge.toml"])
        for script in ("postinst", "prerm", "postrm"):
            path = control / script
            self.assertTrue(os.access(path, os.X_OK), script)
            run("sh", "-n", path)
        postinst = (control / "postinst").read_text()
        for needed in ("adduser --system", "addgroup --system", "gpio", "deb-systemd-helper enable",
                       "deb-systemd-invoke"):
            self.assertIn(needed, postinst)
        self.assertIn("deluser --system", (control / "postrm").read_text())

    def test_lintian_finds_no_errors(self):
        r = subprocess.run(["lintian", "--no-tag-display-limit", self.deb], capture_output=True, text=True,
                           timeout=300)
        tags = [line for line in (r.stdout + r.stderr).splitlines() if re.match(r"^[EWI]: ", line)]
        print("lintian:", *tags, sep="\n  ")
        self.assertEqual([t for t in tags if t.startswith("E: ")], [])
        # The manual page is there and man reads it without complaint.
        self.assertEqual([t for t in tags if "manual-page" in t or "manpage" in t], [])
        # The licence is declared (LICENSE, deploy/debian/copyright).
        self.assertEqual([t for t in tags if "copyright" in t or "license" in t or "licence" in t], [])

    def test_unpacked_binary_runs_the_installed_configuration_and_model(self):
        root = self.dir / "root"
        run("dpkg-deb", "-x", self.deb, root)
        edge = root / "usr/bin/dfgap-edge"
        installed = root / "etc/dfgap-edge/dfgap-edge.toml"
        out = run(edge, "check-config", installed)
        self.assertIn("model /usr/share/dfgap-edge/dfgap-edge-int8.dfgap", out)
        self.assertIn("modbus tcp 502", out)
        self.assertIn("status page off", out)  # as installed: no HTTP server until it is turned on
        # The installed configuration with the unpacked root standing in for /.
        cfg = self.dir / "unpacked.toml"
        cfg.write_text(installed.read_text().replace('"/usr/share/', f'"{root}/usr/share/'))
        replay = run(edge, "replay", "-c", cfg, ROOT / "tests/fixtures/tiny/test-seen", "-o", self.dir / "replay",
                     "--no-overlays", "--no-modbus", cwd=self.dir)
        print(replay.strip())
        self.assertRegex(replay, r"replay: 2 frames, \d+ parts found, 0 failed")
        # The unit installed is the one in the tree.
        self.assertEqual((root / "lib/systemd/system/dfgap-edge.service").read_text(),
                         (ROOT / "systemd/dfgap-edge.service").read_text())


if __name__ == "__main__":
    unittest.main()
