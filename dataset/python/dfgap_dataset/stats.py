"""Counts of views and annotated parts per class in each split of a benchmark root.

    /usr/bin/python3 -m dfgap_dataset.stats data/gapart-synth

prints a Markdown table (docs/dataset.md quotes its output).
"""

import sys
from collections import Counter
from pathlib import Path

from .views import CLASS_NAMES, ViewError, list_views, read_parts

SPLITS = ("train", "val", "test-seen", "test-unseen")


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
    print("| split | views | " + " | ".join(CLASS_NAMES) + " |")
    print("|---|---:|" + "---:|" * len(CLASS_NAMES))
    for split in SPLITS:
        if not (root / split).is_dir():
            continue
        try:
            views, counts = split_counts(root / split)
        except ViewError as e:
            print(f"stats: {e}", file=sys.stderr)
            return 1
        print(f"| {split} | {views} | " + " | ".join(str(counts[i]) for i in range(len(CLASS_NAMES))) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
