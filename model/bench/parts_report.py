"""The many-parts check of docs/performance.md: a frame with P live parts against the
segmentation plus P times one part's pose, from dfgap-bench's JSON for 1 and for P live parts
(the same model, frame and threads). Prints one markdown row per pair:

    python3 parts_report.py --one ours-1.json --many ours-16.json
"""
import argparse
import json
import sys


def row(one, many):
    parts = many["pose_parts_live"]
    if one.get("pose_parts_live", 1) != 1 or parts < 2:
        raise ValueError("--one must have 1 live part and --many more than 1")
    seg = sum(s["ms"] for s in one["stages"] if not s["name"].startswith("pose"))
    per_part = one["spans"]["pose_full"]
    expected = seg + parts * per_part
    return (f"| {many['label']} | {many['model'].rsplit('/', 1)[-1]} | {many['threads']} | {parts} | "
            f"{seg:.1f} | {per_part:.2f} | {expected:.1f} | {many['whole_ms']:.1f} | {many['whole_ms'] / expected:.2f} |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--one", action="append", required=True, help="dfgap-bench --json with 1 live part")
    p.add_argument("--many", action="append", required=True, help="the same with more live parts")
    a = p.parse_args(argv)
    if len(a.one) != len(a.many):
        p.error("give --one and --many in pairs")
    print("| config | model | threads | parts | segmentation ms | one part's pose ms | seg + parts x pose ms |"
          " frame ms | frame / (seg + parts x pose) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for one, many in zip(a.one, a.many):
        with open(one) as f1, open(many) as f2:
            print(row(json.load(f1), json.load(f2)))


if __name__ == "__main__":
    sys.exit(main())
