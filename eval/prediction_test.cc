#include "eval/prediction.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace dfgap {
namespace {

// A 2x2 mask with only the last pixel set: counts 3, 1.
const char* kMask = R"("mask": {"size": [2, 2], "counts": [3, 1]})";

std::string part(const std::string& cls, const std::string& score, const std::string& extra = "") {
  return std::string(R"({"class": )") + cls + R"(, "score": )" + score + ", " + kMask + extra + "}";
}

std::string view(const std::string& name, const std::string& parts) {
  return R"({"name": ")" + name + R"(", "parts": [)" + parts + "]}";
}

// Expects an error whose message contains every needle.
void expect_error(const std::string& text, std::initializer_list<const char*> needles) {
  auto r = parse_predictions(text, "p.jsonl");
  ASSERT_FALSE(r.ok()) << text;
  for (const char* n : needles) EXPECT_NE(r.error().message.find(n), std::string::npos) << r.error().message;
}

TEST(Prediction, ParsesLinesSkippingEmptyOnes) {
  const std::string pose = R"(, "R": [[1,0,0],[0,1,0],[0,0,1]], "t": [0.1, -0.2, 1.5], "uncertainty": {"rot": 3.5})";
  const std::string text = view("a", part(R"("hinge_door")", "0.93", pose) + "," + part("4", "0.5")) +
                           "\n\n  \r\n" + view("b", "") + "\n";
  auto r = parse_predictions(text, "p.jsonl");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  const ViewPrediction& a = (*r)[0];
  EXPECT_EQ(a.name, "a");
  EXPECT_EQ(a.origin, "p.jsonl:1");
  EXPECT_EQ((*r)[1].origin, "p.jsonl:4");
  ASSERT_EQ(a.parts.size(), 2u);
  EXPECT_EQ(a.parts[0].cls, PartClass::kHingeDoor);
  EXPECT_DOUBLE_EQ(a.parts[0].score, 0.93);
  EXPECT_EQ(a.parts[0].mask.counts, (std::vector<int64_t>{3, 1}));
  ASSERT_TRUE(a.parts[0].pose.has_value());
  EXPECT_DOUBLE_EQ(a.parts[0].pose->t.y(), -0.2);
  EXPECT_DOUBLE_EQ(a.parts[0].uncertainty["rot"].get<double>(), 3.5);
  EXPECT_EQ(a.parts[1].cls, PartClass::kSliderDrawer);  // integer class 4
  EXPECT_FALSE(a.parts[1].pose.has_value());
  EXPECT_TRUE((*r)[1].parts.empty());
}

TEST(Prediction, ParsesAViewsDocument) {
  const std::string text = "{\"views\": [\n" + view("a", part("0", "1")) + ",\n" + view("b", "") + "\n]}\n";
  auto r = parse_predictions(text, "p.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[1].origin, "p.json:views[1]");
  expect_error(R"({"views": [{"name": "a", "parts": 3}]})", {"p.jsonl:views[0].parts: must be a list"});
}

TEST(Prediction, MalformedInputNamesTheLineAndTheField) {
  const std::string ok = view("a", part("0", "1"));
  expect_error(ok + "\n\n{\"name\": \"b\", parts: []}\n", {"p.jsonl:3: not valid JSON"});
  expect_error(ok + "\n" + R"({"name": "b", "parts": [{"class": 0, "score": 1, "mask": {"size": [2, 2], "counts": [3]}}]})",
               {"p.jsonl:2: parts[0].mask.counts", "sum to 3"});
  expect_error(view("a", part(R"("door")", "1")), {"p.jsonl:1: parts[0].class", "unknown class 'door'"});
  expect_error(view("a", part("9", "1")), {"p.jsonl:1: parts[0].class", "not 0-8"});
  expect_error(view("a", part("0", R"("high")")), {"p.jsonl:1: parts[0]", "'score' must be a number"});
  expect_error(view("a", part("0", "1", R"(, "R": [[1,0,0],[0,1,0],[0,0,1.01]], "t": [0,0,1])")),
               {"p.jsonl:1: parts[0].R: not a rotation"});
  expect_error(view("a", part("0", "1", R"(, "R": [[1,0,0],[0,1,0],[0,0,-1]], "t": [0,0,1])")),
               {"parts[0].R: not a rotation"});  // a reflection
  expect_error(view("a", part("0", "1", R"(, "R": [[1,0,0],[0,1,0],[0,0,1]])")), {"parts[0]: 'R' given without 't'"});
  expect_error(view("a", part("0", "1", R"(, "R": [[1,0,0],[0,1,0],[0,0,1]], "t": [0, 1])")),
               {"p.jsonl:1: parts[0].t: expected 3 numbers"});
  expect_error(ok + "\n" + view("b", "") + "\n" + ok, {"p.jsonl:3.name: view 'a' repeats (first at p.jsonl:1)"});
  expect_error(R"({"parts": []})", {"p.jsonl:1: missing field 'name'"});
  expect_error("[1, 2]", {"p.jsonl:1: a view must be a JSON object"});
}

TEST(Prediction, WriterRoundTrips) {
  ViewPrediction v;
  v.name = "StorageFurniture_1_0_0";
  cv::Mat m = cv::Mat::zeros(3, 4, CV_8U);
  m.at<uint8_t>(1, 2) = 1;
  PartPose pose;
  pose.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  pose.t = {0.1, 0.2, 1.7};
  v.parts.push_back({PartClass::kHingeKnob, 0.25, rle_encode(m), pose, {{"sigma", 0.5}}});
  v.parts.push_back({PartClass::kSliderButton, 0.125, rle_encode(m), std::nullopt, nullptr});
  const auto path = std::filesystem::temp_directory_path() / "dfgap_prediction_test.jsonl";
  ASSERT_TRUE(write_predictions(path, std::span(&v, 1)).ok());
  auto r = read_predictions(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 1u);
  const ViewPrediction& b = (*r)[0];
  EXPECT_EQ(b.name, v.name);
  ASSERT_EQ(b.parts.size(), 2u);
  EXPECT_EQ(b.parts[0].cls, PartClass::kHingeKnob);
  EXPECT_EQ(b.parts[0].score, 0.25);
  EXPECT_EQ(b.parts[0].mask.counts, v.parts[0].mask.counts);
  ASSERT_TRUE(b.parts[0].pose);
  EXPECT_EQ(b.parts[0].pose->R, pose.R);  // doubles are written with round-trip precision
  EXPECT_EQ(b.parts[0].pose->t, pose.t);
  EXPECT_EQ(b.parts[0].uncertainty, v.parts[0].uncertainty);
  EXPECT_FALSE(b.parts[1].pose);
  EXPECT_TRUE(b.parts[1].uncertainty.is_null());
  EXPECT_FALSE(read_predictions("/nonexistent/preds.jsonl").ok());
}

}  // namespace
}  // namespace dfgap
