// dfgap-viz: draws a view's ground truth (masks, part frames, boxes, labels) into a PNG.
//   dfgap-viz --split DIR --view NAME --out OUT.png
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

int main(int argc, char** argv) {
  CLI::App app{"Draw the ground truth of one rendered view (GAPartNet layout) into a PNG"};
  std::string split, name, out;
  dfgap::OverlayStyle style;
  bool no_axes = false, no_boxes = false, no_labels = false;
  app.add_option("--split", split, "split directory (index.txt or rgb/*.png, metafile/, ...)")
      ->required();
  app.add_option("--view", name, "view name, e.g. StorageFurniture_7_0_1")->required();
  app.add_option("--out", out, "output PNG")->required();
  app.add_option("--alpha", style.mask_alpha, "mask opacity")->capture_default_str()
      ->check(CLI::Range(0.0f, 1.0f));
  app.add_flag("--no-axes", no_axes, "do not draw the part frames");
  app.add_flag("--no-boxes", no_boxes, "do not draw the 3D boxes");
  app.add_flag("--no-labels", no_labels, "do not draw the labels");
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
  const std::vector<dfgap::OverlayPart> parts = dfgap::overlay_parts_from_view(*view);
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
