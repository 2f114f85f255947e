#include "eval/pr_curve.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/report.h"

namespace dfgap {
namespace {

constexpr int kWidth = 640, kHeight = 520;
constexpr int kLeft = 70, kRight = 30, kTop = 70, kBottom = 60;

cv::Point to_pixel(double recall, double precision) {
  const double w = kWidth - kLeft - kRight, h = kHeight - kTop - kBottom;
  return {kLeft + static_cast<int>(std::lround(recall * w)),
          kTop + static_cast<int>(std::lround((1.0 - precision) * h))};
}

void draw_axes(cv::Mat& img) {
  const cv::Scalar black(0, 0, 0), grid(225, 225, 225);
  for (int i = 0; i <= 10; i += 2) {
    const double v = i / 10.0;
    char label[8];
    std::snprintf(label, sizeof label, "%.1f", v);
    cv::line(img, to_pixel(v, 0), to_pixel(v, 1), grid, 1);
    cv::line(img, to_pixel(0, v), to_pixel(1, v), grid, 1);
    cv::line(img, to_pixel(v, 0), to_pixel(v, 0) + cv::Point(0, 6), black, 1);
    cv::line(img, to_pixel(0, v), to_pixel(0, v) - cv::Point(6, 0), black, 1);
    cv::putText(img, label, to_pixel(v, 0) + cv::Point(-12, 22), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
    cv::putText(img, label, to_pixel(0, v) + cv::Point(-40, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, to_pixel(0, 1), to_pixel(1, 0), black, 1);
  cv::putText(img, "recall", to_pixel(0.5, 0) + cv::Point(-25, 45), cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1,
              cv::LINE_AA);
  cv::putText(img, "precision", cv::Point(8, kTop - 12), cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
}

// The envelope is what VOC AP integrates, so the drawn area matches the number in the title.
void draw_curve(cv::Mat& img, const PrCurve& c, const cv::Scalar& colour, int thickness) {
  if (c.recall.empty()) return;
  std::vector<double> env = c.precision;
  for (size_t i = env.size() - 1; i > 0; --i) env[i - 1] = std::max(env[i - 1], env[i]);
  std::vector<cv::Point> pts{to_pixel(0, env[0])};
  for (size_t i = 0; i < env.size(); ++i) {
    pts.push_back(to_pixel(c.recall[i], env[i]));
    if (i + 1 < env.size()) pts.push_back(to_pixel(c.recall[i], env[i + 1]));
  }
  pts.push_back(to_pixel(c.recall.back(), 0));
  cv::polylines(img, pts, false, colour, thickness, cv::LINE_AA);
}

std::string ap_text(std::optional<double> fraction) {
  return format_cell(fraction ? std::optional<double>(*fraction * 100) : std::nullopt);
}

Status write_png(const std::filesystem::path& path, const cv::Mat& img) {
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) return Error{path.string() + ": PNG encoding failed"};
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  out.close();
  if (!out) return Error{path.string() + ": write failed"};
  return Status::Ok();
}

}  // namespace

cv::Mat draw_pr_curve(const std::string& title, std::span<const PrCurve> curves) {
  cv::Mat img(kHeight, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  draw_axes(img);
  const cv::Scalar colours[] = {{180, 105, 30}, {30, 130, 240}, {60, 160, 60}, {40, 40, 200}};
  for (size_t i = 0; i < curves.size(); ++i) {
    const cv::Scalar& colour = colours[i % 4];
    // Thinner on top, so coinciding curves (common at low IoU spreads) stay visible.
    const int thickness = std::max(1, 4 - 2 * static_cast<int>(i));
    draw_curve(img, curves[i], colour, thickness);
    char label[32];
    std::snprintf(label, sizeof label, "IoU %.2f", curves[i].iou_threshold);
    const cv::Point at = to_pixel(0.70, 0.95) + cv::Point(0, static_cast<int>(i) * 22);
    cv::line(img, at + cv::Point(0, -5), at + cv::Point(24, -5), colour, 2, cv::LINE_AA);
    cv::putText(img, label, at + cv::Point(30, 0), cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  }
  cv::putText(img, title, cv::Point(kLeft, 28), cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 1, cv::LINE_AA);
  return img;
}

Status write_pr_curves(const EvaluationResult& r, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{dir.string() + ": cannot create: " + ec.message()};
  for (const GroupResult* g : {&r.seen, &r.unseen, &r.all}) {
    if (g->num_views == 0) continue;
    for (int c = 0; c < kNumPartClasses; ++c) {
      const ClassResult& cr = g->classes[c];
      if (!cr.ap50()) continue;
      const std::string name(part_class_name(static_cast<PartClass>(c)));
      const std::string title = name + " (" + g->name + ")  AP50 " + ap_text(cr.ap[0]) + "  AP75 " +
                                ap_text(cr.ap[5]) + "  AP " + ap_text(cr.ap_mean());
      if (auto s = write_png(dir / (g->name + "_" + name + ".png"), draw_pr_curve(title, cr.curves)); !s)
        return s;
    }
  }
  return Status::Ok();
}

}  // namespace dfgap
