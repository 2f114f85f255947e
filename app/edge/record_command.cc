// dfgap-edge record: the configured camera into a recording (docs/recording.md), for replay and
// for collecting frames on site; stops after --frames or at SIGINT / SIGTERM, segment closed.
#include <cstdio>

#include <spdlog/spdlog.h>

#include "app/edge/commands.h"
#include "app/edge/service.h"
#include "hal/camera/open_source.h"
#include "hal/camera/recorder.h"

namespace dfgap::edge {

int record_command(const RecordArgs& args) {
  std::optional<EdgeConfig> configured = configure(args.common);
  if (!configured) return 2;
  EdgeConfig config = *configured;
  std::atomic<bool> stop{false};
  install_stop_signals(stop);
  camera::SourceOptions so = config.camera.options;
  so.log = [](const std::string& line) { spdlog::warn("camera: {}", line); };
  auto source = camera::open_source(config.camera.source, so);
  if (!source) {
    spdlog::error("{}", source.error().message);
    return 2;
  }
  camera::RecorderConfig rc = config.record.recorder;
  rc.dir = args.out;
  auto recorder = camera::Recorder::create(rc);
  if (!recorder) {
    spdlog::error("{}", recorder.error().message);
    return 2;
  }
  spdlog::info("recording {} into {}", (*source)->description(), args.out.string());
  camera::Frame frame;
  long frames = 0;
  int code = 0;
  while (!stop && (args.frames == 0 || frames < args.frames)) {
    const camera::Grab g = (*source)->next(std::chrono::milliseconds(config.camera.frame_timeout_ms), frame);
    if (g == camera::Grab::kEnd) break;
    if (g != camera::Grab::kFrame) continue;
    if (Status s = (*recorder)->write(frame); !s) {
      spdlog::error("recorder: {}", s.error().message);
      code = 1;
      break;
    }
    ++frames;
  }
  if (Status s = (*recorder)->close(); !s) {
    spdlog::error("recorder: {}", s.error().message);
    code = 1;
  }
  const auto& st = (*recorder)->stats();
  std::printf("record: %ld frames, %llu bytes, %llu segments closed -> %s\n", frames,
              static_cast<unsigned long long>(st.bytes), static_cast<unsigned long long>(st.segments_closed),
              args.out.string().c_str());
  return code;
}

}  // namespace dfgap::edge
