#include "hal/camera/recorder.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <random>

#include "hal/camera/replay_source.h"
#include "hal/camera/test_util.h"

namespace dfgap::camera {
namespace {

struct Replayed {
  std::vector<uint64_t> sequences;
  std::vector<std::string> problems;
  bool all_match = true;
};

Replayed replay_all(const std::filesystem::path& dir) {
  Replayed out;
  ReplayConfig c;
  c.path = dir;
  c.log = [&](const std::string& line) { out.problems.push_back(line); };
  auto src = ReplaySource::open(c);
  if (!src) {
    out.problems.push_back(src.error().message);
    return out;
  }
  Frame f;
  while ((*src)->next(std::chrono::seconds(1), f) == Grab::kFrame) {
    out.sequences.push_back(f.sequence);
    out.all_match = out.all_match && testing::matches_pattern(f);
  }
  return out;
}

TEST(Recorder, SegmentsCloseAndEveryFrameComesBack) {
  testing::ScratchDir dir;
  RecorderConfig c;
  c.dir = dir.path() / "rec";
  c.segment_bytes = 3 * (64 * 48 * 2 + kRecordHeaderBytes) + kSegmentHeaderBytes;  // 3 frames a segment
  c.min_free_bytes = 0;
  auto rec = Recorder::create(c);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  std::vector<uint8_t> payload;
  for (uint64_t s = 0; s < 10; ++s) ASSERT_TRUE((*rec)->write(testing::pattern_frame(s, 64, 48, payload)).ok());
  ASSERT_TRUE((*rec)->close().ok());
  EXPECT_EQ((*rec)->stats().segments_closed, 4u);
  auto segments = list_segments(c.dir);
  ASSERT_EQ(segments->size(), 4u);
  for (const auto& s : *segments) EXPECT_EQ(s.extension(), ".dfseg") << s;
  const Replayed r = replay_all(c.dir);
  EXPECT_TRUE(r.problems.empty()) << r.problems.front();
  EXPECT_EQ(r.sequences, (std::vector<uint64_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_TRUE(r.all_match);
}

TEST(Recorder, BoundedByMaxBytesDeletingTheOldest) {
  testing::ScratchDir dir;
  RecorderConfig c;
  c.dir = dir.path();
  const uint64_t record = 64 * 48 * 2 + kRecordHeaderBytes;
  c.segment_bytes = 2 * record + kSegmentHeaderBytes;
  c.max_bytes = 3 * c.segment_bytes;
  c.min_free_bytes = 0;
  auto rec = Recorder::create(c);
  ASSERT_TRUE(rec.ok());
  std::vector<uint8_t> payload;
  for (uint64_t s = 0; s < 20; ++s) {
    ASSERT_TRUE((*rec)->write(testing::pattern_frame(s, 64, 48, payload)).ok()) << s;
    uint64_t on_disk = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) on_disk += e.file_size();
    EXPECT_LE(on_disk, c.max_bytes) << "after frame " << s;
  }
  ASSERT_TRUE((*rec)->close().ok());
  EXPECT_GT((*rec)->stats().segments_deleted, 0u);
  const Replayed r = replay_all(c.dir);
  ASSERT_FALSE(r.sequences.empty());
  EXPECT_EQ(r.sequences.back(), 19u);  // the newest frames are kept
  EXPECT_TRUE(r.all_match);
}

TEST(Recorder, RefusesWhenOneFrameExceedsTheBound) {
  testing::ScratchDir dir;
  RecorderConfig c;
  c.dir = dir.path();
  c.max_bytes = 1000;
  c.min_free_bytes = 0;
  auto rec = Recorder::create(c);
  ASSERT_TRUE(rec.ok());
  std::vector<uint8_t> payload;
  const Status s = (*rec)->write(testing::pattern_frame(0, 64, 48, payload));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("recording full"), std::string::npos) << s.error().message;
}

// A recorder process killed with SIGKILL mid-stream, `rounds` times into one recording (each
// round continues it): every frame the child had finished writing is there and bit-exact, at
// most one (the one it was writing) is torn, and the reader names it and goes on.
TEST(Recorder, SurvivesKillNine) {
  testing::ScratchDir dir;
  const auto rec_dir = dir.path() / "killed";
  std::mt19937 rng(42);
  uint64_t next_sequence = 0;
  uint64_t acked_total = 0;
  size_t torn_total = 0, torn_before = 0;
  const int rounds = 8;
  for (int round = 0; round < rounds; ++round) {
    int pipefd[2];
    ASSERT_EQ(::pipe(pipefd), 0);
    const uint64_t first = next_sequence;
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(pipefd[0]);
      RecorderConfig c;
      c.dir = rec_dir;
      c.segment_bytes = 8u << 20;  // rotations happen while it runs
      c.min_free_bytes = 0;
      auto rec = Recorder::create(c);
      if (!rec) _exit(3);
      std::vector<uint8_t> payload;
      for (uint64_t s = first;; ++s) {
        if (!(*rec)->write(testing::pattern_frame(s, 1280, 960, payload))) _exit(4);
        if (::write(pipefd[1], &s, sizeof s) != sizeof s) _exit(5);  // acknowledged: fully written
      }
    }
    ::close(pipefd[1]);
    // 2.4 MB frames take a millisecond or more to write: a kill at a random moment after the
    // k-th acknowledgement usually lands inside a write.
    const uint64_t kill_after = 2 + rng() % 12;
    uint64_t acked = 0, last = 0;
    while (acked < kill_after && ::read(pipefd[0], &last, sizeof last) == sizeof last) ++acked;
    ::usleep(static_cast<useconds_t>(rng() % 3000));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
    while (::read(pipefd[0], &last, sizeof last) == sizeof last) ++acked;  // acks sent before it died
    ::close(pipefd[0]);
    ASSERT_GT(acked, 0u);

    const Replayed r = replay_all(rec_dir);
    EXPECT_TRUE(r.all_match) << "round " << round;
    size_t torn = 0;
    for (const auto& p : r.problems) {
      EXPECT_NE(p.find("truncated"), std::string::npos) << p;
      EXPECT_NE(p.find("offset"), std::string::npos) << p;
      ++torn;
    }
    // This round's frames: all acknowledged ones, plus at most the one finished but not yet
    // acknowledged when the signal came.
    uint64_t this_round = 0;
    for (uint64_t s : r.sequences) this_round += s >= first;
    EXPECT_GE(this_round, acked) << "round " << round << ": acknowledged frames missing";
    EXPECT_LE(this_round, acked + 1) << "round " << round;
    EXPECT_LE(torn - torn_before, 1u) << "round " << round << ": more than the frame being written lost";
    torn_total += torn - torn_before;
    torn_before = torn;
    acked_total += acked;
    next_sequence = first + this_round;
    // Every frame there once, in order, from 0.
    for (size_t i = 0; i < r.sequences.size(); ++i) ASSERT_EQ(r.sequences[i], i) << "round " << round;
  }
  EXPECT_GE(next_sequence, acked_total);
  std::printf("kill -9 rounds: %d, frames acknowledged %llu, in the recording %llu, torn records %zu\n", rounds,
              static_cast<unsigned long long>(acked_total), static_cast<unsigned long long>(next_sequence), torn_total);
}

}  // namespace
}  // namespace dfgap::camera
