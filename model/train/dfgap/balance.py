"""Class-balanced sampling weights (train.balance): the benchmark's parts are far from balanced
(buttons are most of them), so plain sampling spends most steps on one class.

  pose  a part's weight is n_c ** -p, n_c the number of training parts of its class: p = 1 gives
        every class the same share of steps, p = 0 plain sampling.
  seg   a view's weight is the largest f_c ** -p over the classes it shows, f_c the fraction of
        views that show class c: LVIS-style repeat-factor sampling, so a view with a rare part is
        drawn more often without dropping views of common ones.

The trainer draws each epoch's len(dataset) indices from these weights with replacement, seeded
by (train.seed, epoch), so a resumed run draws the same ones.
"""

from typing import Dict, List, Sequence

import numpy as np

NUM_CLASSES = 9


def part_weights(classes: Sequence[int], power: float) -> np.ndarray:
    cls = np.asarray(classes, np.int64)
    counts = np.bincount(cls, minlength=NUM_CLASSES).astype(np.float64)
    return counts[cls] ** -float(power)


def view_weights(view_classes: List[Sequence[int]], power: float) -> np.ndarray:
    n = max(1, len(view_classes))
    shows = np.zeros(NUM_CLASSES, np.float64)
    for cs in view_classes:
        for c in set(int(x) for x in cs):
            shows[c] += 1
    frac = shows / n
    out = np.ones(len(view_classes), np.float64)
    for i, cs in enumerate(view_classes):
        if len(cs):
            out[i] = max(frac[int(c)] ** -float(power) for c in cs)
    return out


def class_shares(weights: np.ndarray, sample_classes: List[Sequence[int]]) -> Dict[int, float]:
    """The expected share of each class among the parts of the drawn samples."""
    mass = np.zeros(NUM_CLASSES, np.float64)
    for w, cs in zip(weights, sample_classes):
        for c in cs:
            mass[int(c)] += w
    total = mass.sum()
    return {c: float(mass[c] / total) if total else 0.0 for c in range(NUM_CLASSES)}
