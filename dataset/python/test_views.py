"""Tests of dfgap_dataset (run: /usr/bin/python3 -m unittest -v test_views, from dataset/python).

The views are written here with numpy / OpenCV / json / pickle in both bbox formats (our JSON and
GAPartNet's pickle). When DFGAP_FIXTURE_DIR names an existing split (the committed fixture made by
the C++ generator), every view of it is also read and checked for consistency.
"""

import json
import os
import pickle
import shutil
import tempfile
import unittest
from pathlib import Path

import cv2
import numpy as np

import dfgap_dataset as dd

W, H = 32, 24
NAME = "StorageFurniture_7_0_1"
BG_RGB = (216, 206, 189)


def rot(axis, angle):
    v = np.asarray(axis, dtype=np.float64)
    v = v / np.linalg.norm(v) * angle
    R, _ = cv2.Rodrigues(v.reshape(3, 1))
    return R


class Scene:
    """A small camera and two parts, with the images that go with them."""

    def __init__(self):
        self.K = np.array([[30.0, 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]])
        self.C = rot([0.3, -1.0, 0.4], 2.1)  # cam_to_world
        self.pos = np.array([1.5, -3.0, 2.0])
        # (link, instance, class, R_world, depth along the optical axis, S, pixel rectangle)
        self.parts = [
            ("link_drawer", 0, 4, rot([1, 2, 3], 0.7), 2.0, np.array([0.3, 0.2, 0.1]),
             (4, 3, 14, 10)),
            ("link_handle", 3, 0, rot([0, 1, 0], -1.2), 1.8, np.array([0.12, 0.02, 0.03]),
             (18, 12, 27, 20)),
        ]
        self.instance = np.full((H, W), dd.PIXEL_BACKGROUND, np.int32)
        self.semantic = np.full((H, W), dd.PIXEL_BACKGROUND, np.int32)
        self.instance[2:22, 2:30] = dd.PIXEL_OBJECT_BODY
        self.semantic[2:22, 2:30] = dd.PIXEL_OBJECT_BODY
        self.rgb = np.zeros((H, W, 3), np.uint8)
        self.rgb[:] = BG_RGB
        self.rgb[2:22, 2:30] = (90, 90, 90)
        for _, inst, cls, _, _, _, (x0, y0, x1, y1) in self.parts:
            self.instance[y0:y1, x0:x1] = inst
            self.semantic[y0:y1, x0:x1] = cls
        self.rgb[3:10, 4:14] = (255, 0, 0)
        self.rgb[12:20, 18:27] = (0, 0, 255)
        self.depth = np.where(self.instance == dd.PIXEL_BACKGROUND, 0.0, 2.0).astype(np.float32)

    def T_world(self, z):
        return self.pos + self.C @ np.array([0.05, -0.02, z])

    def write_common(self, d: Path, name: str, meta_extra=None):
        for sub in ("rgb", "depth", "segmentation", "bbox", "metafile"):
            (d / sub).mkdir(parents=True, exist_ok=True)
        assert cv2.imwrite(str(d / "rgb" / f"{name}.png"), self.rgb[:, :, ::-1].copy())
        np.savez_compressed(d / "depth" / f"{name}.npz", depth_map=self.depth)
        np.savez_compressed(d / "segmentation" / f"{name}.npz",
                            semantic_segmentation=self.semantic,
                            instance_segmentation=self.instance)
        meta = {
            "model_id": 7, "category": "StorageFurniture", "camera_idx": 0, "render_idx": 1,
            "width": W, "height": H,
            "joint_qpos": {"joint_0": 0.12, "joint_1": -0.5},
            "camera_pos": self.pos.tolist(),
            "camera_intrinsic": self.K.reshape(-1).tolist(),
            "world2camera_rotation": self.C.reshape(-1).tolist(),
            "camera2world_translation": self.pos.tolist(),
            "target_gaparts": list(dd.CLASS_NAMES),
        }
        meta.update(meta_extra or {})
        (d / "metafile" / f"{name}.json").write_text(json.dumps(meta))

    def write_json(self, d: Path, name: str = NAME):
        self.write_common(d, name)
        dct = {}
        for link, inst, cls, Rw, z, S, _ in reversed(self.parts):  # file order != id order
            T = self.T_world(z)
            bbox = dd.canonical_corners(S) @ Rw.T + T
            dct[link] = {
                "bbox": bbox.tolist(), "category_id": cls, "category_name": dd.CLASS_NAMES[cls],
                "instance_id": inst,
                "pose_RTS_param": {"R": Rw.T.tolist(), "T": T.tolist(), "S": S.tolist()},
                "pose_camera": {"R": (self.C.T @ Rw).tolist(),
                                "t": (self.C.T @ (T - self.pos)).tolist()},
                "pixels": int(np.sum(self.instance == inst)),
            }
        (d / "bbox" / f"{name}.json").write_text(json.dumps({"bbox_pose_dict": dct}))

    def write_pickle(self, d: Path, name: str = NAME):
        """As GAPartNet's renderer: numpy arrays and ints, no pose_camera / category_name."""
        self.write_common(d, name)
        dct = {}
        for link, inst, cls, Rw, z, S, _ in self.parts:
            T = self.T_world(z)
            bbox = dd.canonical_corners(S) @ Rw.T + T
            dct[link] = {
                "bbox": bbox, "category_id": cls, "instance_id": np.int64(inst),
                "pose_RTS_param": {"R": Rw.T.copy(), "T": T, "S": S,
                                   "scaler": float(np.linalg.norm(S))},
            }
        with open(d / "bbox" / f"{name}.pkl", "wb") as f:
            pickle.dump({"bbox_pose_dict": dct}, f)


class TempDirCase(unittest.TestCase):
    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="dfgap_views_"))
        self.scene = Scene()

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)


class ReadTest(TempDirCase):
    def check_common(self, v):
        s = self.scene
        self.assertEqual(v.name, NAME)
        m = v.meta
        self.assertEqual((m.width, m.height), (W, H))
        np.testing.assert_allclose(m.K, s.K)
        np.testing.assert_allclose(m.cam_to_world, s.C)
        np.testing.assert_allclose(m.cam_position, s.pos)
        self.assertEqual(m.category, "StorageFurniture")
        self.assertEqual((m.model_id, m.camera_idx, m.render_idx), (7, 0, 1))
        self.assertEqual(m.joint_qpos, {"joint_0": 0.12, "joint_1": -0.5})
        self.assertEqual(v.rgb.shape, (H, W, 3))
        self.assertEqual(v.rgb.dtype, np.uint8)
        self.assertEqual(tuple(v.rgb[5, 5]), (255, 0, 0))  # RGB order, not BGR
        self.assertEqual(tuple(v.rgb[0, 0]), BG_RGB)
        self.assertEqual(v.depth.dtype, np.float32)
        np.testing.assert_array_equal(v.depth, s.depth)
        self.assertEqual(v.semantic.dtype, np.int32)
        np.testing.assert_array_equal(v.semantic, s.semantic)
        np.testing.assert_array_equal(v.instance, s.instance)
        self.assertEqual([p.instance_id for p in v.parts], [0, 3])
        for p, (link, inst, cls, Rw, z, S, rect) in zip(v.parts, s.parts):
            self.assertEqual(p.link_name, link)
            self.assertEqual(p.cls, cls)
            self.assertEqual(p.cls_name, dd.CLASS_NAMES[cls])
            np.testing.assert_allclose(p.R_world, Rw, atol=1e-12)
            np.testing.assert_allclose(p.T_world, s.T_world(z), atol=1e-12)
            np.testing.assert_allclose(p.S, S)
            self.assertEqual(p.bbox_world.shape, (8, 3))
            np.testing.assert_allclose(p.bbox_world,
                                       dd.canonical_corners(S) @ Rw.T + s.T_world(z), atol=1e-12)
            # The part origin seen through the camera lies on the optical axis's near side.
            np.testing.assert_allclose(p.pose_camera.t, [0.05, -0.02, z], atol=1e-9)
            np.testing.assert_allclose(p.pose_camera.R, s.C.T @ Rw, atol=1e-9)
            np.testing.assert_allclose(m.world_to_camera(p.T_world), p.pose_camera.t, atol=1e-9)
            x0, y0, x1, y1 = rect
            mask = dd.part_mask(v, p)
            self.assertEqual(mask.dtype, np.bool_)
            self.assertEqual(int(mask.sum()), (x1 - x0) * (y1 - y0))
            self.assertEqual(p.pixels, (x1 - x0) * (y1 - y0))
            self.assertTrue(mask[y0, x0] and not mask[y0 - 1, x0])
        self.assertEqual(v.part_by_instance(3).link_name, "link_handle")
        self.assertIsNone(v.part_by_instance(1))
        uv = m.project(np.array([[0.0, 0.0, 2.0], [0.3, -0.6, 3.0]]))
        np.testing.assert_allclose(uv, [[15.5, 11.5], [18.5, 5.5]])

    def test_json_view(self):
        self.scene.write_json(self.dir)
        self.check_common(dd.read_view(self.dir, NAME))

    def test_pickle_view(self):
        self.scene.write_pickle(self.dir)
        v = dd.read_view(self.dir, NAME)
        self.check_common(v)  # pose_camera computed, cls_name derived, pixels counted

    def test_json_preferred_over_pickle(self):
        self.scene.write_pickle(self.dir)
        self.scene.write_json(self.dir)
        with open(self.dir / "bbox" / f"{NAME}.pkl", "wb") as f:
            f.write(b"not a pickle")  # would fail if read
        self.check_common(dd.read_view(self.dir, NAME))

    def test_pickle_parts_without_meta_have_nan_camera_pose(self):
        self.scene.write_pickle(self.dir)
        parts = dd.read_parts(self.dir, NAME)
        self.assertTrue(np.all(np.isnan(parts[0].pose_camera.R)))
        self.assertIsNone(parts[0].pixels)

    def test_fields_can_be_skipped(self):
        self.scene.write_json(self.dir)
        v = dd.read_view(self.dir, NAME, rgb=False, depth=False, segmentation=False)
        self.assertIsNone(v.rgb)
        self.assertIsNone(v.depth)
        self.assertIsNone(v.semantic)
        self.assertIsNone(v.instance)
        self.assertEqual(len(v.parts), 2)
        with self.assertRaises(ValueError):
            dd.part_mask(v, v.parts[0])
        # Skipped files are not even opened.
        (self.dir / "rgb" / f"{NAME}.png").unlink()
        (self.dir / "depth" / f"{NAME}.npz").unlink()
        dd.read_view(self.dir, NAME, rgb=False, depth=False)

    def test_list_views_and_iter_split(self):
        self.scene.write_json(self.dir, "Box_1_0_0")
        self.scene.write_pickle(self.dir, "Box_0_0_0")
        self.assertEqual(dd.list_views(self.dir), ["Box_0_0_0", "Box_1_0_0"])  # rgb/*.png
        (self.dir / "index.txt").write_text("Box_1_0_0\n\nBox_0_0_0\n")
        self.assertEqual(dd.list_views(self.dir), ["Box_1_0_0", "Box_0_0_0"])  # index order
        views = list(dd.iter_split(self.dir, depth=False))
        self.assertEqual([v.name for v in views], ["Box_1_0_0", "Box_0_0_0"])
        self.assertIsNone(views[0].depth)
        self.assertEqual(views[1].rgb.shape, (H, W, 3))

    def test_int64_and_float64_maps_are_narrowed(self):
        s = self.scene
        s.write_json(self.dir)
        np.savez_compressed(self.dir / "depth" / f"{NAME}.npz",
                            depth_map=s.depth.astype(np.float64))
        np.savez_compressed(self.dir / "segmentation" / f"{NAME}.npz",
                            semantic_segmentation=s.semantic.astype(np.int64),
                            instance_segmentation=s.instance.astype(np.int64))
        v = dd.read_view(self.dir, NAME)
        self.assertEqual(v.depth.dtype, np.float32)
        self.assertEqual(v.instance.dtype, np.int32)
        np.testing.assert_array_equal(v.instance, s.instance)


class BadInputTest(TempDirCase):
    """Each broken input raises a ValueError naming the file and the field."""

    def setUp(self):
        super().setUp()
        self.scene.write_json(self.dir)

    def assert_fails(self, file_rel, *words, name=NAME, **kw):
        with self.assertRaises(ValueError) as cm:
            dd.read_view(self.dir, name, **kw)
        msg = str(cm.exception)
        self.assertIn(str(self.dir / file_rel), msg)
        for w in words:
            self.assertIn(w, msg)
        return msg

    def edit_json(self, rel, fn):
        p = self.dir / rel
        j = json.loads(p.read_text())
        fn(j)
        p.write_text(json.dumps(j))

    def edit_part(self, fn, link="link_drawer"):
        self.edit_json(f"bbox/{NAME}.json", lambda j: fn(j["bbox_pose_dict"][link]))

    def test_truncated_depth_npz(self):
        p = self.dir / "depth" / f"{NAME}.npz"
        data = p.read_bytes()
        p.write_bytes(data[: len(data) // 2])
        self.assert_fails(f"depth/{NAME}.npz", "depth_map", ".npz")

    def test_truncated_member_inside_npz(self):
        # A valid zip whose .npy member is cut short.
        import io
        import zipfile
        buf = io.BytesIO()
        np.save(buf, self.scene.depth)
        raw = buf.getvalue()
        with zipfile.ZipFile(self.dir / "depth" / f"{NAME}.npz", "w") as z:
            z.writestr("depth_map.npy", raw[: len(raw) - 40])
        self.assert_fails(f"depth/{NAME}.npz", "depth_map")

    def test_not_a_zip(self):
        (self.dir / "segmentation" / f"{NAME}.npz").write_bytes(b"garbage" * 10)
        self.assert_fails(f"segmentation/{NAME}.npz", "semantic_segmentation")

    def test_depth_shape_disagrees_with_metafile(self):
        np.savez_compressed(self.dir / "depth" / f"{NAME}.npz",
                            depth_map=np.zeros((H, W + 1), np.float32))
        self.assert_fails(f"depth/{NAME}.npz", "depth_map", "shape")

    def test_depth_wrong_dtype_and_nan(self):
        np.savez_compressed(self.dir / "depth" / f"{NAME}.npz",
                            depth_map=np.zeros((H, W), np.int32))
        self.assert_fails(f"depth/{NAME}.npz", "depth_map", "dtype")
        d = self.scene.depth.copy()
        d[0, 0] = np.nan
        np.savez_compressed(self.dir / "depth" / f"{NAME}.npz", depth_map=d)
        self.assert_fails(f"depth/{NAME}.npz", "depth_map", "non-finite")

    def test_missing_segmentation_key(self):
        np.savez_compressed(self.dir / "segmentation" / f"{NAME}.npz",
                            semantic_segmentation=self.scene.semantic)
        self.assert_fails(f"segmentation/{NAME}.npz", "instance_segmentation")

    def test_missing_files(self):
        for rel in (f"rgb/{NAME}.png", f"depth/{NAME}.npz", f"segmentation/{NAME}.npz",
                    f"metafile/{NAME}.json"):
            with self.subTest(rel=rel):
                self.tearDown()
                self.setUp()
                (self.dir / rel).unlink()
                self.assert_fails(rel, "missing")
        self.scene.write_json(self.dir)
        (self.dir / "bbox" / f"{NAME}.json").unlink()
        self.assert_fails(f"bbox/{NAME}.json", "missing")

    def test_rgb_size_disagrees_with_metafile(self):
        cv2.imwrite(str(self.dir / "rgb" / f"{NAME}.png"), np.zeros((H, W - 2, 3), np.uint8))
        self.assert_fails(f"rgb/{NAME}.png", "width/height")

    def test_rgb_not_png(self):
        (self.dir / "rgb" / f"{NAME}.png").write_bytes(b"\x89PNG broken")
        self.assert_fails(f"rgb/{NAME}.png", "PNG")

    def test_metafile_fields(self):
        rel = f"metafile/{NAME}.json"
        cases = [
            ("width", lambda j: j.pop("width")),
            ("height", lambda j: j.update(height="24")),
            ("camera_intrinsic", lambda j: j.update(camera_intrinsic=[1, 2, 3])),
            ("camera_intrinsic", lambda j: j.update(camera_intrinsic=[0] * 9)),
            ("world2camera_rotation", lambda j: j.update(world2camera_rotation=[2, 0, 0, 0, 1, 0, 0, 0, 1])),
            ("camera2world_translation", lambda j: j.pop("camera2world_translation")),
            ("category", lambda j: j.update(category=3)),
            ("model_id", lambda j: j.update(model_id=1.5)),
            ("joint_qpos", lambda j: j.update(joint_qpos=[0.1])),
            ("joint_qpos.joint_0", lambda j: j["joint_qpos"].update(joint_0="x")),
        ]
        for field, fn in cases:
            with self.subTest(field=field):
                self.scene.write_common(self.dir, NAME)
                self.edit_json(rel, fn)
                self.assert_fails(rel, field)

    def test_metafile_nan_and_broken_json(self):
        rel = f"metafile/{NAME}.json"
        p = self.dir / rel
        p.write_text(p.read_text().replace('"width": 32', '"width": NaN'))
        self.assert_fails(rel, "JSON")
        p.write_text('{"width": 3')
        self.assert_fails(rel, "JSON")

    def test_bbox_fields(self):
        rel = f"bbox/{NAME}.json"
        cases = [
            ("bbox_pose_dict.link_drawer.pose_RTS_param.R",
             lambda p: p["pose_RTS_param"].update(R=[[1, 0, 0], [0, 1, 0], [0, 0, 2]])),
            ("bbox_pose_dict.link_drawer.pose_RTS_param.R",  # a reflection
             lambda p: p["pose_RTS_param"].update(R=[[-1, 0, 0], [0, 1, 0], [0, 0, 1]])),
            ("bbox_pose_dict.link_drawer.pose_RTS_param.R",
             lambda p: p["pose_RTS_param"].update(R=[[1, 0], [0, 1]])),
            ("bbox_pose_dict.link_drawer.pose_RTS_param.T", lambda p: p["pose_RTS_param"].pop("T")),
            ("bbox_pose_dict.link_drawer.pose_RTS_param.S",
             lambda p: p["pose_RTS_param"].update(S=[1, "a", 2])),
            ("bbox_pose_dict.link_drawer.pose_RTS_param", lambda p: p.update(pose_RTS_param=[1])),
            ("bbox_pose_dict.link_drawer.bbox", lambda p: p.update(bbox=p["bbox"][:7])),
            ("bbox_pose_dict.link_drawer.category_id", lambda p: p.update(category_id=9)),
            ("bbox_pose_dict.link_drawer.category_id", lambda p: p.pop("category_id")),
            ("bbox_pose_dict.link_drawer.category_name", lambda p: p.update(category_name="hinge_lid")),
            ("bbox_pose_dict.link_drawer.instance_id", lambda p: p.update(instance_id=True)),
            ("bbox_pose_dict.link_drawer.instance_id", lambda p: p.update(instance_id=3)),  # repeat
            ("bbox_pose_dict.link_drawer.pose_camera.R",
             lambda p: p["pose_camera"].update(R=[[0, 0, 0]] * 3)),
            ("bbox_pose_dict.link_drawer.pixels", lambda p: p.update(pixels=-1)),
        ]
        for field, fn in cases:
            with self.subTest(field=field):
                self.scene.write_json(self.dir)
                self.edit_part(fn)
                self.assert_fails(rel, field)
        self.scene.write_json(self.dir)
        self.edit_json(rel, lambda j: j.pop("bbox_pose_dict"))
        self.assert_fails(rel, "bbox_pose_dict")

    def test_instance_pixel_without_part(self):
        s = self.scene
        inst = s.instance.copy()
        inst[0, 0] = 5
        np.savez_compressed(self.dir / "segmentation" / f"{NAME}.npz",
                            semantic_segmentation=s.semantic, instance_segmentation=inst)
        self.assert_fails(f"segmentation/{NAME}.npz", "instance_segmentation", "(0,0)",
                          f"bbox/{NAME}.json")

    def test_semantic_disagrees_with_part_class(self):
        s = self.scene
        sem = s.semantic.copy()
        sem[5, 6] = 2
        np.savez_compressed(self.dir / "segmentation" / f"{NAME}.npz",
                            semantic_segmentation=sem, instance_segmentation=s.instance)
        self.assert_fails(f"segmentation/{NAME}.npz", "semantic_segmentation", "(6,5)")

    def test_bad_pickles(self):
        (self.dir / "bbox" / f"{NAME}.json").unlink()
        self.scene.write_pickle(self.dir)
        p = self.dir / "bbox" / f"{NAME}.pkl"
        with open(p, "rb") as f:
            good = pickle.load(f)
        good["bbox_pose_dict"]["link_drawer"]["pose_RTS_param"]["R"] = np.eye(3) * 1.1
        with open(p, "wb") as f:
            pickle.dump(good, f)
        self.assert_fails(f"bbox/{NAME}.pkl", "bbox_pose_dict.link_drawer.pose_RTS_param.R",
                          "rotation")
        data = pickle.dumps({"bbox_pose_dict": {}})
        p.write_bytes(data[:-3])
        self.assert_fails(f"bbox/{NAME}.pkl", "unpickle")
        with open(p, "wb") as f:
            pickle.dump([1, 2], f)
        self.assert_fails(f"bbox/{NAME}.pkl", "object")

    def test_not_a_split_and_bad_index(self):
        with self.assertRaises(ValueError) as cm:
            dd.list_views(self.dir / "nowhere")
        self.assertIn("nowhere", str(cm.exception))
        (self.dir / "index.txt").write_text("../escape\n")
        with self.assertRaises(ValueError) as cm:
            dd.list_views(self.dir)
        self.assertIn("index.txt", str(cm.exception))

    def test_missing_view(self):
        self.assert_fails("metafile/Nope_0_0_0.json", "missing", name="Nope_0_0_0")


FIXTURE = os.environ.get("DFGAP_FIXTURE_DIR", "")


@unittest.skipUnless(FIXTURE and os.path.isdir(FIXTURE),
                     "DFGAP_FIXTURE_DIR unset or missing (no committed fixture split yet)")
class FixtureTest(unittest.TestCase):
    """Consistency of the committed fixture split written by the C++ generator."""

    def test_every_view(self):
        d = Path(FIXTURE)
        names = dd.list_views(d)
        self.assertGreater(len(names), 0, f"{d}: no views")
        for name in names:
            with self.subTest(view=name):
                v = dd.read_view(d, name)  # also checks instance pixels vs parts and classes
                m = v.meta
                self.assertEqual(v.rgb.shape, (m.height, m.width, 3))
                ids = {p.instance_id: p for p in v.parts}
                present = np.unique(v.instance[v.instance >= 0])
                self.assertTrue(set(present.tolist()) <= set(ids), "instance pixels without part")
                for i in present.tolist():
                    cls = np.unique(v.semantic[v.instance == i])
                    self.assertEqual(cls.tolist(), [ids[i].cls])
                body = v.instance == dd.PIXEL_OBJECT_BODY
                self.assertTrue(np.all(v.semantic[body] == dd.PIXEL_OBJECT_BODY))
                bg = v.instance == dd.PIXEL_BACKGROUND
                self.assertTrue(np.all(v.semantic[bg] == dd.PIXEL_BACKGROUND))
                self.assertTrue(np.all(v.depth[bg] == 0), "background pixels with depth")
                self.assertTrue(np.all(v.depth[~bg] > 0), "geometry pixels without depth")
                raw = None
                jpath = d / "bbox" / f"{name}.json"
                if jpath.is_file():
                    raw = json.loads(jpath.read_text())["bbox_pose_dict"]
                for p in v.parts:
                    # pose_camera as written equals the world pose seen through the camera.
                    if raw is not None:
                        self.assertIn("pose_camera", raw[p.link_name])
                    R_expect = m.cam_to_world.T @ p.R_world
                    t_expect = m.world_to_camera(p.T_world)
                    np.testing.assert_allclose(p.pose_camera.R, R_expect, atol=1e-5)
                    np.testing.assert_allclose(p.pose_camera.t, t_expect, atol=1e-5)
                    np.testing.assert_allclose(
                        p.bbox_world, dd.canonical_corners(p.S) @ p.R_world.T + p.T_world,
                        atol=1e-4, err_msg=f"{p.link_name}: bbox vs pose_RTS_param")
                    self.assertEqual(p.pixels, int(np.sum(dd.part_mask(v, p))),
                                     f"{p.link_name}: pixels vs instance map")


if __name__ == "__main__":
    unittest.main()


@unittest.skipUnless(FIXTURE and os.path.isdir(FIXTURE), "DFGAP_FIXTURE_DIR unset or missing")
class StatsTest(unittest.TestCase):
    def test_table_counts_the_fixture(self):
        import contextlib
        import io

        from dfgap_dataset import stats

        root = Path(FIXTURE).parent
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            self.assertEqual(stats.main(["stats", str(root)]), 0)
        rows = {line.split("|")[1].strip(): line for line in out.getvalue().splitlines()[2:]}
        self.assertEqual(set(rows), {"train", "val", "test-seen", "test-unseen"})
        views, counts = stats.split_counts(Path(FIXTURE))
        cells = [c.strip() for c in rows["train"].split("|")[2:-1]]
        self.assertEqual(int(cells[0]), views)
        self.assertEqual([int(c) for c in cells[1:]], [counts[i] for i in range(dd.NUM_PART_CLASSES)])
        self.assertEqual(sum(counts.values()), sum(len(dd.read_parts(Path(FIXTURE), n)) for n in dd.list_views(Path(FIXTURE))))
        self.assertEqual(stats.main(["stats"]), 2)

    def test_any_split_folder_by_any_name(self):
        import contextlib
        import io

        from dfgap_dataset import stats

        def table(path):
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                rc = stats.main(["stats", str(path)])
            return rc, [line.split("|")[1].strip() for line in out.getvalue().splitlines()[2:]], err.getvalue()

        views, _ = stats.split_counts(Path(FIXTURE))
        rc, rows, _ = table(FIXTURE)  # a split itself: one row, named by its folder
        self.assertEqual((rc, rows), (0, [Path(FIXTURE).name]))
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            for name in ("calibration", "test-gripper", "val"):
                (root / name).symlink_to(Path(FIXTURE).resolve(), target_is_directory=True)
            (root / "notes").mkdir()
            rc, rows, _ = table(root)
            self.assertEqual((rc, rows), (0, ["val", "calibration", "test-gripper"]))
            rc, rows, err = table(root / "notes")
            self.assertEqual(rc, 1)
            self.assertIn("neither a split", err)


EVAL_BIN = os.environ.get("DFGAP_EVAL", "")


class RleTest(unittest.TestCase):
    def test_round_trip(self):
        from dfgap_dataset import evaluation as ev

        rng = np.random.RandomState(0)
        for shape in [(1, 1), (3, 5), (20, 20)]:
            m = rng.rand(*shape) > 0.5
            rle = ev.rle_encode(m)
            self.assertEqual(sum(rle["counts"]), m.size)
            np.testing.assert_array_equal(ev.rle_decode(rle), m)
        self.assertEqual(ev.rle_encode(np.ones((2, 2)))["counts"], [0, 4])
        self.assertEqual(ev.rle_encode(np.array([[0, 1], [1, 0]]))["counts"], [1, 2, 1])
        with self.assertRaises(ValueError):
            ev.rle_decode({"size": [2, 2], "counts": [1, 2]})


@unittest.skipUnless(FIXTURE and os.path.isdir(FIXTURE) and EVAL_BIN and os.path.isfile(EVAL_BIN),
                     "needs the fixture and the built dfgap-eval")
class EvaluatorFromPythonTest(unittest.TestCase):
    """Predictions written in Python score as the C++ evaluator says."""

    def test_ground_truth_scores_100_and_a_miss_scores_less(self):
        from dfgap_dataset import evaluation as ev

        root = Path(FIXTURE).parent
        splits = [root / "test-seen", root / "test-unseen"]
        views = []
        for d in splits:
            for v in dd.iter_split(d, rgb=False, depth=False):
                views.append({"name": v.name, "parts": [
                    ev.prediction_part(p.cls, 1.0, dd.part_mask(v, p), p.pose_camera.R, p.pose_camera.t)
                    for p in v.parts]})
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "p.jsonl"
            ev.write_predictions(path, views)
            r = ev.evaluate(splits, path, EVAL_BIN)
            for g in ("seen", "unseen", "all"):
                self.assertAlmostEqual(r["groups"][g]["ap50"], 100.0)
                self.assertAlmostEqual(r["groups"][g]["rotation_deg"], 0.0, places=6)
            views[0]["parts"] = []  # the first seen view's parts are all missed
            ev.write_predictions(path, views)
            r = ev.evaluate(splits, path, EVAL_BIN)
            self.assertLess(r["groups"]["seen"]["ap50"], 100.0)
            self.assertAlmostEqual(r["groups"]["unseen"]["ap50"], 100.0)
            views[0]["name"] = "Nope_0_0_0"
            ev.write_predictions(path, views)
            with self.assertRaises(ev.EvaluationError) as e:
                ev.evaluate(splits, path, EVAL_BIN)
            self.assertIn("Nope_0_0_0", str(e.exception))
