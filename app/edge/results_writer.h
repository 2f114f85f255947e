#pragma once
// What replay (and run, when configured) leaves behind per frame: a line of predictions in the
// evaluator's JSON Lines format (docs/evaluation.md, as predict.py writes them) and an overlay PNG
// (the parts drawn by eval/overlay.h). These run on the publishing thread and allocate; the
// PLC path does not wait for them.
#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "app/edge/frame_result.h"
#include "common/result.h"

namespace dfgap::edge {

// The JSON line (no newline) for one frame: class, score, the mask run-length encoded at the
// frame's size, R and t where posed, the predicted errors as "uncertainty".
std::string prediction_line(const std::string& name, const FrameResult& r);

class ResultsWriter {
 public:
  // Written to path.tmp, renamed to path by close().
  static Result<std::unique_ptr<ResultsWriter>> open(const std::filesystem::path& path);
  ~ResultsWriter();
  Status write(const std::string& name, const FrameResult& r);
  Status close();

 private:
  ResultsWriter(std::filesystem::path path, std::FILE* f) : path_(std::move(path)), file_(f) {}
  std::filesystem::path path_;
  std::FILE* file_;
};

// One PNG per frame, dir/NAME.png: masks, and with intrinsics (fx fy cx cy) the part frames.
Status write_overlay(const std::filesystem::path& dir, const std::string& name, const FrameResult& r,
                     const std::optional<std::array<double, 4>>& intrinsics);

}  // namespace dfgap::edge
