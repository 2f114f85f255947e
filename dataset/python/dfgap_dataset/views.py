"""Reading rendered views in GAPartNet's on-disk layout (numpy + OpenCV, no torch).

A split directory holds ``index.txt`` (one view name per line; ours) or else ``rgb/*.png`` (real
GAPartNet renders), and per view ``<name>``:

* ``rgb/<name>.png``           8-bit colour image (returned in RGB order)
* ``depth/<name>.npz``         ``depth_map`` float32 HxW, metres, 0 = no geometry
* ``segmentation/<name>.npz``  ``semantic_segmentation`` / ``instance_segmentation`` int32 HxW:
  -1 background (no geometry), -2 object body outside every part, >= 0 class / instance id
* ``bbox/<name>.json``         ``{"bbox_pose_dict": {link: {...}}}`` (ours), or
  ``bbox/<name>.pkl``          the same dict pickled (real GAPartNet renders; read only when the
  ``.json`` is absent)
* ``metafile/<name>.json``     camera, category, joint states

This mirrors ``dataset/view.h`` / ``view.cc`` on the C++ side; both read the same files with the
same meanings. Every malformed or missing thing raises :class:`ViewError` (a ``ValueError``) whose
message starts with the offending file and names the field.

Conventions (see docs and ``dataset/view.h``):

* The metafile's ``world2camera_rotation`` in fact takes camera axes to world axes:
  ``p_world = cam_to_world @ p_cam + cam_position``.
* The bbox file's ``pose_RTS_param.R`` follows GAPartNet's row-vector convention
  (``bbox = corners(S) @ R + T``), so ``Part.R_world`` is its transpose: its columns are the part
  axes in world coordinates and ``p_world = R_world @ p_part + T_world``.
* ``Part.pose_camera``: ``p_cam = R @ p_part + t``; taken from the file's ``pose_camera`` when
  present, otherwise computed from the world pose and the camera.

Security: ``bbox/*.pkl`` files are Python pickles, and unpickling runs arbitrary code chosen by
whoever wrote the file. Only read pickled splits from data you trust (e.g. GAPartNet renders you
made or downloaded from its authors). Our own splits use JSON and never need a pickle.
"""

from __future__ import annotations

import json
import math
import os
import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import cv2
import numpy as np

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

PathLike = Union[str, "os.PathLike[str]"]

# The nine GAPart classes in the renderer's indexing (category_id / semantic_segmentation values);
# the same table as dataset/gapart.cc.
CLASS_NAMES: Tuple[str, ...] = (
    "line_fixed_handle",
    "round_fixed_handle",
    "slider_button",
    "hinge_door",
    "slider_drawer",
    "slider_lid",
    "hinge_lid",
    "hinge_knob",
    "hinge_handle",
)
CLASS_SHORT_NAMES: Tuple[str, ...] = (
    "Ln.F.Hl",
    "Rd.F.Hl",
    "Sd.Bn",
    "Hg.Dr",
    "Sd.Dw",
    "Sd.Ld",
    "Hg.Ld",
    "Hg.Kb",
    "Hg.Hl",
)
NUM_PART_CLASSES = len(CLASS_NAMES)
_CLASS_ALIASES = {"revolute_handle": 8}  # GAPartNet's name for hinge_handle

PIXEL_BACKGROUND = -1  # no geometry hit (depth 0)
PIXEL_OBJECT_BODY = -2  # object surface that belongs to no GAPart

_ROTATION_TOL = 1e-3  # Frobenius norm of R^T R - I, as dataset/view.cc
_MAX_SIDE = 16384
_MAX_INSTANCE_ID = 100000


class ViewError(ValueError):
    """A view file is missing or malformed; the message names the file and the field."""


def class_from_name(name: str) -> Optional[int]:
    """Class index of a GAPart class name ("revolute_handle" accepted), or None."""
    if name in _CLASS_ALIASES:
        return _CLASS_ALIASES[name]
    try:
        return CLASS_NAMES.index(name)
    except ValueError:
        return None


def canonical_corners(S: Sequence[float]) -> np.ndarray:
    """The 8x3 corners of the box [-S/2, S/2] in GAPartNet's vertex order:
    (-x,+y,+z), (+x,+y,+z), (+x,-y,+z), (-x,-y,+z), then the same with -z."""
    h = np.asarray(S, dtype=np.float64).reshape(3) / 2.0
    signs = np.array(
        [[-1, 1, 1], [1, 1, 1], [1, -1, 1], [-1, -1, 1],
         [-1, 1, -1], [1, 1, -1], [1, -1, -1], [-1, -1, -1]],
        dtype=np.float64,
    )
    return signs * h


# ----------------------------------------------------------------------------------------------
# Data classes


@dataclass
class ViewMeta:
    name: str
    width: int
    height: int
    K: np.ndarray  # 3x3 intrinsics (OpenCV pinhole: x right, y down, z forward)
    cam_to_world: np.ndarray  # 3x3: p_world = cam_to_world @ p_cam + cam_position
    cam_position: np.ndarray  # 3, camera centre in world coordinates
    category: str
    model_id: int = 0
    camera_idx: int = 0
    render_idx: int = 0
    joint_qpos: Dict[str, float] = field(default_factory=dict)  # radians or metres, file order
    object_scale: float = 1.0  # rendered size over life size (1: metric; absent in GAPartNet's)

    def world_to_camera(self, p_world: np.ndarray) -> np.ndarray:
        """World points (3 or Nx3) to camera coordinates."""
        p = np.asarray(p_world, dtype=np.float64)
        return (p - self.cam_position) @ self.cam_to_world  # row form of R^T (p - t)

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """Camera points (3 or Nx3, z > 0) to pixel coordinates (2 or Nx2)."""
        p = np.asarray(p_cam, dtype=np.float64)
        K = self.K
        x = K[0, 0] * p[..., 0] / p[..., 2] + K[0, 2]
        y = K[1, 1] * p[..., 1] / p[..., 2] + K[1, 2]
        return np.stack([x, y], axis=-1)


@dataclass
class Pose:
    """A rigid pose: p_target = R @ p_part + t (R's columns are the part axes)."""

    R: np.ndarray
    t: np.ndarray


@dataclass
class Part:
    link_name: str
    instance_id: int  # the value of its pixels in instance_segmentation
    cls: int  # class index 0-8 (CLASS_NAMES)
    cls_name: str
    R_world: np.ndarray  # 3x3, column convention: p_world = R_world @ p_part + T_world
    T_world: np.ndarray  # 3
    S: np.ndarray  # 3, box extent: the box spans [-S/2, S/2] in the part frame
    bbox_world: np.ndarray  # 8x3, GAPartNet's vertex order
    pose_camera: Pose  # p_cam = R @ p_part + t
    pixels: Optional[int] = None  # visible pixels (file value, else counted; None if unknown)

    @property
    def short_name(self) -> str:
        return CLASS_SHORT_NAMES[self.cls]


@dataclass
class View:
    meta: ViewMeta
    parts: List[Part]
    rgb: Optional[np.ndarray] = None  # HxWx3 uint8, RGB order
    depth: Optional[np.ndarray] = None  # HxW float32 metres
    semantic: Optional[np.ndarray] = None  # HxW int32
    instance: Optional[np.ndarray] = None  # HxW int32

    @property
    def name(self) -> str:
        return self.meta.name

    def part_by_instance(self, instance_id: int) -> Optional[Part]:
        for p in self.parts:
            if p.instance_id == instance_id:
                return p
        return None


# ----------------------------------------------------------------------------------------------
# Field helpers: each turns a missing or mistyped value into a ViewError naming file and field.


def _err(path: Path, what: str) -> ViewError:
    return ViewError(f"{path}: {what}")


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-finite number {name} (not valid JSON)")


def _read_json(path: Path) -> Any:
    if not path.is_file():
        raise _err(path, "missing file")
    try:
        with open(path, "rb") as f:
            return json.loads(f.read().decode("utf-8"), parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError) as e:
        raise _err(path, f"not valid JSON ({e})") from None
    except OSError as e:
        raise _err(path, f"cannot read ({e})") from None


def _get(d: Any, key: str, path: Path, where: str) -> Any:
    if not isinstance(d, dict):
        raise _err(path, f"field '{where}' must be an object" if where else "expected an object")
    if key not in d:
        full = f"{where}.{key}" if where else key
        raise _err(path, f"missing field '{full}'")
    return d[key]


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _int(v: Any, path: Path, where: str) -> int:
    if isinstance(v, np.ndarray) and v.shape == () and v.dtype.kind in "iu":
        v = v.item()
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise _err(path, f"field '{where}' must be an integer")
    return int(v)


def _number(v: Any, path: Path, where: str) -> float:
    if isinstance(v, np.ndarray) and v.shape == () and v.dtype.kind in "iuf":
        v = v.item()
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise _err(path, f"field '{where}' must be a number")
    x = float(v)
    if not math.isfinite(x):
        raise _err(path, f"field '{where}' must be finite")
    return x


def _str(v: Any, path: Path, where: str) -> str:
    if not isinstance(v, str):
        raise _err(path, f"field '{where}' must be a string")
    return v


def _array(v: Any, shape: Tuple[int, ...], path: Path, where: str) -> np.ndarray:
    """A float64 array of `shape`, given nested in that shape or flat (row-major)."""
    try:
        a = np.asarray(v)
    except (ValueError, TypeError):
        a = None
    if a is None or a.dtype.kind not in "iuf":
        raise _err(path, f"field '{where}' must be numbers of shape {shape}")
    n = int(np.prod(shape))
    if a.shape != shape and a.shape != (n,):
        raise _err(path, f"field '{where}' has shape {a.shape}, expected {shape}")
    a = a.astype(np.float64).reshape(shape)
    if not np.all(np.isfinite(a)):
        raise _err(path, f"field '{where}' has non-finite values")
    return a


def _rotation(v: Any, path: Path, where: str) -> np.ndarray:
    R = _array(v, (3, 3), path, where)
    if np.linalg.norm(R.T @ R - np.eye(3)) > _ROTATION_TOL or np.linalg.det(R) < 0:
        raise _err(path, f"field '{where}' is not a rotation matrix")
    return R


def _view_file(split_dir: Path, sub: str, name: str, ext: str) -> Path:
    return split_dir / sub / f"{name}{ext}"


def _check_name(name: str, where: Path) -> str:
    if not name or name in (".", "..") or "/" in name or "\\" in name or "\0" in name:
        raise _err(where, f"view name {name!r} is not a plain file name")
    return name


# ----------------------------------------------------------------------------------------------
# Public readers


def list_views(split_dir: PathLike) -> List[str]:
    """View names of a split: the lines of index.txt when present, else every rgb/*.png, sorted."""
    d = Path(split_dir)
    index = d / "index.txt"
    if index.is_file():
        try:
            text = index.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise _err(index, f"cannot read ({e})") from None
        return [_check_name(line.strip(), index) for line in text.splitlines() if line.strip()]
    rgb = d / "rgb"
    if not rgb.is_dir():
        raise _err(d, "neither index.txt nor an rgb/ folder: not a split directory")
    return sorted(p.stem for p in rgb.iterdir() if p.suffix == ".png" and p.is_file())


def read_meta(split_dir: PathLike, name: str) -> ViewMeta:
    """The metafile of one view."""
    path = _view_file(Path(split_dir), "metafile", name, ".json")
    j = _read_json(path)
    if not isinstance(j, dict):
        raise _err(path, "expected a JSON object")
    w = _int(_get(j, "width", path, ""), path, "width")
    h = _int(_get(j, "height", path, ""), path, "height")
    if not (0 < w <= _MAX_SIDE and 0 < h <= _MAX_SIDE):
        raise _err(path, f"field 'width'/'height' out of range ({w}x{h})")
    K = _array(_get(j, "camera_intrinsic", path, ""), (3, 3), path, "camera_intrinsic")
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise _err(path, "field 'camera_intrinsic' has a non-positive focal length")
    R = _rotation(_get(j, "world2camera_rotation", path, ""), path, "world2camera_rotation")
    t = _array(_get(j, "camera2world_translation", path, ""), (3,), path,
               "camera2world_translation")
    category = _str(_get(j, "category", path, ""), path, "category")
    ids = {}
    for key in ("model_id", "camera_idx", "render_idx"):
        ids[key] = _int(j[key], path, key) if key in j else 0
    qpos: Dict[str, float] = {}
    if "joint_qpos" in j:
        q = j["joint_qpos"]
        if not isinstance(q, dict):
            raise _err(path, "field 'joint_qpos' must be an object")
        for k, v in q.items():
            qpos[str(k)] = _number(v, path, f"joint_qpos.{k}")
    scale = _number(j["object_scale"], path, "object_scale") if "object_scale" in j else 1.0
    if not scale > 0:
        raise _err(path, "field 'object_scale' must be positive")
    return ViewMeta(name=name, width=w, height=h, K=K, cam_to_world=R, cam_position=t,
                    category=category, joint_qpos=qpos, object_scale=scale, **ids)


def _load_bbox_dict(split_dir: Path, name: str) -> Tuple[Path, Any]:
    jpath = _view_file(split_dir, "bbox", name, ".json")
    if jpath.is_file():
        return jpath, _read_json(jpath)
    ppath = _view_file(split_dir, "bbox", name, ".pkl")
    if ppath.is_file():
        # Unpickling runs code from the file: trusted data only (see the module docstring).
        try:
            with open(ppath, "rb") as f:
                return ppath, pickle.load(f)
        except Exception as e:  # a broken pickle can raise almost anything
            raise _err(ppath, f"cannot unpickle ({type(e).__name__}: {e})") from None
    raise _err(jpath, "missing file (and no bbox/.pkl either)")


def _part_from_dict(link: Any, v: Any, path: Path, meta: Optional[ViewMeta]) -> Part:
    where = f"bbox_pose_dict.{link}"
    if not isinstance(link, str) or not link:
        raise _err(path, f"'{where}': link names must be non-empty strings")
    if not isinstance(v, dict):
        raise _err(path, f"field '{where}' must be an object")
    cat = _int(_get(v, "category_id", path, where), path, _join(where, "category_id"))
    if not 0 <= cat < NUM_PART_CLASSES:
        raise _err(path, f"field '{where}.category_id' is {cat}, not a GAPart class (0-8)")
    if "category_name" in v:
        cname = _str(v["category_name"], path, _join(where, "category_name"))
        if class_from_name(cname) != cat:
            raise _err(path, f"field '{where}.category_name' {cname!r} disagrees with "
                             f"category_id {cat} ({CLASS_NAMES[cat]})")
    inst = _int(_get(v, "instance_id", path, where), path, _join(where, "instance_id"))
    if not 0 <= inst <= _MAX_INSTANCE_ID:
        raise _err(path, f"field '{where}.instance_id' is {inst}, out of range "
                         f"(0-{_MAX_INSTANCE_ID})")
    bbox = _array(_get(v, "bbox", path, where), (8, 3), path, _join(where, "bbox"))
    rw = _join(where, "pose_RTS_param")
    rts = _get(v, "pose_RTS_param", path, where)
    R_file = _rotation(_get(rts, "R", path, rw), path, _join(rw, "R"))
    T = _array(_get(rts, "T", path, rw), (3,), path, _join(rw, "T"))
    S = _array(_get(rts, "S", path, rw), (3,), path, _join(rw, "S"))
    if np.any(S < 0):
        raise _err(path, f"field '{rw}.S' has a negative extent")
    R_world = R_file.T.copy()
    if "pose_camera" in v:
        cw = _join(where, "pose_camera")
        pc = v["pose_camera"]
        pose = Pose(R=_rotation(_get(pc, "R", path, cw), path, _join(cw, "R")),
                    t=_array(_get(pc, "t", path, cw), (3,), path, _join(cw, "t")))
    elif meta is not None:
        C = meta.cam_to_world
        pose = Pose(R=C.T @ R_world, t=C.T @ (T - meta.cam_position))
    else:
        pose = Pose(R=np.full((3, 3), np.nan), t=np.full(3, np.nan))
    pixels = None
    if "pixels" in v:
        pixels = _int(v["pixels"], path, _join(where, "pixels"))
        if pixels < 0:
            raise _err(path, f"field '{where}.pixels' is negative")
    return Part(link_name=link, instance_id=inst, cls=cat, cls_name=CLASS_NAMES[cat],
                R_world=R_world, T_world=T, S=S, bbox_world=bbox, pose_camera=pose,
                pixels=pixels)


def read_parts(split_dir: PathLike, name: str, meta: Optional[ViewMeta] = None) -> List[Part]:
    """The part annotations of one view, sorted by instance id.

    ``meta`` (the view's metafile) is needed to compute ``pose_camera`` for files that lack it
    (GAPartNet's pickles); without it such poses are NaN. read_view passes it.
    """
    path, j = _load_bbox_dict(Path(split_dir), name)
    d = _get(j, "bbox_pose_dict", path, "")
    if not isinstance(d, dict):
        raise _err(path, "field 'bbox_pose_dict' must be an object")
    parts = [_part_from_dict(link, v, path, meta) for link, v in d.items()]
    parts.sort(key=lambda p: p.instance_id)
    for a, b in zip(parts, parts[1:]):
        if a.instance_id == b.instance_id:
            raise _err(path, f"field 'bbox_pose_dict.{b.link_name}.instance_id': "
                             f"{b.instance_id} repeats (also {a.link_name})")
    return parts


def _read_npz_map(path: Path, key: str, kind: str, shape: Tuple[int, int]) -> np.ndarray:
    """Array `key` of an .npz as float32 (kind 'f') or int32 (kind 'i'), checked against shape."""
    if not path.is_file():
        raise _err(path, "missing file")
    try:
        f = open(path, "rb")
    except OSError as e:
        raise _err(path, f"array '{key}': cannot read ({e})") from None
    with f:
        try:
            z = np.load(f, allow_pickle=False)
        except Exception as e:  # truncated / not a zip / pickled content
            raise _err(path, f"array '{key}': not a readable .npz archive "
                             f"({type(e).__name__}: {e})") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise _err(path, f"array '{key}': not an .npz archive (a bare .npy?)")
        with z:
            if key not in z.files:
                raise _err(path, f"missing array '{key}' (has {sorted(z.files)})")
            try:
                a = z[key]
            except Exception as e:  # truncated or corrupt member
                raise _err(path, f"array '{key}' is unreadable ({type(e).__name__}: {e})") from None
    if a.shape != shape:
        raise _err(path, f"array '{key}' has shape {a.shape}, the metafile says {shape} (HxW)")
    if kind == "f":
        if a.dtype.kind != "f":
            raise _err(path, f"array '{key}' has dtype {a.dtype}, expected float32")
        a = a.astype(np.float32, copy=False)
        if not np.all(np.isfinite(a)):
            raise _err(path, f"array '{key}' has non-finite values")
    else:
        if a.dtype.kind not in "iu":
            raise _err(path, f"array '{key}' has dtype {a.dtype}, expected int32")
        if a.dtype.itemsize > 4 or a.dtype == np.uint32:
            if a.size and (a.min() < np.iinfo(np.int32).min or a.max() > np.iinfo(np.int32).max):
                raise _err(path, f"array '{key}' has values outside int32")
        a = a.astype(np.int32, copy=False)
    return np.ascontiguousarray(a)


def _read_rgb(path: Path, shape: Tuple[int, int]) -> np.ndarray:
    if not path.is_file():
        raise _err(path, "missing file")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise _err(path, "not a readable PNG")
    if bgr.shape[:2] != shape:
        raise _err(path, f"image is {bgr.shape[1]}x{bgr.shape[0]}, the metafile says "
                         f"{shape[1]}x{shape[0]} (width/height)")
    return np.ascontiguousarray(bgr[:, :, ::-1])


def _check_segmentation(path: Path, bbox_name: str, semantic: np.ndarray, instance: np.ndarray,
                        parts: List[Part]) -> None:
    """Every instance pixel belongs to an annotated part and carries that part's class."""
    ys, xs = np.nonzero(instance >= 0)
    if ys.size == 0:
        return
    ids = instance[ys, xs]
    part_ids = np.array([p.instance_id for p in parts], dtype=np.int64)  # sorted
    part_cls = np.array([p.cls for p in parts], dtype=np.int64)
    pos = np.searchsorted(part_ids, ids)
    known = pos < part_ids.size
    known[known] = part_ids[pos[known]] == ids[known]
    if not np.all(known):
        i = int(np.argmin(known))
        raise _err(path, f"field 'instance_segmentation': pixel ({xs[i]},{ys[i]}) has instance "
                         f"{ids[i]} which {bbox_name} lacks")
    good = part_cls[pos] == semantic[ys, xs]
    if not np.all(good):
        i = int(np.argmin(good))
        raise _err(path, f"field 'semantic_segmentation': pixel ({xs[i]},{ys[i]}) has class "
                         f"{semantic[ys[i], xs[i]]}, its instance {ids[i]} is category_id "
                         f"{part_cls[pos[i]]}")


def read_view(split_dir: PathLike, name: str, rgb: bool = True, depth: bool = True,
              segmentation: bool = True) -> View:
    """One view; the flags skip images the caller does not need (fields left None).

    With segmentation, every instance pixel is checked to belong to an annotated part of the same
    class, and parts whose file has no ``pixels`` get it counted from the instance map.
    Raises ViewError (a ValueError) naming the file and field on any malformed or missing input.
    A ``bbox/<name>.pkl`` is unpickled when no ``.json`` exists: trusted data only.
    """
    d = Path(split_dir)
    _check_name(name, d)
    meta = read_meta(d, name)
    parts = read_parts(d, name, meta)
    shape = (meta.height, meta.width)
    view = View(meta=meta, parts=parts)
    if rgb:
        view.rgb = _read_rgb(_view_file(d, "rgb", name, ".png"), shape)
    if depth:
        view.depth = _read_npz_map(_view_file(d, "depth", name, ".npz"), "depth_map", "f", shape)
    if segmentation:
        p = _view_file(d, "segmentation", name, ".npz")
        view.semantic = _read_npz_map(p, "semantic_segmentation", "i", shape)
        view.instance = _read_npz_map(p, "instance_segmentation", "i", shape)
        bbox_json = _view_file(d, "bbox", name, ".json")
        bbox_name = f"bbox/{name}{'.json' if bbox_json.is_file() else '.pkl'}"
        _check_segmentation(p, bbox_name, view.semantic, view.instance, parts)
        if any(part.pixels is None for part in parts):
            ids, counts = np.unique(view.instance[view.instance >= 0], return_counts=True)
            count_of = dict(zip(ids.tolist(), counts.tolist()))
            for part in parts:
                if part.pixels is None:
                    part.pixels = int(count_of.get(part.instance_id, 0))
    return view


def part_mask(view: View, part: Union[Part, int]) -> np.ndarray:
    """HxW bool mask of a part's pixels (instance_segmentation == its instance id)."""
    if view.instance is None:
        raise ValueError(f"view {view.name}: read without segmentation, no part masks")
    inst = part.instance_id if isinstance(part, Part) else int(part)
    return view.instance == inst


def iter_split(split_dir: PathLike, rgb: bool = True, depth: bool = True,
               segmentation: bool = True) -> Iterator[View]:
    """Yields every view of a split in list_views order (no torch; wrap it in a Dataset if needed)."""
    for name in list_views(split_dir):
        yield read_view(split_dir, name, rgb=rgb, depth=depth, segmentation=segmentation)
