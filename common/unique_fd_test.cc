#include "common/unique_fd.h"

#include <fcntl.h>
#include <sys/eventfd.h>

#include <utility>

#include <gtest/gtest.h>

namespace dfgap {
namespace {

bool is_open(int fd) { return fcntl(fd, F_GETFD) != -1; }

TEST(UniqueFd, ClosesOnceWhenTheOwnerGoes) {
  int raw = -1;
  {
    UniqueFd fd(eventfd(0, EFD_CLOEXEC));
    raw = fd.get();
    ASSERT_TRUE(fd.valid());
    EXPECT_TRUE(is_open(raw));
  }
  EXPECT_FALSE(is_open(raw));
}

TEST(UniqueFd, MovesOwnershipAndReleaseHandsItOver) {
  UniqueFd a(eventfd(0, EFD_CLOEXEC));
  const int raw = a.get();
  UniqueFd b = std::move(a);
  EXPECT_FALSE(a.valid());
  EXPECT_EQ(b.get(), raw);
  UniqueFd c(eventfd(0, EFD_CLOEXEC));
  const int other = c.get();
  c = std::move(b);  // the fd c held is closed, raw moves in
  EXPECT_FALSE(is_open(other));
  EXPECT_EQ(c.get(), raw);
  const int released = c.release();
  EXPECT_FALSE(c.valid());
  EXPECT_TRUE(is_open(released));
  ::close(released);
}

}  // namespace
}  // namespace dfgap
