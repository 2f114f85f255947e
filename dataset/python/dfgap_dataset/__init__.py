"""DFGAP dataset reader: GAPartNet-layout rendered views as numpy arrays (no torch needed).

See views.py for the on-disk layout, the conventions and the note on pickled bbox files.
"""

from .views import (
    CLASS_NAMES,
    CLASS_SHORT_NAMES,
    NUM_PART_CLASSES,
    PIXEL_BACKGROUND,
    PIXEL_OBJECT_BODY,
    Part,
    Pose,
    View,
    ViewError,
    ViewMeta,
    canonical_corners,
    class_from_name,
    iter_split,
    list_views,
    part_mask,
    read_meta,
    read_parts,
    read_view,
)

__all__ = [
    "CLASS_NAMES",
    "CLASS_SHORT_NAMES",
    "NUM_PART_CLASSES",
    "PIXEL_BACKGROUND",
    "PIXEL_OBJECT_BODY",
    "Part",
    "Pose",
    "View",
    "ViewError",
    "ViewMeta",
    "canonical_corners",
    "class_from_name",
    "iter_split",
    "list_views",
    "part_mask",
    "read_meta",
    "read_parts",
    "read_view",
]
