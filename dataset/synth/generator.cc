#include "dataset/synth/generator.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "common/atomic_file.h"
#include "dataset/gapart.h"
#include "dataset/synth/camera.h"
#include "dataset/synth/categories.h"
#include "dataset/synth/raster.h"
#include "dataset/synth/rng.h"

namespace fs = std::filesystem;

namespace dfgap::synth {

Result<View> render_view(const SynthConfig& cfg, const ViewRequest& req) {
  Rng object_rng(req.object_seed);
  auto built = build_object(req.category, object_rng);
  if (!built) return built.error();
  ArticulatedObject& obj = *built;
  const double scale =
      obj.normalize(cfg.metric_scale ? obj.rest_diagonal() : object_rng.uniform(cfg.diagonal_min, cfg.diagonal_max));

  Rng rng(req.view_seed);
  const std::vector<double> q = sample_joint_state(obj, rng);
  const std::vector<Eigen::Isometry3d> T = link_poses(obj, q);
  View view;
  view.meta.category = req.category;
  view.meta.model_id = req.model_id;
  view.meta.render_idx = req.render_idx;
  view.meta.name = view_name(req.category, req.model_id, 0, req.render_idx);
  view.meta.object_scale = scale;
  view.meta.camera = sample_camera(cfg, obj.rest_box(), rng);
  const CameraModel& cam = view.meta.camera;
  for (size_t i = 1; i < obj.links.size(); ++i)
    if (obj.links[i].joint.type != JointType::kFixed) view.meta.joint_qpos.emplace_back("joint_" + std::to_string(i), q[i]);
  Lighting lighting = random_lighting(rng);

  // Geometry in the camera frame.
  const Eigen::Matrix3f w2c = cam.cam_to_world.transpose().cast<float>();
  const Eigen::Vector3f cam_pos = cam.position.cast<float>();
  std::vector<Eigen::Vector3f> pos, nrm, tex;
  std::vector<Eigen::Vector3i> tris;
  std::vector<int> tri_link, tri_material;
  for (size_t li = 0; li < obj.links.size(); ++li) {
    const Mesh& m = obj.links[li].mesh;
    const Eigen::Matrix3f R = T[li].rotation().cast<float>();
    const Eigen::Vector3f t = T[li].translation().cast<float>();
    const int base = static_cast<int>(pos.size());
    for (size_t v = 0; v < m.positions.size(); ++v) {
      pos.push_back(w2c * (R * m.positions[v] + t - cam_pos));
      nrm.push_back(w2c * (R * m.normals[v]));
      tex.push_back(m.positions[v]);
    }
    for (size_t k = 0; k < m.triangles.size(); ++k) {
      tris.push_back(m.triangles[k] + Eigen::Vector3i::Constant(base));
      tri_link.push_back(static_cast<int>(li));
      tri_material.push_back(m.triangle_material[k]);
    }
  }
  for (auto& l : lighting.lights) l.position = w2c * (l.position - cam_pos);

  Rasterizer raster;
  raster.draw(pos, tris, cam.K, cfg.width, cfg.height);
  const VisibilityBuffer& vb = raster.buffer();

  // Instances: GAPart links in link order, visible ones only (as GAPartNet's renderer numbers them).
  std::vector<int> pixels_of_link(obj.links.size(), 0);
  for (int32_t t : vb.triangle)
    if (t >= 0) pixels_of_link[tri_link[t]]++;
  std::vector<int> instance_of_link(obj.links.size(), kPixelObjectBody);
  int next_instance = 0;
  for (size_t li = 0; li < obj.links.size(); ++li) {
    const Link& link = obj.links[li];
    if (!link.gapart || pixels_of_link[li] < cfg.min_part_pixels) continue;
    PartAnnotation a;
    a.link_name = link.name;
    a.instance_id = next_instance;
    a.cls = *link.gapart;
    a.pixels = pixels_of_link[li];
    const PartBox box = fit_part_box(link);
    a.R_world = T[li].rotation() * link.canonical;
    a.T_world = T[li] * box.center;
    a.S = box.size;
    const auto corners = canonical_corners(box.size);
    for (int k = 0; k < 8; ++k) a.bbox_world[k] = a.R_world * corners[k] + a.T_world;
    view.parts.push_back(a);
    instance_of_link[li] = next_instance++;
  }

  const int W = cfg.width, H = cfg.height;
  cv::Mat linear(H, W, CV_32FC3);
  paint_background(linear, rng);
  view.depth = cv::Mat(H, W, CV_32F);
  view.semantic = cv::Mat(H, W, CV_32S);
  view.instance = cv::Mat(H, W, CV_32S);
  const float fx = static_cast<float>(cam.K(0, 0)), fy = static_cast<float>(cam.K(1, 1));
  const float cx = static_cast<float>(cam.K(0, 2)), cy = static_cast<float>(cam.K(1, 2));
  for (int y = 0; y < H; ++y) {
    auto* lrow = linear.ptr<cv::Vec3f>(y);
    float* drow = view.depth.ptr<float>(y);
    int32_t* srow = view.semantic.ptr<int32_t>(y);
    int32_t* irow = view.instance.ptr<int32_t>(y);
    for (int x = 0; x < W; ++x) {
      const size_t i = static_cast<size_t>(y) * W + x;
      const int t = vb.triangle[i];
      drow[x] = vb.depth[i];
      if (t < 0) {
        srow[x] = irow[x] = kPixelBackground;
        continue;
      }
      const int link = tri_link[t];
      irow[x] = instance_of_link[link];
      srow[x] = irow[x] >= 0 ? static_cast<int>(*obj.links[link].gapart) : kPixelObjectBody;
      const Eigen::Vector3f b = raster.barycentric(t, static_cast<float>(x), static_cast<float>(y));
      const Eigen::Vector3i& tri = tris[t];
      const Eigen::Vector3f n = b[0] * nrm[tri[0]] + b[1] * nrm[tri[1]] + b[2] * nrm[tri[2]];
      const Eigen::Vector3f tc = b[0] * tex[tri[0]] + b[1] * tex[tri[1]] + b[2] * tex[tri[2]];
      const float z = vb.depth[i];
      const Eigen::Vector3f p((static_cast<float>(x) - cx) / fx * z, (static_cast<float>(y) - cy) / fy * z, z);
      const Eigen::Vector3f c = shade(obj.materials[tri_material[t]], tc, n, p, lighting);
      lrow[x] = cv::Vec3f(c.x(), c.y(), c.z());
    }
  }

  view.rgb = cv::Mat(H, W, CV_8UC3);
  // Sensor noise from a fixed table of normal deviates, indexed by the view's generator: the
  // same distribution as drawing each deviate, at a fraction of the cost.
  static const std::array<float, 4096> kNormals = [] {
    std::array<float, 4096> t{};
    Rng table_rng(0x6e6f697365ULL);
    for (auto& v : t) v = static_cast<float>(table_rng.normal());
    return t;
  }();
  const float sigma = static_cast<float>(rng.uniform(0, cfg.noise_max));
  uint64_t bits = 0;
  int left = 0;
  for (int y = 0; y < H; ++y) {
    const auto* lrow = linear.ptr<cv::Vec3f>(y);
    auto* out = view.rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < W; ++x)
      for (int ch = 0; ch < 3; ++ch) {
        if (left == 0) {
          bits = rng.next();
          left = 5;
        }
        const float n = kNormals[bits & 4095];
        bits >>= 12;
        --left;
        const float v = linear_to_srgb8(lrow[x][ch]) + sigma * n;
        out[x][ch] = static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
  }
  return view;
}

std::vector<ViewRequest> plan_split(const SplitSpec& spec, uint64_t seed) {
  std::vector<std::string_view> cats;
  for (const auto& c : object_categories())
    if (c.generated && c.seen == spec.seen) cats.push_back(c.name);
  std::vector<ViewRequest> out;
  uint64_t split_seed = seed;
  for (char ch : spec.name) split_seed = hash_combine(split_seed, static_cast<uint64_t>(ch));
  for (int i = 0; i < spec.objects; ++i) {
    const uint64_t object_seed = hash_combine(split_seed, static_cast<uint64_t>(i));
    for (int v = 0; v < spec.views_per_object; ++v) {
      ViewRequest r;
      r.category = std::string(cats[(static_cast<size_t>(i) + split_seed % cats.size()) % cats.size()]);
      r.model_id = spec.model_id_base + i;
      r.render_idx = v;
      r.object_seed = object_seed;
      r.view_seed = hash_combine(object_seed, 0x5eed0000ULL + static_cast<uint64_t>(v));
      out.push_back(std::move(r));
    }
  }
  return out;
}

Status generate_split(const fs::path& dir, const SynthConfig& cfg, const std::vector<ViewRequest>& views,
                      int threads, const Progress& progress, StageTimes* times, PartCounts* counts) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{dir.string() + ": cannot create: " + ec.message()};
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex error_mutex;
  std::optional<Error> first_error;
  auto worker = [&] {
    for (size_t i = next++; i < views.size(); i = next++) {
      {
        std::lock_guard lock(error_mutex);
        if (first_error) return;
      }
      const auto t0 = std::chrono::steady_clock::now();
      auto view = render_view(cfg, views[i]);
      const auto t1 = std::chrono::steady_clock::now();
      Status s = view ? write_view(dir, *view) : Status(view.error());
      if (view && counts)
        for (const auto& p : view->parts) counts->per_class[static_cast<size_t>(p.cls)]++;
      if (times) {
        const auto t2 = std::chrono::steady_clock::now();
        times->render_us += std::chrono::duration_cast<std::chrono::microseconds>(t1 - t0).count();
        times->write_us += std::chrono::duration_cast<std::chrono::microseconds>(t2 - t1).count();
      }
      if (!s) {
        std::lock_guard lock(error_mutex);
        if (!first_error) first_error = with_context(views[i].category + " view " + std::to_string(i), s.error());
        return;
      }
      const int d = ++done;
      if (progress.report) progress.report(d, static_cast<int>(views.size()));
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (first_error) return *first_error;
  std::string index;
  for (const auto& v : views) index += view_name(v.category, v.model_id, 0, v.render_idx) + '\n';
  return write_file_atomically(dir / "index.txt", index);
}

std::vector<SplitSpec> default_splits(int train_objects, int eval_objects, int views_per_object) {
  return {
      {"train", true, train_objects, views_per_object, 0},
      {"val", true, eval_objects, views_per_object, 100000},
      {"test-seen", true, eval_objects, views_per_object, 200000},
      {"test-unseen", false, eval_objects, views_per_object, 300000},
  };
}

}  // namespace dfgap::synth
