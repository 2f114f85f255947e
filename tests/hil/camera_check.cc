// dfgap-camera-check: the camera HAL's checks inside the emulated machine (tests/hil/guest/
// camera_*.sh), against vivid (V4L2) and vimc (libcamera). Each subcommand prints what it
// measured as HIL-MEASURE lines and exits 0 only when every check held.
//   stream   N frames: size and bytes, strictly increasing sequence and timestamps, colour bars;
//            then no allocation (any thread, malloc interposed) while 15 more are grabbed
//   latest   a slow consumer: every frame it gets is fresh, skipped frames counted, queue kept
//   unplug   streams until the device is lost once and is back with good frames again
//   libcamera N frames through libcamera: size, sequence, not a blank image
#include <cstdio>
#include <cmath>
#include <climits>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/malloc_counter.h"
#include "hal/camera/libcamera_source.h"
#include "hal/camera/open_source.h"
#include "hal/camera/rgb_conversion.h"
#include "hal/camera/v4l2_source.h"

namespace {

using namespace dfgap;
using namespace dfgap::camera;
using std::chrono::milliseconds;

int failures = 0;
#define CHECK(cond, ...)                         \
  do {                                           \
    if (!(cond)) {                               \
      std::printf("CHECK FAILED: " __VA_ARGS__); \
      std::printf("\n");                         \
      ++failures;                                \
    }                                            \
  } while (0)

double ms_of(std::chrono::nanoseconds d) { return std::chrono::duration<double, std::milli>(d).count(); }

// vivid's default pattern: 75% colour bars, eight across, left to right.
const int kBars[8][3] = {{191, 191, 191}, {191, 191, 0}, {0, 191, 191}, {0, 191, 0},
                         {191, 0, 191},   {191, 0, 0},   {0, 0, 191},   {0, 0, 0}};

// The middle line, sampled at each bar's centre; returns the worst channel error.
int bars_error(const std::vector<uint8_t>& rgb, uint32_t w, uint32_t h) {
  int worst = 0;
  for (int b = 0; b < 8; ++b) {
    const uint32_t x = (2 * b + 1) * w / 16;
    const uint8_t* p = &rgb[(size_t{h / 2} * w + x) * 3];
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(p[c]) - kBars[b][c]));
  }
  return worst;
}

struct Args {
  std::string device = "/dev/video0", size = "640x480", format = "YUYV";
  uint32_t fps = 30, frames = 30, buffers = 4;
  int consumer_ms = 300, seconds = 120;
  double expect_fps = 0;  // stream: the rate the driver must accept and its frame clock show (+-10%)
};

Result<std::unique_ptr<V4l2Source>> open_v4l2(const Args& a, LogFn log) {
  V4l2Config c;
  c.device = a.device;
  if (Status s = parse_size(a.size, c.width, c.height); !s) return s.error();
  auto pf = format_from_name(a.format);
  if (!pf) return pf.error();
  c.format = *pf;
  c.fps = a.fps;
  c.buffers = a.buffers;
  c.log = std::move(log);
  return V4l2Source::open(c);
}

// Checks one frame as a vivid frame of the asked geometry; returns false on a failed check.
bool check_frame(const Frame& f, const Args& a, RgbConverter& conv, std::vector<uint8_t>& rgb, bool bars) {
  uint32_t w = 0, h = 0;
  (void)parse_size(a.size, w, h);
  const int before = failures;
  CHECK(f.format.width == w && f.format.height == h, "frame %llu is %ux%u", (unsigned long long)f.sequence,
        f.format.width, f.format.height);
  if (!is_compressed(f.format.pixel_format))
    CHECK(f.data.size() == image_bytes(f.format), "frame %llu has %zu bytes, expected %zu",
          (unsigned long long)f.sequence, f.data.size(), image_bytes(f.format));
  const Status s = conv.convert(f, rgb);
  CHECK(s.ok(), "conversion: %s", s.ok() ? "" : s.error().message.c_str());
  if (bars && s.ok()) {
    const int err = bars_error(rgb, w, h);
    CHECK(err <= 24, "frame %llu: colour bars off by %d", (unsigned long long)f.sequence, err);
  }
  return failures == before;
}

int stream(const Args& a) {
  auto src = open_v4l2(a, stderr_log());
  if (!src) return std::printf("CHECK FAILED: %s\n", src.error().message.c_str()), 1;
  std::printf("%s, %.1f fps accepted, %zu buffers\n", (*src)->description().c_str(), (*src)->fps(),
              (*src)->buffer_count());
  auto conv = RgbConverter::create();
  std::vector<uint8_t> rgb(rgb_bytes((*src)->format()));
  Frame f, first, last;
  uint32_t got = 0;
  while (got < a.frames) {
    const Grab g = (*src)->next(milliseconds(5000), f);
    if (g != Grab::kFrame) {
      CHECK(false, "no frame within 5 s (grab %d)", int(g));
      break;
    }
    if (got > 0) {
      CHECK(f.sequence > last.sequence, "sequence %llu after %llu", (unsigned long long)f.sequence,
            (unsigned long long)last.sequence);
      CHECK(f.t_driver > last.t_driver, "driver timestamp went back at %llu", (unsigned long long)f.sequence);
      CHECK(f.t_monotonic >= last.t_monotonic, "monotonic timestamp went back");
    } else {
      first = f;
    }
    check_frame(f, a, **conv, rgb, true);
    last = f;
    ++got;
  }
  // The frame path after warm-up, capture thread included: grabs only, nothing else runs here.
  uint32_t grabbed = 0;
  const long allocations = malloc_counter::allocations_in([&] {
    for (int i = 0; i < 15; ++i) grabbed += (*src)->next(milliseconds(5000), f) == Grab::kFrame;
  });
  std::printf("HIL-MEASURE v4l2 %s %s: %ld allocations while grabbing %u frames\n", a.format.c_str(), a.size.c_str(),
              allocations, grabbed);
  if (malloc_counter::kAvailable) CHECK(allocations == 0 && grabbed == 15, "%ld allocations in %u grabs", allocations, grabbed);
  const SourceStats st = (*src)->stats();
  const double span = ms_of(last.t_driver - first.t_driver);
  std::printf("HIL-MEASURE v4l2 %s %s: %u frames, %.1f fps by driver timestamps, sequence %llu..%llu, dropped %llu, skipped %llu\n",
              a.format.c_str(), a.size.c_str(), got, span > 0 ? (got - 1) * 1000.0 / span : 0.0,
              (unsigned long long)first.sequence, (unsigned long long)last.sequence, (unsigned long long)st.dropped,
              (unsigned long long)st.skipped);
  CHECK(got == a.frames, "%u of %u frames", got, a.frames);
  CHECK(st.delivered == got + grabbed, "delivered %llu", (unsigned long long)st.delivered);
  if (a.expect_fps > 0) {
    CHECK(std::abs((*src)->fps() - a.expect_fps) < 0.01 * a.expect_fps, "driver accepted %.2f fps, expected %.2f",
          (*src)->fps(), a.expect_fps);
    // The driver's frame clock: sequence numbers per second of its timestamps. Under emulation
    // on a loaded host vivid drops frames (sequence gaps), so frames delivered per second say
    // how busy the host was; the clock says which rate was set.
    const double clock = span > 0 ? static_cast<double>(last.sequence - first.sequence) * 1000.0 / span : 0.0;
    std::printf("HIL-MEASURE v4l2 %s %s frame clock %.1f fps (asked %.1f)\n", a.format.c_str(), a.size.c_str(), clock,
                a.expect_fps);
    CHECK(std::abs(clock - a.expect_fps) < 0.1 * a.expect_fps, "frame clock %.1f fps, expected %.1f", clock,
          a.expect_fps);
  }
  return failures ? 1 : 0;
}

// A consumer slower than the camera: every frame it receives must be the newest (younger than
// half its own period), and while it works all buffers but the one the loop has and the one
// waiting for it must stay queued for the driver to fill (its queue kept full).
int latest(const Args& a) {
  auto src = open_v4l2(a, stderr_log());
  if (!src) return std::printf("CHECK FAILED: %s\n", src.error().message.c_str()), 1;
  auto conv = RgbConverter::create();
  std::vector<uint8_t> rgb(rgb_bytes((*src)->format()));
  Frame f;
  double worst_age = 0, worst_driver_age = -1e9;
  uint64_t prev_seq = 0;
  uint64_t min_step = UINT64_MAX;
  int min_driver = INT32_MAX;
  for (uint32_t i = 0; i < a.frames; ++i) {
    if ((*src)->next(milliseconds(5000), f) != Grab::kFrame) {
      CHECK(false, "no frame within 5 s");
      break;
    }
    // Age since the capture thread took it from the driver (our clock; vivid stamps the nominal
    // time of its frame clock, which under emulation can run ahead of or behind the real one).
    const auto now = monotonic_now();
    const double age = ms_of(now - f.t_monotonic);
    const double driver_age = ms_of(now - f.t_driver);
    check_frame(f, a, **conv, rgb, true);
    if (i >= 2) {  // after the start-up frames
      worst_age = std::max(worst_age, age);
      worst_driver_age = std::max(worst_driver_age, driver_age);
      min_step = std::min(min_step, f.sequence - prev_seq);
      CHECK(age < a.consumer_ms / 2.0, "frame %llu is %.1f ms old when handed out (consumer period %d ms)",
            (unsigned long long)f.sequence, age, a.consumer_ms);
    }
    prev_seq = f.sequence;
    std::this_thread::sleep_for(milliseconds(a.consumer_ms));  // the slow processing
    // A buffer between dequeue and requeue is momentarily out, longer when the emulated CPU is
    // descheduled: the best of up to 20 looks 5 ms apart (a starved queue shows none queued).
    int held_by_driver = 0;
    for (int look = 0; look < 20 && held_by_driver < static_cast<int>((*src)->buffer_count()) - 2; ++look) {
      held_by_driver = std::max(held_by_driver, (*src)->driver_buffers());
      std::this_thread::sleep_for(milliseconds(5));
    }
    min_driver = std::min(min_driver, held_by_driver);
  }
  const SourceStats st = (*src)->stats();
  std::printf("HIL-MEASURE v4l2 latest-frame, consumer %d ms per frame: worst age %.1f ms (by the driver's timestamp %.1f ms), sequence step >= %llu, "
              "skipped %llu, dropped by the driver %llu, delivered %llu, queued for the driver >= %d of %zu buffers\n",
              a.consumer_ms, worst_age, worst_driver_age, (unsigned long long)min_step, (unsigned long long)st.skipped,
              (unsigned long long)st.dropped, (unsigned long long)st.delivered, min_driver, (*src)->buffer_count());
  CHECK(st.skipped > 0, "no frame skipped: the consumer saw every frame, so it saw stale ones");
  CHECK(min_step >= 2, "consecutive deliveries only %llu apart in sequence", (unsigned long long)min_step);
  // (vivid's own frame clock skips sequence numbers when the emulated CPU falls behind, so its
  // drops are printed, not checked; the queue itself is.)
  CHECK(min_driver >= static_cast<int>((*src)->buffer_count()) - 2, "only %d of %zu buffers queued for the driver",
        min_driver, (*src)->buffer_count());
  return failures ? 1 : 0;
}

int unplug(const Args& a) {
  int lost_lines = 0, back_lines = 0;
  auto src = open_v4l2(a, [&](const std::string& line) {
    std::printf("source: %s\n", line.c_str());
    std::fflush(stdout);
    if (line.find(" lost (") != std::string::npos) ++lost_lines;
    if (line.find(" back after ") != std::string::npos) ++back_lines;
  });
  if (!src) return std::printf("CHECK FAILED: %s\n", src.error().message.c_str()), 1;
  auto conv = RgbConverter::create();
  std::vector<uint8_t> rgb(rgb_bytes((*src)->format()));
  Frame f;
  uint32_t before = 0, after = 0, lost_grabs = 0;
  bool announced = false;
  const auto deadline = monotonic_now() + std::chrono::seconds(a.seconds);
  std::chrono::nanoseconds t_lost{}, t_back{};
  while (monotonic_now() < deadline && after < a.frames) {
    const Grab g = (*src)->next(milliseconds(500), f);
    if (g == Grab::kLost) {
      ++lost_grabs;
      t_lost = monotonic_now();
      continue;
    }
    if (g != Grab::kFrame) continue;
    if (lost_grabs == 0) {
      ++before;
      if (before == 10 && !announced) {
        std::printf("HIL-CAM streaming\n");  // the guest script unplugs now
        std::fflush(stdout);
        announced = true;
      }
    } else {
      if (after == 0) t_back = monotonic_now();
      ++after;
      check_frame(f, a, **conv, rgb, true);
    }
  }
  const SourceStats st = (*src)->stats();
  std::printf("HIL-MEASURE v4l2 unplug: %u frames before, %u after; lost reported %d time(s), back %d; "
              "first frame %.0f ms after the loss\n",
              before, after, lost_lines, back_lines, after ? ms_of(t_back - t_lost) : -1.0);
  CHECK(lost_grabs == 1 && st.lost == 1 && lost_lines == 1, "loss seen %u times, counted %llu, logged %d", lost_grabs,
        (unsigned long long)st.lost, lost_lines);
  CHECK(st.reopened == 1 && back_lines == 1, "reopened %llu, logged %d", (unsigned long long)st.reopened, back_lines);
  CHECK(after >= a.frames, "%u frames after the reopen, wanted %u", after, a.frames);
  return failures ? 1 : 0;
}

int libcamera_check(const Args& a) {
  LibcameraConfig c;
  if (Status s = parse_size(a.size, c.width, c.height); !s) return std::printf("CHECK FAILED: %s\n", s.error().message.c_str()), 1;
  auto pf = format_from_name(a.format);
  if (!pf) return std::printf("CHECK FAILED: %s\n", pf.error().message.c_str()), 1;
  c.format = *pf;
  c.buffers = a.buffers;
  auto ids = list_libcamera_cameras();
  if (!ids) return std::printf("CHECK FAILED: %s\n", ids.error().message.c_str()), 1;
  for (const auto& id : *ids) std::printf("libcamera camera: %s\n", id.c_str());
  auto src = LibcameraSource::open(c);
  if (!src) return std::printf("CHECK FAILED: %s\n", src.error().message.c_str()), 1;
  std::printf("%s\n", (*src)->description().c_str());
  auto conv = RgbConverter::create();
  std::vector<uint8_t> rgb(rgb_bytes((*src)->format()));
  Frame f, first, last;
  uint32_t got = 0;
  while (got < a.frames) {
    if ((*src)->next(milliseconds(10000), f) != Grab::kFrame) {
      CHECK(false, "no frame within 10 s");
      break;
    }
    if (got == 0) first = f;
    else CHECK(f.sequence > last.sequence, "sequence %llu after %llu", (unsigned long long)f.sequence, (unsigned long long)last.sequence);
    check_frame(f, a, **conv, rgb, false);
    uint8_t lo = 255, hi = 0;
    for (uint8_t v : rgb) lo = std::min(lo, v), hi = std::max(hi, v);
    CHECK(hi - lo > 64, "frame %llu is nearly blank (%d..%d)", (unsigned long long)f.sequence, lo, hi);
    last = f;
    ++got;
  }
  // The latest-frame policy through libcamera: a consumer taking 500 ms a frame gets frames
  // at least two apart in sequence, and fresh ones (the older went back to the camera).
  const uint64_t skipped_before = (*src)->stats().skipped;
  uint64_t prev = 0, min_step = UINT64_MAX;
  double worst_age = 0;
  for (int i = 0; i < 4; ++i) {
    if ((*src)->next(milliseconds(10000), f) != Grab::kFrame) {
      CHECK(false, "no frame within 10 s (slow consumer)");
      break;
    }
    const double age = ms_of(monotonic_now() - f.t_monotonic);
    if (i > 0) {
      min_step = std::min(min_step, f.sequence - prev);
      worst_age = std::max(worst_age, age);
    }
    prev = f.sequence;
    std::this_thread::sleep_for(milliseconds(500));
  }
  std::printf("HIL-MEASURE libcamera latest-frame, consumer 500 ms per frame: worst age %.1f ms, sequence step >= %llu, "
              "skipped %llu\n",
              worst_age, (unsigned long long)min_step, (unsigned long long)((*src)->stats().skipped - skipped_before));
  CHECK(min_step >= 2 && min_step != UINT64_MAX, "consecutive deliveries %llu apart", (unsigned long long)min_step);
  CHECK(worst_age < 250, "a frame %.1f ms old handed out", worst_age);
  // Reported, not checked: libcamera's own threads allocate as they complete requests.
  uint32_t grabbed = 0;
  const long allocations = malloc_counter::allocations_in([&] {
    for (int i = 0; i < 10; ++i) grabbed += (*src)->next(milliseconds(10000), f) == Grab::kFrame;
  });
  std::printf("HIL-MEASURE libcamera: %ld allocations (any thread, libcamera's included) while grabbing %u frames\n",
              allocations, grabbed);
  const SourceStats st = (*src)->stats();
  const double span = ms_of(last.t_driver - first.t_driver);
  std::printf("HIL-MEASURE libcamera %s %s (stride %u): %u frames, %.1f fps by sensor timestamps, dropped %llu, skipped %llu\n",
              a.format.c_str(), a.size.c_str(), (*src)->format().stride, got,
              span > 0 ? (got - 1) * 1000.0 / span : 0.0, (unsigned long long)st.dropped, (unsigned long long)st.skipped);
  CHECK(got == a.frames, "%u of %u frames", got, a.frames);
  return failures ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Camera HAL checks against vivid and vimc (tests/hil)."};
  app.require_subcommand(1);
  Args a;
  auto add = [&](CLI::App* c) {
    c->add_option("--device", a.device);
    c->add_option("--size", a.size);
    c->add_option("--format", a.format);
    c->add_option("--fps", a.fps);
    c->add_option("--frames", a.frames);
    c->add_option("--buffers", a.buffers);
    c->add_option("--consumer-ms", a.consumer_ms);
    c->add_option("--seconds", a.seconds);
    c->add_option("--expect-fps", a.expect_fps);
    return c;
  };
  auto* s = add(app.add_subcommand("stream", "frames, sequence, timestamps, colour bars"));
  auto* l = add(app.add_subcommand("latest", "the latest-frame policy under a slow consumer"));
  auto* u = add(app.add_subcommand("unplug", "a lost device reported once and reopened"));
  auto* c = add(app.add_subcommand("libcamera", "frames through libcamera"));
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (*s) return stream(a);
  if (*l) return latest(a);
  if (*u) return unplug(a);
  (void)c;
  return libcamera_check(a);
}
