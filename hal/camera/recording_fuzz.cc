// libFuzzer target for the recording reader (deploy/fuzz.sh builds and runs it). Each input is
// one segment file: it is written into an otherwise empty directory under the name its header's
// index asks for, opened there the way a replay is (ReplaySource::open on the directory), and
// read frame by frame to the end, every frame converted to RGB with the converter the frame loop
// uses. Each input is read twice: as it is, and with the segment header's, every record header's
// and every payload's CRC recomputed (walking the records by their payload_bytes), so that
// mutated fields get past the checksums and reach the field checks, the indexer and the
// conversion. A frame must have the source's format, the bytes its format says, and lie inside
// the reader's buffer (its first and last byte are read; ASan checks it).
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/crc32.h"
#include "common/little_endian.h"
#include "hal/camera/recording_format.h"
#include "hal/camera/replay_source.h"
#include "hal/camera/rgb_conversion.h"

namespace {

namespace cam = dfgap::camera;

volatile unsigned char sink;

// DFGAP_FUZZ_TRACE=1: the reader's reports and one line per frame, to check what a seed reaches.
const bool kTrace = getenv("DFGAP_FUZZ_TRACE") != nullptr;

// The largest RGB image converted: a compressed frame's header may name 16384x16384 from a
// payload of a few bytes, and its RGB buffer (805 MB) would exceed libFuzzer's memory limit.
constexpr size_t kMaxRgbBytes = size_t{64} << 20;

struct Fixture {
  std::filesystem::path dir;
  std::unique_ptr<cam::RgbConverter> converter;
};

Fixture& fixture() {
  static Fixture* f = [] {
    cv::setNumThreads(0);  // no TBB worker threads: one core, and reproducible runs
    auto* fx = new Fixture;
    const char* tmp = getenv("TMPDIR");
    std::string templ = std::string(access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (tmp ? tmp : "/tmp")) +
                        "/dfgap-recording-fuzz-XXXXXX";
    if (!mkdtemp(templ.data())) __builtin_trap();
    fx->dir = templ;
    auto c = cam::RgbConverter::create();
    if (!c) __builtin_trap();
    fx->converter = std::move(*c);
    return fx;
  }();
  return *f;
}

// The segment's file name: the index its header names, where a name can carry it (segment_number
// takes 9 digits at most); else 0, which the reader refuses as a mismatch.
std::filesystem::path file_for(const std::filesystem::path& dir, std::span<const uint8_t> bytes) {
  uint32_t index = bytes.size() >= 16 ? dfgap::load_le32(bytes.data() + 12) : 0;
  if (index > 999'999'999) index = 0;
  return cam::segment_path(dir, index, false);
}

void read_all(std::span<const uint8_t> bytes) {
  Fixture& fx = fixture();
  const std::filesystem::path file = file_for(fx.dir, bytes);
  if (FILE* f = std::fopen(file.c_str(), "wb")) {
    if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) __builtin_trap();
    std::fclose(f);
  } else {
    __builtin_trap();
  }
  cam::ReplayConfig config;
  config.path = fx.dir;
  config.log = [](const std::string& line) {
    sink = static_cast<unsigned char>(line.size());
    if (kTrace) std::fprintf(stderr, "  reader: %s\n", line.c_str());
  };
  auto opened = cam::ReplaySource::open(config);
  if (kTrace && !opened) std::fprintf(stderr, "  open: %s\n", opened.error().message.c_str());
  if (opened) {
    cam::ReplaySource& src = **opened;
    const cam::FrameFormat format = src.format();
    std::vector<uint8_t> rgb;
    if (cam::rgb_bytes(format) <= kMaxRgbBytes) rgb.resize(cam::rgb_bytes(format));
    size_t frames = 0;
    cam::Frame frame;
    for (;;) {
      const cam::Grab g = src.next(std::chrono::seconds(10), frame);
      if (g == cam::Grab::kEnd) break;
      if (g != cam::Grab::kFrame) __builtin_trap();  // unpaced, no loop: a frame or the end
      if (++frames > src.frame_count()) __builtin_trap();
      const cam::FrameFormat& f = frame.format;
      if (f.width != format.width || f.height != format.height || f.pixel_format != format.pixel_format ||
          f.stride != format.stride)
        __builtin_trap();
      if (frame.data.empty()) __builtin_trap();
      if (!cam::is_compressed(f.pixel_format) && frame.data.size() != cam::image_bytes(f)) __builtin_trap();
      sink = static_cast<unsigned char>(frame.data.front() ^ frame.data.back());
      if (rgb.empty()) continue;
      const dfgap::Status converted = fx.converter->convert(frame, rgb);
      if (converted) sink = static_cast<unsigned char>(rgb.front() ^ rgb.back());
      if (kTrace)
        std::fprintf(stderr, "  frame %llu: %ux%u %s, %zu bytes, RGB: %s\n", static_cast<unsigned long long>(frame.sequence),
                     f.width, f.height, std::string(cam::name_of(f.pixel_format)).c_str(), frame.data.size(),
                     converted ? "converted" : converted.error().message.c_str());
    }
    if (src.stats().delivered != frames) __builtin_trap();
  }
  std::filesystem::remove(file);
}

// A copy with every checksum the reader checks made to hold, for the records the walk finds.
std::vector<uint8_t> with_crcs_fixed(std::span<const uint8_t> bytes) {
  std::vector<uint8_t> b(bytes.begin(), bytes.end());
  if (b.size() < cam::kSegmentHeaderBytes) return b;
  dfgap::store_le32(&b[28], dfgap::crc32_of(std::span<const uint8_t>(b).first(28)));
  size_t at = cam::kSegmentHeaderBytes;
  while (at + cam::kRecordHeaderBytes <= b.size()) {
    uint8_t* h = &b[at];
    const size_t payload_at = at + cam::kRecordHeaderBytes;
    const size_t payload = std::min<size_t>(dfgap::load_le32(h + 48), b.size() - payload_at);
    dfgap::store_le32(h + 52, dfgap::crc32_of(std::span<const uint8_t>(b).subspan(payload_at, payload)));
    dfgap::store_le32(h + 60, dfgap::crc32_of(std::span<const uint8_t>(h, 60)));
    at = payload_at + payload;
  }
  return b;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  read_all(bytes);
  if (size >= cam::kSegmentHeaderBytes) read_all(with_crcs_fixed(bytes));
  return 0;
}
