"""A split restricted to an evenly spaced sample of its views, for scoring on fewer views.

The views of a split are ordered by object, so its first N would cover only a few objects and
categories; every (len / N)-th view covers all of them. The subset is a split directory of its
own (index.txt naming the sample, symlinks to the split's folders), so the predictor and the
evaluator read the same views through their ordinary split readers and a view left out is not
scored as missed.
"""

import os
import sys
from typing import List

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "dataset", "python"))
from dfgap_dataset import list_views  # noqa: E402

FOLDERS = ("rgb", "depth", "segmentation", "metafile", "bbox")


def views_suffix(n) -> str:
    """"-N-views" for what is made from an N-view subset ("" for the whole split), so that results
    of different samples never mix."""
    return "" if n is None else f"-{n}-views"


def evenly_spaced(names: List[str], n: int) -> List[str]:
    """n names spread over the list, its first included; all of them when n >= len(names)."""
    if n <= 0:
        raise ValueError(f"a subset of {n} views: need at least one")
    if n >= len(names):
        return list(names)
    return [names[(i * len(names)) // n] for i in range(n)]


def subset_split(split: str, n: int, work: str) -> str:
    """The directory of split restricted to n evenly spaced views (split itself when n covers it),
    made under work (named after the split and n) and reused when already made."""
    names = list_views(split)
    if n >= len(names):
        return split
    out = os.path.join(work, os.path.basename(os.path.normpath(split)) + views_suffix(n))
    index = "".join(v + "\n" for v in evenly_spaced(names, n))
    os.makedirs(out, exist_ok=True)
    for folder in FOLDERS:
        target = os.path.join(os.path.abspath(split), folder)
        link = os.path.join(out, folder)
        if os.path.isdir(target) and not os.path.lexists(link):
            os.symlink(target, link)
    path = os.path.join(out, "index.txt")
    if not os.path.exists(path) or open(path).read() != index:
        with open(path + ".tmp", "w") as f:
            f.write(index)
        os.replace(path + ".tmp", path)
    return out
