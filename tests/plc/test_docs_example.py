"""Runs the TCP commands of docs/modbus.md's worked example against dfgap-plc-demo and checks
that they print what the document says (the heartbeat and the capture time aside). Run by ctest
(plc_docs_example) with DFGAP_PLC_DEMO and DFGAP_SOURCE_DIR set."""
import os
import re
import shlex
import time
import unittest

import peer
from peer import Demo, mbpoll, mbpoll_values

peer.require_tools("mbpoll")
DOC = os.path.join(os.environ.get("DFGAP_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")),
                   "docs", "modbus.md")
VOLATILE = {12, 38}  # heartbeat; capture time (ms since start)


def worked_example_steps():
    """[(command words, expected output lines)] of the worked example's TCP part."""
    text = open(DOC, encoding="utf-8").read()
    section = text.split("## Worked example", 1)[1].split("The same over RTU", 1)[0]
    steps = []
    for block in re.findall(r"```console\n(.*?)```", section, re.S):
        for line in block.splitlines():
            if line.startswith("$ "):
                steps.append((shlex.split(line[2:]), []))
            elif steps:
                steps[-1][1].append(line)
    return steps


class WorkedExample(unittest.TestCase):
    def test_the_document_prints_what_mbpoll_prints(self):
        steps = worked_example_steps()
        demo_cmd, _ = steps[0]
        self.assertTrue(demo_cmd[0].endswith("dfgap-plc-demo"), demo_cmd)
        args = demo_cmd[1:]
        i = args.index("--port")
        del args[i:i + 2]  # Demo picks a free port
        checked = 0
        with Demo(*args) as d:
            for cmd, expected in steps[1:]:
                if cmd[0] == "sleep":
                    time.sleep(float(cmd[1]))
                    continue
                self.assertEqual(cmd[0], "mbpoll", cmd)
                words = [str(d.port) if (k > 0 and cmd[k - 1] == "-p") else w for k, w in enumerate(cmd)]
                rc, out = mbpoll(*words[1:])
                want = mbpoll_values("\n".join(expected))
                got = mbpoll_values(out)
                for ref in VOLATILE:
                    want.pop(ref, None)
                    got.pop(ref, None)
                self.assertEqual(got, want, " ".join(cmd) + "\n" + out)
                for line in expected:
                    if line.startswith("Written") or "failed:" in line:
                        self.assertIn(line, out, " ".join(cmd))
                        self.assertEqual(rc, 0 if line.startswith("Written") else 1, " ".join(cmd))
                checked += 1
        self.assertGreaterEqual(checked, 15)


if __name__ == "__main__":
    unittest.main()
