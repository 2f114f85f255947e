// The file front end and the dfgap-eval binary on a tiny dataset written with write_view: the
// ground truth written as predictions must score perfectly, and bad input must exit 2.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/json_fields.h"
#include "common/shell_quote.h"
#include "eval/evaluator.h"

namespace dfgap {
namespace {

namespace fs = std::filesystem;

View tiny_view(const std::string& category, int model_id) {
  View v;
  v.meta.category = category;
  v.meta.model_id = model_id;
  v.meta.name = view_name(category, model_id, 0, 0);
  CameraModel& c = v.meta.camera;
  c.width = c.height = 20;
  c.K << 100, 0, 10, 0, 100, 10, 0, 0, 1;
  c.cam_to_world = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.position = {0.3, 0.0, -2.0};
  v.rgb = cv::Mat(20, 20, CV_8UC3, cv::Scalar(216, 206, 189));
  v.depth = cv::Mat(20, 20, CV_32F, cv::Scalar(2.0f));
  v.semantic = cv::Mat(20, 20, CV_32S, cv::Scalar(kPixelObjectBody));
  v.instance = v.semantic.clone();
  const PartClass classes[] = {PartClass::kHingeDoor, PartClass::kLineFixedHandle, PartClass::kHingeKnob};
  const cv::Rect rects[] = {{0, 0, 12, 12}, {14, 2, 4, 10}, {2, 15, 3, 3}};
  for (int i = 0; i < 3; ++i) {
    PartAnnotation p;
    p.link_name = "link_" + std::to_string(i);
    p.instance_id = i;
    p.cls = classes[i];
    p.R_world = Eigen::AngleAxisd(0.4 * (i + 1), Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
    p.T_world = {0.1 * i, -0.05, 0.02 * i};
    p.S = {0.2, 0.1, 0.05};
    const auto corners = canonical_corners(p.S);
    for (int k = 0; k < 8; ++k) p.bbox_world[k] = p.R_world * corners[k] + p.T_world;
    p.pixels = rects[i].area();
    v.semantic(rects[i]) = static_cast<int>(classes[i]);
    v.instance(rects[i]) = i;
    v.parts.push_back(p);
  }
  return v;
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dfgap_cli_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    seen_ = dir_ / "test-seen";
    unseen_ = dir_ / "test-unseen";
    ASSERT_TRUE(write_view(seen_, tiny_view("StorageFurniture", 1)).ok());
    ASSERT_TRUE(write_view(seen_, tiny_view("Microwave", 2)).ok());
    ASSERT_TRUE(write_view(unseen_, tiny_view("Safe", 3)).ok());
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs dfgap-eval; returns its exit code, its stderr in *err.
  int run(const std::string& args, std::string* err = nullptr) {
    const fs::path err_file = dir_ / "stderr.txt";
    const std::string cmd = shell_quoted(DFGAP_EVAL_BIN) + " " + args + " >" + shell_quoted((dir_ / "stdout.txt").string()) +
                            " 2>" + shell_quoted(err_file.string());
    const int status = std::system(cmd.c_str());
    if (err) {
      std::ifstream in(err_file);
      std::stringstream ss;
      ss << in.rdbuf();
      *err = ss.str();
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string gt_args() const { return "--gt " + seen_.string() + " --gt " + unseen_.string(); }

  fs::path dir_, seen_, unseen_;
};

TEST_F(EvalCli, FrontEndReadsWhatWriteViewWrote) {
  auto gt = read_ground_truth(seen_, "Microwave_2_0_0");
  ASSERT_TRUE(gt.ok()) << gt.error().message;
  EXPECT_EQ(gt->category, "Microwave");
  ASSERT_EQ(gt->parts.size(), 3u);
  const View v = tiny_view("Microwave", 2);
  const PartPose expected = v.parts[1].pose_in(v.meta.camera);
  EXPECT_LT((gt->parts[1].pose.R - expected.R).norm(), 1e-9);
  EXPECT_LT((gt->parts[1].pose.t - expected.t).norm(), 1e-9);
  const std::vector<fs::path> dirs{seen_, unseen_};
  auto preds = ground_truth_predictions(dirs);
  ASSERT_TRUE(preds.ok()) << preds.error().message;
  auto r = evaluate_splits(dirs, *preds);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->seen.num_views, 2);
  EXPECT_EQ(r->unseen.num_views, 1);
  EXPECT_DOUBLE_EQ(*r->all.ap, 1.0);
}

TEST_F(EvalCli, UnknownCategoryIsNamed) {
  ASSERT_TRUE(write_view(unseen_, tiny_view("Spaceship", 4)).ok());
  const std::vector<fs::path> dirs{seen_, unseen_};
  auto r = evaluate_splits(dirs, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("metafile/Spaceship_4_0_0.json: category 'Spaceship'"), std::string::npos)
      << r.error().message;
}

TEST_F(EvalCli, GroundTruthAgainstItselfScoresPerfectly) {
  const fs::path preds = dir_ / "gt.jsonl", out = dir_ / "r.json", md = dir_ / "r.md", curves = dir_ / "curves";
  ASSERT_EQ(run(gt_args() + " --write-ground-truth " + preds.string()), 0);
  ASSERT_EQ(run(gt_args() + " --predictions " + preds.string() + " --json " + out.string() + " --markdown " +
                md.string() + " --pr-curves " + curves.string()),
            0);
  auto j = json::read_file(out);
  ASSERT_TRUE(j.ok()) << j.error().message;
  for (const char* g : {"seen", "unseen", "all"}) {
    const auto& group = (*j)["groups"][g];
    EXPECT_DOUBLE_EQ(group["ap50"].get<double>(), 100.0) << g;
    EXPECT_DOUBLE_EQ(group["ap"].get<double>(), 100.0) << g;
    EXPECT_NEAR(group["rotation_deg"].get<double>(), 0.0, 1e-5) << g;
    EXPECT_NEAR(group["translation_paper_cm"].get<double>(), 0.0, 1e-9) << g;
    EXPECT_NEAR(group["translation_3d_cm"].get<double>(), 0.0, 1e-9) << g;
  }
  EXPECT_TRUE(fs::exists(md));
  EXPECT_TRUE(fs::exists(curves / "unseen_hinge_knob.png"));
}

TEST_F(EvalCli, BadInputExitsTwoWithTheMessage) {
  const fs::path bad = dir_ / "bad.jsonl";
  std::ofstream(bad) << R"({"name": "Safe_3_0_0", "parts": []})" << "\n{oops\n";
  std::string err;
  EXPECT_EQ(run(gt_args() + " --predictions " + bad.string(), &err), 2);
  EXPECT_NE(err.find("bad.jsonl:2: not valid JSON"), std::string::npos) << err;

  std::ofstream(bad, std::ios::trunc) << R"({"name": "Safe_9_0_0", "parts": []})" << "\n";
  EXPECT_EQ(run(gt_args() + " --predictions " + bad.string(), &err), 2);
  EXPECT_NE(err.find("bad.jsonl:1.name: view 'Safe_9_0_0' is not in the ground truth"), std::string::npos) << err;

  EXPECT_EQ(run(gt_args(), &err), 2);  // neither --predictions nor --write-ground-truth
  EXPECT_EQ(run("--predictions " + bad.string(), &err), 2);  // no --gt
  EXPECT_EQ(run("--gt " + (dir_ / "missing").string() + " --predictions " + bad.string(), &err), 2);
  EXPECT_NE(err.find("not a split directory"), std::string::npos) << err;
}

}  // namespace
}  // namespace dfgap
