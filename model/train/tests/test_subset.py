"""dfgap.subset: the evenly spaced sample of a split that report --views and ablate --views score."""

import os

import pytest

from dfgap.subset import evenly_spaced, subset_split, list_views

FIXTURE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "fixtures", "tiny")


def test_evenly_spaced_covers_the_whole_list():
    names = [f"v{i}" for i in range(10)]
    assert evenly_spaced(names, 5) == ["v0", "v2", "v4", "v6", "v8"]
    assert evenly_spaced(names, 3) == ["v0", "v3", "v6"]
    assert evenly_spaced(names, 1) == ["v0"]
    assert evenly_spaced(names, 10) == names and evenly_spaced(names, 99) == names
    with pytest.raises(ValueError, match="at least one"):
        evenly_spaced(names, 0)


def test_subset_split_is_a_split_of_the_sampled_views(tmp_path):
    split = os.path.join(FIXTURE, "train")
    names = list_views(split)
    assert len(names) >= 4
    sub = subset_split(split, 2, str(tmp_path))
    assert sub != split and list_views(sub) == evenly_spaced(names, 2)
    for folder in ("rgb", "metafile", "segmentation"):
        assert os.path.samefile(os.path.join(sub, folder), os.path.join(split, folder))
    # Made again: the same directory, untouched; asked for every view: the split itself.
    assert subset_split(split, 2, str(tmp_path)) == sub and list_views(sub) == evenly_spaced(names, 2)
    assert subset_split(split, len(names), str(tmp_path)) == split
