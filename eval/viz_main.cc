// dfgap-viz: draws a view's ground truth (masks, part frames, boxes, labels) into a PNG, or with
// --predictions a method's parts for that view (masks, part frames, "<class> <score>" labels).
//   dfgap-viz --split DIR --view NAME --out OUT.png [--predictions P.jsonl] [--min-score S]
// Exit status: 0 on success, 2 on any error (bad arguments, missing view, malformed files).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "dataset/view.h"
#include "eval/overlay.h"
#include "eval/prediction.h"
#include "eval/rle.h"

namespace {

// The predicted parts of one view as overlay parts; a part whose mask does not decode to the
// view's size is an error (the file is then not for this split).
dfgap::Result<std::vector<dfgap::OverlayPart>> predicted_parts(const std::string& path,
                                                             const dfgap::View& view,
                                                             double min_score) {
  auto preds = dfgap::read_predictions(path);
  if (!preds) return preds.error();
  for (const auto& v : *preds) {
    if (v.name != view.meta.name) continue;
    std::vector<dfgap::OverlayPart> out;
    for (size_t i = 0; i < v.parts.size(); ++i) {
      const auto& p = v.parts[i];
      if (p.score < min_score) continue;
      auto mask = dfgap::rle_decode(p.mask, v.origin + ": parts[" + std::to_string(i) + "].mask");
      if (!mask) return mask.error();
      if (mask->rows != view.rgb.rows || mask->cols != view.rgb.cols)
        return dfgap::Error{v.origin + ": parts[" + std::to_string(i) + "].mask: not the view's size"};
      dfgap::OverlayPart o;
      o.cls = p.cls;
      o.score = static_cast<float>(p.score);
      o.mask = *mask;
      o.pose = p.pose;
      out.push_back(std::move(o));
    }
    return out;
  }
  return dfgap::Error{path + ": no prediction for view '" + view.meta.name + "'"};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Draw the ground truth of one rendered view (GAPartNet layout) into a PNG"};
  std::string split, name, out;
  dfgap::OverlayStyle style;
  bool no_axes = false, no_boxes = false, no_labels = false;
  std::string predictions;
  double min_score = 0.5;
  app.add_option("--split", split, "split directory (index.txt or rgb/*.png, metafile/, ...)")
      ->required();
  app.add_option("--view", name, "view name, e.g. StorageFurniture_7_0_1")->required();
  app.add_option("--out", out, "output PNG")->required();
  app.add_option("--alpha", style.mask_alpha, "mask opacity")->capture_default_str()
      ->check(CLI::Range(0.0f, 1.0f));
  app.add_flag("--no-axes", no_axes, "do not draw the part frames");
  app.add_flag("--no-boxes", no_boxes, "do not draw the 3D boxes");
  app.add_flag("--no-labels", no_labels, "do not draw the labels");
  app.add_option("--predictions", predictions, "draw this file's parts for the view instead of the ground truth");
  app.add_option("--min-score", min_score, "with --predictions: parts scoring lower are not drawn")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  style.axes = !no_axes;
  style.boxes = !no_boxes;
  style.labels = !no_labels;

  dfgap::ViewFields fields;
  fields.depth = false;
  auto view = dfgap::read_view(split, name, fields);
  if (!view) {
    std::fprintf(stderr, "dfgap-viz: %s\n", view.error().message.c_str());
    return 2;
  }
  std::vector<dfgap::OverlayPart> parts;
  if (predictions.empty()) {
    parts = dfgap::overlay_parts_from_view(*view);
  } else {
    auto predicted = predicted_parts(predictions, *view, min_score);
    if (!predicted) {
      std::fprintf(stderr, "dfgap-viz: %s\n", predicted.error().message.c_str());
      return 2;
    }
    parts = std::move(*predicted);
  }
  cv::Mat canvas = view->rgb.clone();
  dfgap::draw_overlay(canvas, view->meta.camera, parts, style);
  cv::Mat bgr;
  cv::cvtColor(canvas, bgr, cv::COLOR_RGB2BGR);
  bool written = false;
  try {
    written = cv::imwrite(out, bgr);
  } catch (const cv::Exception& e) {  // e.g. an extension OpenCV cannot encode
    std::fprintf(stderr, "dfgap-viz: %s: %s\n", out.c_str(), e.err.c_str());
    return 2;
  }
  if (!written) {
    std::fprintf(stderr, "dfgap-viz: %s: cannot write the image\n", out.c_str());
    return 2;
  }
  std::printf("%s: %zu parts drawn -> %s\n", name.c_str(), parts.size(), out.c_str());
  return 0;
}
