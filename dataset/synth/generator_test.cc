#include "dataset/synth/generator.h"

#include <map>
#include <set>

#include <gtest/gtest.h>

#include "dataset/gapart.h"
#include "dataset/synth/categories.h"

namespace dfgap::synth {
namespace {

ViewRequest request(const std::string& category, uint64_t seed) {
  ViewRequest r;
  r.category = category;
  r.model_id = 5;
  r.render_idx = 2;
  r.object_seed = seed;
  r.view_seed = seed * 31 + 7;
  return r;
}

SynthConfig small_config() {
  SynthConfig c;
  c.width = c.height = 160;
  return c;
}

TEST(Categories, EveryGeneratedCategoryBuildsWithGAParts) {
  std::set<std::string_view> buildable(buildable_categories().begin(), buildable_categories().end());
  int seen = 0, unseen = 0;
  for (const auto& c : object_categories()) {
    if (!c.generated) continue;
    EXPECT_TRUE(buildable.count(c.name)) << c.name;
    (c.seen ? seen : unseen)++;
    for (uint64_t s = 0; s < 5; ++s) {
      Rng rng(s);
      auto o = build_object(c.name, rng);
      ASSERT_TRUE(o) << o.error().message;
      int parts = 0;
      for (const auto& l : o->links) parts += l.gapart.has_value();
      EXPECT_GE(parts, 1) << c.name;
    }
  }
  EXPECT_GE(seen, 8);
  EXPECT_GE(unseen, 4);
  Rng rng(0);
  EXPECT_FALSE(build_object("Spaceship", rng));
}

TEST(Categories, SeenCategoriesCoverAllNineClasses) {
  std::set<PartClass> classes;
  for (const auto& c : object_categories()) {
    if (!c.generated || !c.seen) continue;
    for (uint64_t s = 0; s < 20; ++s) {
      Rng rng(s);
      auto o = build_object(c.name, rng);
      ASSERT_TRUE(o);
      for (const auto& l : o->links)
        if (l.gapart) classes.insert(*l.gapart);
    }
  }
  EXPECT_EQ(classes.size(), static_cast<size_t>(kNumPartClasses));
}

TEST(Generator, SameSeedSameView) {
  auto a = render_view(small_config(), request("Microwave", 11));
  auto b = render_view(small_config(), request("Microwave", 11));
  auto c = render_view(small_config(), request("Microwave", 12));
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(cv::norm(a->rgb, b->rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a->instance, b->instance, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a->depth, b->depth, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a->rgb, c->rgb, cv::NORM_L1), 0.0);
}

// The annotations, the depth map and the masks describe the same scene: every pixel of a part,
// lifted with its depth, lies inside that part's box.
TEST(Generator, PartPixelsLieInsideTheirBoxes) {
  int checked_parts = 0;
  for (const auto& cat : buildable_categories()) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      auto v = render_view(small_config(), request(std::string(cat), seed));
      ASSERT_TRUE(v) << v.error().message;
      const CameraModel& cam = v->meta.camera;
      std::map<int, const PartAnnotation*> by_id;
      for (const auto& p : v->parts) by_id[p.instance_id] = &p;
      for (size_t k = 0; k < v->parts.size(); ++k) EXPECT_EQ(v->parts[k].instance_id, static_cast<int>(k));
      std::map<int, int> outside, total;
      for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
          const int id = v->instance.at<int32_t>(y, x);
          const float z = v->depth.at<float>(y, x);
          EXPECT_EQ(z == 0.0f, id == kPixelBackground);
          if (id < 0) continue;
          ASSERT_TRUE(by_id.count(id));
          const PartAnnotation& p = *by_id[id];
          EXPECT_EQ(v->semantic.at<int32_t>(y, x), static_cast<int>(p.cls));
          const Eigen::Vector3d pc((x - cam.K(0, 2)) / cam.K(0, 0) * z, (y - cam.K(1, 2)) / cam.K(1, 1) * z, z);
          const PartPose pose = p.pose_in(cam);
          const Eigen::Vector3d local = pose.R.transpose() * (pc - pose.t);
          const Eigen::Vector3d slack = p.S / 2 + Eigen::Vector3d::Constant(1e-3 * z);
          total[id]++;
          if ((local.cwiseAbs() - slack).maxCoeff() > 0) outside[id]++;
        }
      for (const auto& [id, n] : total) {
        EXPECT_EQ(outside[id], 0) << cat << " seed " << seed << " part " << id << " ("
                                  << part_class_name(by_id[id]->cls) << "): " << outside[id] << "/" << n;
        EXPECT_EQ(by_id[id]->pixels, n);
        ++checked_parts;
      }
    }
  }
  EXPECT_GT(checked_parts, 100);
}

TEST(Generator, SplitsKeepUnseenCategoriesOutOfTraining) {
  for (const auto& spec : default_splits(40, 20, 2)) {
    const auto plan = plan_split(spec, 1);
    EXPECT_EQ(plan.size(), static_cast<size_t>(spec.objects * 2));
    for (const auto& r : plan) {
      auto c = find_category(r.category);
      ASSERT_TRUE(c);
      EXPECT_EQ(c->seen, spec.name != "test-unseen") << spec.name << " " << r.category;
      EXPECT_GE(r.model_id, spec.model_id_base);
    }
  }
}

TEST(Generator, CameraFollowsGAPartNetsSphere) {
  SynthConfig cfg = small_config();
  for (uint64_t s = 0; s < 20; ++s) {
    auto v = render_view(cfg, request("Box", s));
    ASSERT_TRUE(v);
    const CameraModel& c = v->meta.camera;
    const double r = c.position.norm();
    EXPECT_GE(r, cfg.radius_min - 1e-9);
    EXPECT_LE(r, cfg.radius_max + 1e-9);
    const double polar = std::acos(c.position.z() / r) * 180 / std::numbers::pi;
    EXPECT_GE(polar, cfg.polar_min_deg - 1e-9);
    EXPECT_LE(polar, cfg.polar_max_deg + 1e-9);
    EXPECT_NEAR(c.K(0, 0), 80 / std::tan(17.5 * std::numbers::pi / 180), 1e-9);
    // The camera looks at the object: its optical axis passes near the origin.
    const Eigen::Vector3d o = c.world_to_camera(Eigen::Vector3d::Zero());
    EXPECT_LT(std::hypot(o.x(), o.y()) / o.z(), 0.1);
  }
}

// The gripper preset: life-size objects, a 65 deg 4:3 camera in front of the object's front face,
// at arm's length and within 45 deg of its normal, looking at the object.
TEST(Generator, CameraFollowsTheGripperPreset) {
  auto preset = preset_config("gripper");
  ASSERT_TRUE(preset);
  EXPECT_EQ(preset->width, 640);
  EXPECT_EQ(preset->height, 480);
  SynthConfig cfg = *preset;
  cfg.width = 160;
  cfg.height = 120;
  int views = 0;
  for (const auto& cat : buildable_categories()) {
    for (uint64_t s = 0; s < 6; ++s) {
      const ViewRequest req = request(std::string(cat), s);
      auto v = render_view(cfg, req);
      ASSERT_TRUE(v) << v.error().message;
      EXPECT_EQ(v->meta.object_scale, 1.0);
      Rng rng(req.object_seed);
      auto obj = build_object(req.category, rng);
      ASSERT_TRUE(obj);
      obj->normalize(obj->rest_diagonal());
      const Eigen::AlignedBox3d box = obj->rest_box();
      const CameraModel& c = v->meta.camera;
      EXPECT_NEAR(c.K(0, 0), 80 / std::tan(32.5 * std::numbers::pi / 180), 1e-9);
      EXPECT_NEAR(c.K(1, 2), 59.5, 1e-9);
      const double ahead = box.min().x() - c.position.x();  // distance in front of the front face
      EXPECT_GE(ahead, 0.3 * std::cos(45 * std::numbers::pi / 180) - 1e-9) << cat;
      EXPECT_LE(ahead, 1.5 + 1e-9) << cat;
      const Eigen::Vector3d back = -c.cam_to_world.col(2);  // from the aim point to the camera
      EXPECT_GE(back.dot(Eigen::Vector3d(-1, 0, 0)), std::cos(45 * std::numbers::pi / 180) - 1e-9) << cat;
      // The optical axis meets the front face's plane inside the face.
      const Eigen::Vector3d f = c.cam_to_world.col(2);
      const Eigen::Vector3d hit = c.position + f * ((box.min().x() - c.position.x()) / f.x());
      EXPECT_GE(hit.y(), box.min().y() - 1e-9) << cat;
      EXPECT_LE(hit.y(), box.max().y() + 1e-9) << cat;
      EXPECT_GE(hit.z(), box.min().z() - 1e-9) << cat;
      EXPECT_LE(hit.z(), box.max().z() + 1e-9) << cat;
      int object_pixels = 0;
      for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x) object_pixels += v->instance.at<int32_t>(y, x) != kPixelBackground;
      EXPECT_GT(object_pixels, 20) << cat << " seed " << s;
      ++views;
    }
  }
  EXPECT_EQ(views, 6 * static_cast<int>(buildable_categories().size()));
}

TEST(Generator, MetafileRecordsTheObjectScale) {
  SynthConfig cfg = small_config();
  const ViewRequest req = request("Remote", 3);
  auto v = render_view(cfg, req);
  ASSERT_TRUE(v);
  Rng rng(req.object_seed);
  auto obj = build_object(req.category, rng);
  ASSERT_TRUE(obj);
  // GAPartNet's preset rescales to a 1.5-2.2 m diagonal: a 0.2 m remote is blown up about tenfold.
  const double life = obj->rest_diagonal();
  EXPECT_GE(v->meta.object_scale * life, cfg.diagonal_min - 1e-6);
  EXPECT_LE(v->meta.object_scale * life, cfg.diagonal_max + 1e-6);
  EXPECT_GT(v->meta.object_scale, 5.0);
}

}  // namespace
}  // namespace dfgap::synth
