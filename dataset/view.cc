#include "dataset/view.h"

#include <algorithm>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/atomic_file.h"
#include "common/json_fields.h"
#include "dataset/npz.h"

namespace fs = std::filesystem;

namespace dfgap {
namespace {

fs::path file_of(const fs::path& dir, const char* sub, const std::string& name, const char* ext) {
  return dir / sub / (name + ext);
}

json::json part_json(const PartAnnotation& p, const CameraModel& cam) {
  json::json bbox = json::json::array();
  for (const auto& c : p.bbox_world) bbox.push_back(json::vector(c));
  const PartPose pc = p.pose_in(cam);
  return {
      {"bbox", bbox},
      {"category_id", static_cast<int>(p.cls)},
      {"category_name", std::string(part_class_name(p.cls))},
      {"instance_id", p.instance_id},
      // GAPartNet's row-vector convention: bbox = corners(S) @ R + T.
      {"pose_RTS_param",
       {{"R", json::matrix(p.R_world.transpose())}, {"T", json::vector(p.T_world)}, {"S", json::vector(p.S)}}},
      {"pose_camera", {{"R", json::matrix(pc.R)}, {"t", json::vector(pc.t)}}},
      {"pixels", p.pixels},
  };
}

Result<PartAnnotation> part_from_json(const std::string& link, const json::json& j,
                                      const std::string& where) {
  json::Reader r(j, where);
  PartAnnotation p;
  p.link_name = link;
  auto cat = r.integer("category_id");
  if (!cat) return cat.error();
  auto cls = part_class_from_index(*cat);
  if (!cls) return Error{where + ": category_id " + std::to_string(*cat) + " is not a GAPart class (0-8)"};
  p.cls = *cls;
  auto inst = r.integer("instance_id");
  if (!inst) return inst.error();
  p.instance_id = *inst;
  auto bbox = r.numbers("bbox", 24, 8);
  if (!bbox) return bbox.error();
  for (int i = 0; i < 8; ++i) p.bbox_world[i] = bbox->segment<3>(3 * i);
  auto rts = r.field("pose_RTS_param");
  if (!rts) return rts.error();
  json::Reader rr(**rts, where + ".pose_RTS_param");
  auto R = rr.numbers("R", 9, 3);
  auto T = rr.numbers("T", 3);
  auto S = rr.numbers("S", 3);
  if (!R) return R.error();
  if (!T) return T.error();
  if (!S) return S.error();
  p.R_world = json::to_matrix(*R).transpose();
  p.T_world = *T;
  p.S = *S;
  if ((p.R_world.transpose() * p.R_world - Eigen::Matrix3d::Identity()).norm() > 1e-3 ||
      p.R_world.determinant() < 0)
    return Error{where + ".pose_RTS_param.R: not a rotation matrix"};
  if (j.contains("pixels")) {
    auto px = r.integer("pixels");
    if (!px) return px.error();
    p.pixels = *px;
  }
  return p;
}

}  // namespace

Eigen::Vector3d CameraModel::world_to_camera(const Eigen::Vector3d& p_world) const {
  return cam_to_world.transpose() * (p_world - position);
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p) const {
  return {K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2)};
}

PartPose PartAnnotation::pose_in(const CameraModel& cam) const {
  return {cam.cam_to_world.transpose() * R_world, cam.world_to_camera(T_world)};
}

std::array<Eigen::Vector3d, 8> canonical_corners(const Eigen::Vector3d& S) {
  const Eigen::Vector3d h = S / 2;
  return {{{-h.x(), h.y(), h.z()}, {h.x(), h.y(), h.z()}, {h.x(), -h.y(), h.z()}, {-h.x(), -h.y(), h.z()},
           {-h.x(), h.y(), -h.z()}, {h.x(), h.y(), -h.z()}, {h.x(), -h.y(), -h.z()}, {-h.x(), -h.y(), -h.z()}}};
}

std::string view_name(const std::string& category, int model_id, int camera_idx, int render_idx) {
  return category + "_" + std::to_string(model_id) + "_" + std::to_string(camera_idx) + "_" +
         std::to_string(render_idx);
}

Result<std::vector<std::string>> list_views(const fs::path& dir) {
  std::vector<std::string> names;
  const fs::path index = dir / "index.txt";
  std::error_code ec;
  if (fs::exists(index, ec)) {
    std::ifstream in(index);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) names.push_back(line);
    return names;
  }
  if (!fs::is_directory(dir / "rgb", ec))
    return Error{dir.string() + ": neither index.txt nor an rgb/ folder: not a split directory"};
  for (const auto& e : fs::directory_iterator(dir / "rgb", ec))
    if (e.path().extension() == ".png") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

Result<ViewMeta> read_meta(const fs::path& dir, const std::string& name) {
  const fs::path path = file_of(dir, "metafile", name, ".json");
  auto j = json::read_file(path);
  if (!j) return j.error();
  json::Reader r(*j, path.string());
  ViewMeta m;
  m.name = name;
  auto w = r.integer("width"), h = r.integer("height");
  if (!w) return w.error();
  if (!h) return h.error();
  if (*w <= 0 || *h <= 0 || *w > 16384 || *h > 16384)
    return Error{path.string() + ": width/height out of range"};
  m.camera.width = *w;
  m.camera.height = *h;
  auto K = r.numbers("camera_intrinsic", 9);
  auto R = r.numbers("world2camera_rotation", 9);
  auto t = r.numbers("camera2world_translation", 3);
  if (!K) return K.error();
  if (!R) return R.error();
  if (!t) return t.error();
  m.camera.K = json::to_matrix(*K);
  if (m.camera.K(0, 0) <= 0 || m.camera.K(1, 1) <= 0)
    return Error{path.string() + ": camera_intrinsic has a non-positive focal length"};
  m.camera.cam_to_world = json::to_matrix(*R);
  m.camera.position = *t;
  auto cat = r.string("category");
  if (!cat) return cat.error();
  m.category = *cat;
  for (const char* key : {"model_id", "camera_idx", "render_idx"}) {
    if (!j->contains(key)) continue;
    auto v = r.integer(key);
    if (!v) return v.error();
    (key[0] == 'm' ? m.model_id : key[0] == 'c' ? m.camera_idx : m.render_idx) = *v;
  }
  if (j->contains("object_scale")) {
    auto s = r.number("object_scale");
    if (!s) return s.error();
    if (!(*s > 0)) return Error{path.string() + ": object_scale must be positive"};
    m.object_scale = *s;
  }
  if (auto q = j->find("joint_qpos"); q != j->end()) {
    if (!q->is_object()) return Error{path.string() + ": joint_qpos must be an object"};
    for (const auto& [k, v] : q->items()) {
      if (!v.is_number()) return Error{path.string() + ": joint_qpos." + k + " must be a number"};
      m.joint_qpos.emplace_back(k, v.get<double>());
    }
  }
  return m;
}

Result<std::vector<PartAnnotation>> read_parts(const fs::path& dir, const std::string& name) {
  const fs::path path = file_of(dir, "bbox", name, ".json");
  auto j = json::read_file(path);
  if (!j) return j.error();
  json::Reader r(*j, path.string());
  auto dict = r.field("bbox_pose_dict");
  if (!dict) return dict.error();
  if (!(*dict)->is_object()) return Error{path.string() + ": bbox_pose_dict must be an object"};
  std::vector<PartAnnotation> parts;
  for (const auto& [link, v] : (*dict)->items()) {
    auto p = part_from_json(link, v, path.string() + ":bbox_pose_dict." + link);
    if (!p) return p.error();
    parts.push_back(std::move(*p));
  }
  std::sort(parts.begin(), parts.end(),
            [](const auto& a, const auto& b) { return a.instance_id < b.instance_id; });
  for (size_t i = 1; i < parts.size(); ++i)
    if (parts[i].instance_id == parts[i - 1].instance_id)
      return Error{path.string() + ": instance_id " + std::to_string(parts[i].instance_id) + " repeats"};
  return parts;
}

Result<View> read_view(const fs::path& dir, const std::string& name, ViewFields fields) {
  View v;
  auto meta = read_meta(dir, name);
  if (!meta) return meta.error();
  v.meta = std::move(*meta);
  auto parts = read_parts(dir, name);
  if (!parts) return parts.error();
  v.parts = std::move(*parts);
  const int H = v.meta.camera.height, W = v.meta.camera.width;
  if (fields.rgb) {
    const fs::path p = file_of(dir, "rgb", name, ".png");
    cv::Mat bgr = cv::imread(p.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) return Error{p.string() + ": missing or not a readable PNG"};
    if (bgr.rows != H || bgr.cols != W)
      return Error{p.string() + ": image is " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                   ", metafile says " + std::to_string(W) + "x" + std::to_string(H)};
    cv::cvtColor(bgr, v.rgb, cv::COLOR_BGR2RGB);
  }
  if (fields.depth) {
    auto d = read_npz_map(file_of(dir, "depth", name, ".npz"), "depth_map", CV_32F, H, W);
    if (!d) return d.error();
    v.depth = std::move(*d);
  }
  if (fields.segmentation) {
    const fs::path p = file_of(dir, "segmentation", name, ".npz");
    auto sem = read_npz_map(p, "semantic_segmentation", CV_32S, H, W);
    if (!sem) return sem.error();
    auto ins = read_npz_map(p, "instance_segmentation", CV_32S, H, W);
    if (!ins) return ins.error();
    v.semantic = std::move(*sem);
    v.instance = std::move(*ins);
    // Every instance pixel must belong to an annotated part, and carry that part's class.
    std::vector<int> cls_of_instance;
    for (const auto& part : v.parts) {
      if (part.instance_id < 0 || part.instance_id > 100000)
        return Error{p.string() + ": instance_id " + std::to_string(part.instance_id) + " out of range"};
      if (static_cast<int>(cls_of_instance.size()) <= part.instance_id)
        cls_of_instance.resize(part.instance_id + 1, -100);
      cls_of_instance[part.instance_id] = static_cast<int>(part.cls);
    }
    for (int y = 0; y < H; ++y) {
      const int32_t* ir = v.instance.ptr<int32_t>(y);
      const int32_t* sr = v.semantic.ptr<int32_t>(y);
      for (int x = 0; x < W; ++x) {
        const int id = ir[x];
        if (id < 0) continue;
        if (id >= static_cast<int>(cls_of_instance.size()) || cls_of_instance[id] == -100)
          return Error{p.string() + ": pixel (" + std::to_string(x) + "," + std::to_string(y) +
                       ") has instance " + std::to_string(id) + " which bbox/" + name + ".json lacks"};
        if (sr[x] != cls_of_instance[id])
          return Error{p.string() + ": pixel (" + std::to_string(x) + "," + std::to_string(y) +
                       ") semantic class disagrees with its instance's category_id"};
      }
    }
  }
  return v;
}

Status write_view(const fs::path& dir, const View& v) {
  const std::string& name = v.meta.name;
  std::error_code ec;
  for (const char* sub : {"rgb", "depth", "segmentation", "bbox", "metafile"}) {
    fs::create_directories(dir / sub, ec);
    if (ec) return Error{(dir / sub).string() + ": cannot create: " + ec.message()};
  }
  {
    cv::Mat bgr;
    cv::cvtColor(v.rgb, bgr, cv::COLOR_RGB2BGR);
    const fs::path final_path = file_of(dir, "rgb", name, ".png");
    std::vector<uchar> png;
    if (!cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 1}))
      return Error{final_path.string() + ": PNG encoding failed"};
    const std::string_view bytes(reinterpret_cast<const char*>(png.data()), png.size());
    if (auto s = write_file_atomically(final_path, bytes); !s) return s;
  }
  if (auto s = write_npz(file_of(dir, "depth", name, ".npz"), {{"depth_map", npy_from_mat(v.depth)}}); !s)
    return s;
  if (auto s = write_npz(file_of(dir, "segmentation", name, ".npz"),
                         {{"semantic_segmentation", npy_from_mat(v.semantic)},
                          {"instance_segmentation", npy_from_mat(v.instance)}});
      !s)
    return s;
  json::json dict = json::json::object();
  for (const auto& p : v.parts) dict[p.link_name] = part_json(p, v.meta.camera);
  if (auto s = json::write_file(file_of(dir, "bbox", name, ".json"), {{"bbox_pose_dict", dict}}); !s)
    return s;
  const CameraModel& c = v.meta.camera;
  json::json K = json::json::array(), R = json::json::array();
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) {
      K.push_back(c.K(r, col));
      R.push_back(c.cam_to_world(r, col));
    }
  json::json q = json::json::object();
  for (const auto& [k, val] : v.meta.joint_qpos) q[k] = val;
  json::json targets = json::json::array();
  for (int i = 0; i < kNumPartClasses; ++i) targets.push_back(part_class_name(static_cast<PartClass>(i)));
  json::json meta = {
      {"model_id", v.meta.model_id},
      {"category", v.meta.category},
      {"camera_idx", v.meta.camera_idx},
      {"render_idx", v.meta.render_idx},
      {"width", c.width},
      {"height", c.height},
      {"joint_qpos", q},
      {"object_scale", v.meta.object_scale},
      {"camera_pos", json::vector(c.position)},
      {"camera_intrinsic", K},
      {"world2camera_rotation", R},
      {"camera2world_translation", json::vector(c.position)},
      {"target_gaparts", targets},
  };
  return json::write_file(file_of(dir, "metafile", name, ".json"), meta);
}

}  // namespace dfgap
