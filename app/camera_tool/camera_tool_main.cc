// dfgap-camera: the camera HAL from a shell. list: V4L2 capture devices and libcamera cameras.
// capture: N frames from a source (v4l2:DEV, libcamera:[ID], replay:PATH) into a recording
// (docs/recording.md); --png stores each frame as a lossless PNG of its RGB image (small
// fixtures). inspect: replays a recording and prints every frame and every problem.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hal/camera/libcamera_source.h"
#include "hal/camera/open_source.h"
#include "hal/camera/recorder.h"
#include "hal/camera/replay_source.h"
#include "hal/camera/rgb_conversion.h"
#include "hal/camera/v4l2_source.h"

namespace {

using namespace dfgap;
using namespace dfgap::camera;

int fail(const std::string& message) {
  std::cerr << "dfgap-camera: " << message << "\n";
  return 1;
}

int list(bool with_libcamera) {
  for (const auto& d : list_v4l2_devices()) {
    std::string formats;
    for (const auto& f : d.formats) formats += (formats.empty() ? "" : " ") + f;
    std::printf("v4l2:%s\t%s\t%s\t%s\t%s\n", d.path.c_str(), d.driver.c_str(), d.card.c_str(), d.bus_info.c_str(),
                formats.c_str());
  }
  if (with_libcamera) {
    auto ids = list_libcamera_cameras();
    if (!ids) return fail(ids.error().message);
    for (const auto& id : *ids) std::printf("libcamera:%s\n", id.c_str());
  }
  return 0;
}

struct CaptureArgs {
  std::string source, out, size = "640x480", format = "YUYV";
  uint32_t frames = 30, fps = 30, buffers = 4;
  int timeout_ms = 2000;
  bool png = false, paced = false;
  RecorderConfig recorder;
};

int capture(CaptureArgs& a) {
  SourceOptions o;
  if (Status s = parse_size(a.size, o.width, o.height); !s) return fail(s.error().message);
  auto pf = format_from_name(a.format);
  if (!pf) return fail(pf.error().message);
  o.format = *pf;
  o.fps = a.fps;
  o.buffers = a.buffers;
  o.paced = a.paced;
  auto source = open_source(a.source, o);
  if (!source) return fail(source.error().message);
  FrameSource& src = **source;
  a.recorder.dir = a.out;
  auto recorder = Recorder::create(a.recorder);
  if (!recorder) return fail(recorder.error().message);
  std::fprintf(stderr, "dfgap-camera: %s -> %s\n", src.description().c_str(), a.out.c_str());
  auto converter = RgbConverter::create();
  if (!converter) return fail(converter.error().message);
  std::vector<uint8_t> rgb(rgb_bytes(src.format()));
  std::vector<uint8_t> png;
  uint32_t written = 0;
  while (written < a.frames) {
    Frame frame;
    const Grab g = src.next(std::chrono::milliseconds(a.timeout_ms), frame);
    if (g == Grab::kEnd) break;
    if (g == Grab::kTimeout) return fail("no frame within " + std::to_string(a.timeout_ms) + " ms");
    if (g != Grab::kFrame) continue;
    if (a.png) {
      if (Status s = (*converter)->convert(frame, rgb); !s) return fail(s.error().message);
      cv::Mat view(static_cast<int>(frame.format.height), static_cast<int>(frame.format.width), CV_8UC3, rgb.data());
      cv::Mat bgr;
      cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
      if (!cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 9})) return fail("PNG encoding failed");
      frame.data = png;
      frame.format = packed_format(frame.format.width, frame.format.height, PixelFormat::kPNG);
    }
    if (Status s = (*recorder)->write(frame); !s) return fail(s.error().message);
    ++written;
  }
  if (Status s = (*recorder)->close(); !s) return fail(s.error().message);
  const SourceStats st = src.stats();
  std::printf("captured %u frames into %s: %llu segments, %llu bytes; dropped %llu, skipped %llu, rejected %llu\n",
              written, a.out.c_str(), static_cast<unsigned long long>((*recorder)->stats().segments_closed),
              static_cast<unsigned long long>((*recorder)->stats().bytes), static_cast<unsigned long long>(st.dropped),
              static_cast<unsigned long long>(st.skipped), static_cast<unsigned long long>(st.rejected));
  return 0;
}

int inspect(const std::string& path, bool paced, bool quiet) {
  ReplayConfig c;
  c.path = path;
  c.paced = paced;
  c.log = [](const std::string& line) { std::printf("problem: %s\n", line.c_str()); };
  auto src = ReplaySource::open(c);
  if (!src) return fail(src.error().message);
  const FrameFormat f = (*src)->format();
  std::printf("%s: %ux%u %s, %zu frames indexed\n", path.c_str(), f.width, f.height,
              std::string(name_of(f.pixel_format)).c_str(), (*src)->frame_count());
  Frame frame;
  while ((*src)->next(std::chrono::seconds(10), frame) == Grab::kFrame)
    if (!quiet)
      std::printf("frame %llu t_monotonic %.6f t_driver %.6f bytes %zu\n", static_cast<unsigned long long>(frame.sequence),
                  std::chrono::duration<double>(frame.t_monotonic).count(), std::chrono::duration<double>(frame.t_driver).count(), frame.data.size());
  const SourceStats st = (*src)->stats();
  std::printf("frames %llu, problems %llu\n", static_cast<unsigned long long>(st.delivered),
              static_cast<unsigned long long>(st.rejected));
  return st.rejected ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The DFGAP camera HAL: list cameras, capture into a recording, inspect a recording."};
  app.require_subcommand(1);
  bool with_libcamera = false;
  auto* list_cmd = app.add_subcommand("list", "V4L2 capture devices (and libcamera cameras with --libcamera)");
  list_cmd->add_flag("--libcamera", with_libcamera, "Also start libcamera's camera manager and list its cameras");

  CaptureArgs a;
  auto* cap = app.add_subcommand("capture", "Frames from a source into a recording (docs/recording.md)");
  cap->add_option("--source", a.source, "v4l2:DEVICE, libcamera:[ID] or replay:PATH")->required();
  cap->add_option("--out", a.out, "The recording directory (continued if it exists)")->required();
  cap->add_option("--frames", a.frames, "How many frames")->capture_default_str();
  cap->add_option("--size", a.size, "WIDTHxHEIGHT (cameras)")->capture_default_str();
  cap->add_option("--format", a.format, "YUYV, UYVY, NV12, RGB24, BGR24, MJPEG (cameras)")->capture_default_str();
  cap->add_option("--fps", a.fps, "Frame rate (V4L2; 0 keeps the driver's)")->capture_default_str();
  cap->add_option("--buffers", a.buffers, "Driver buffers")->capture_default_str();
  cap->add_option("--timeout-ms", a.timeout_ms, "Give up when no frame comes for this long")->capture_default_str();
  cap->add_flag("--png", a.png, "Store each frame as a lossless PNG of its RGB image");
  cap->add_flag("--paced", a.paced, "Replay at the recorded rate (replay sources)");
  cap->add_option("--segment-bytes", a.recorder.segment_bytes, "Close a segment at this size")->capture_default_str();
  cap->add_option("--max-bytes", a.recorder.max_bytes, "Bound of the recording (oldest segments go)")->capture_default_str();
  cap->add_option("--min-free-bytes", a.recorder.min_free_bytes, "Left free on the disk")->capture_default_str();

  std::string path;
  bool paced = false, quiet = false;
  auto* ins = app.add_subcommand("inspect", "Replay a recording, print each frame and each problem (exit 2 on problems)");
  ins->add_option("path", path, "Recording directory, segment file or image directory")->required();
  ins->add_flag("--paced", paced, "At the recorded rate");
  ins->add_flag("--quiet", quiet, "Only the summary and the problems");
  CLI11_PARSE(app, argc, argv);

  if (*list_cmd) return list(with_libcamera);
  if (*cap) return capture(a);
  return inspect(path, paced, quiet);
}
