"""Counts of views and annotated parts per class in each split of a benchmark root, or in one split.

    /usr/bin/python3 -m dfgap_dataset.stats data/gapart-synth
    /usr/bin/python3 -m dfgap_dataset.stats model/weights/calibration

prints a Markdown table (docs/dataset.md quotes its output): a row per split folder (one with
index.txt or rgb/), whatever its name; train, val, test-seen and test-unseen first.
"""

import sys
from collections import Counter
from pathlib import Path

from .views import CLASS_NAMES, ViewError, list_views, read_parts

SPLITS = ("train", "val", "test-seen", "test-unseen")


def is_split(d: Path) -> bool:
    return (d / "index.txt").is_file() or (d / "rgb").is_dir()


def split_folders(root: Path):
    """root itself when it is a split, else its sub-folders that are: the benchmark's own in their
    order, then the others by name."""
    if is_split(root):
        return [root]
    order = {name: i for i, name in enumerate(SPLITS)}
    found = [d for d in root.iterdir() if d.is_dir() and is_split(d)]
    return sorted(found, key=lambda d: (order.get(d.name, len(SPLITS)), d.name))


def split_counts(split_dir: Path):
    counts = Counter()
    names = list_views(split_dir)
    for name in names:
        for part in read_parts(split_dir, name):
            counts[part.cls] += 1
    return len(names), counts


def main(argv) -> int:
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root = Path(argv[1])
    if not root.is_dir():
        print(f"stats: {root}: not a folder", file=sys.stderr)
        return 1
    splits = split_folders(root)
    if not splits:
        print(f"stats: {root}: neither a split (index.txt or rgb/) nor a folder of splits", file=sys.stderr)
        return 1
    print("| split | views | " + " | ".join(CLASS_NAMES) + " |")
    print("|---|---:|" + "---:|" * len(CLASS_NAMES))
    for split in splits:
        try:
            views, counts = split_counts(split)
        except ViewError as e:
            print(f"stats: {e}", file=sys.stderr)
            return 1
        print(f"| {split.name} | {views} | " + " | ".join(str(counts[i]) for i in range(len(CLASS_NAMES))) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
