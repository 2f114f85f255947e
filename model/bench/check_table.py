"""Checks the benchmark's printed tables are well-formed (ctest BenchToolOneFrame): not the
times, which depend on the machine, but that every row is there with numbers in it, and that
OpenCV's backbone computed what ours did on the frame (within the graph tests' 1e-3).

    check_table.py BENCH_OUTPUT --stages NAME ... [--opencv SPAN ...]   # dfgap-bench's stdout
    check_table.py REPORT.md --report                                    # report.py's section
"""

import argparse
import re
import sys

NUM = r"[0-9]+(?:\.[0-9]+)?"


def rows(text, header_start):
    """The body rows (cells) of the markdown table whose header row starts with header_start."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith(header_start):
            if i + 1 >= len(lines) or not re.fullmatch(r"\|(-*:?-+:?\|)+", lines[i + 1].replace(" ", "")):
                raise ValueError(f"table '{header_start}' has no separator row")
            out = []
            for body in lines[i + 2:]:
                if not body.startswith("|"):
                    break
                out.append([c.strip() for c in body.strip().strip("|").split("|")])
            return out
    raise ValueError(f"no table starting '{header_start}'")


def check_bench(text, stages, opencv):
    for key in ("dfgap-bench:", "frame:", "threads:", "iterations:", "arena:"):
        if not any(line.startswith(key) for line in text.splitlines()):
            raise ValueError(f"no '{key}' line")
    if not re.search(r"arena: [0-9,]+ bytes \(lower bound [0-9,]+ bytes live at one step\); pose arena: [0-9,]+ bytes; "
                     r"weights: [0-9,]+ bytes", text):
        raise ValueError("the arena line is malformed")
    body = rows(text, "| stage | steps | median ms | share |")
    names = [r[0] for r in body]
    if names != list(stages) + ["whole frame"]:
        raise ValueError(f"stages {names}, expected {list(stages) + ['whole frame']}")
    for r in body:
        if len(r) != 4 or not r[1].isdigit() or not re.fullmatch(NUM, r[2]) or not re.fullmatch(NUM + " %", r[3]):
            raise ValueError(f"stage row {r} is malformed")
    if sum(int(r[1]) for r in body[:-1]) != int(body[-1][1]):
        raise ValueError("the stages' steps do not add up to the frame's")
    if "backbone" in opencv:
        m = re.search(r"^OpenCV's backbone against ours on this frame, max \|a - b\| / max \|b\|: "
                      r"stride4 (\S+) stride8 (\S+)$", text, re.M)
        if not m:
            raise ValueError("no agreement line for the backbone")
        worst = max(float(m.group(1)), float(m.group(2)))
        if not worst <= 1e-3:  # the parity bound the graph's tests use
            raise ValueError(f"OpenCV's backbone and ours differ by {worst:.3g} (bound 1e-3): not the same computation")
    if opencv:
        body = rows(text, "| span | OpenCV DNN")
        if [r[0] for r in body] != list(opencv):
            raise ValueError(f"OpenCV spans {[r[0] for r in body]}, expected {list(opencv)}")
        for r in body:
            if len(r) != 5 or not r[1].endswith(".onnx") or not re.fullmatch(NUM, r[3]) or \
                    not all(re.fullmatch(NUM, c) or c == "-" for c in (r[2], r[4])):
                raise ValueError(f"OpenCV row {r} is malformed")


def check_report(text):
    if not text.startswith("### "):
        raise ValueError("no section heading")
    stages = rows(text, "| engine stage |")
    whole = [r for r in stages if r[0] == "whole frame"]
    if len(whole) != 1 or not re.fullmatch(NUM, whole[0][2]):
        raise ValueError("no whole-frame row")
    spans = rows(text, "| span | covers | ours ms |")
    if [r[0] for r in spans] != ["backbone", "features", "proposals", "seg_full", "pose_vit", "pose_full"]:
        raise ValueError(f"spans {[r[0] for r in spans]}")
    for r in spans:
        if len(r) != 9 or not all(re.fullmatch(NUM, c) or c == "-" for c in r[2:]):
            raise ValueError(f"span row {r} is malformed")
    torch_ms = [r[3] for r in spans]
    if "-" in torch_ms:
        raise ValueError("a PyTorch span is missing")
    if spans[0][4] == "-":
        raise ValueError("no PyTorch / ours ratio for the backbone")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--stages", nargs="*", default=[])
    ap.add_argument("--opencv", nargs="*", default=[])
    ap.add_argument("--report", action="store_true")
    a = ap.parse_args(argv)
    with open(a.file) as f:
        text = f.read()
    try:
        check_report(text) if a.report else check_bench(text, a.stages, a.opencv)
    except ValueError as e:
        print(f"check_table.py: {a.file}: {e}", file=sys.stderr)
        return 1
    print(f"check_table.py: {a.file}: well-formed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
