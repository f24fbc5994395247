// A candump log whose buffered lines cannot be written (a full disk: /dev/full) reports it when it
// is flushed or closed instead of losing the lines silently.
#include <gtest/gtest.h>

#include <string>

#include "ff/hal/log/candump.hpp"

namespace ff::hal::log {
namespace {

CanFrame sync_frame() {
  CanFrame f{};
  f.id = 0x080;
  f.len = 1;
  f.data[0] = 1;
  return f;
}

TEST(CandumpWriter, FailedFlushOnAFullDiskIsReported) {
  CandumpWriter w("/dev/full", "vcan0");
  ASSERT_TRUE(w.is_open()) << w.error();
  EXPECT_TRUE(w.write(sync_frame(), 1'000'000));  // buffered: the write itself succeeds
  w.flush();
  EXPECT_EQ(w.error(), "write to /dev/full failed: No space left on device");
}

TEST(CandumpWriter, FailedCloseOnAFullDiskIsReported) {
  CandumpWriter w("/dev/full", "vcan0");
  ASSERT_TRUE(w.is_open()) << w.error();
  EXPECT_TRUE(w.write(sync_frame(), 1'000'000));
  w.close();
  EXPECT_FALSE(w.is_open());
  EXPECT_EQ(w.error(), "closing candump log /dev/full failed: No space left on device");
}

TEST(CandumpWriter, CloseOfAGoodLogLeavesNoError) {
  const std::string path = ::testing::TempDir() + "/candump_close_ok.log";
  CandumpWriter w(path, "vcan0");
  ASSERT_TRUE(w.is_open()) << w.error();
  EXPECT_TRUE(w.write(sync_frame(), 1'000'000));
  w.close();
  EXPECT_TRUE(w.error().empty()) << w.error();
  EXPECT_EQ(w.lines(), 1u);
}

}  // namespace
}  // namespace ff::hal::log
