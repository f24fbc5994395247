// The stack prefault is bounded by the calling thread's stack: a request larger than the stack
// (which used to overflow it with SIGSEGV) is clamped, with a warning naming both sizes.
#include <gtest/gtest.h>

#include <pthread.h>

#include <cstddef>
#include <string>

#include "fakes.hpp"
#include "ff/hal/linux/realtime.hpp"

namespace ff::hal::rt {
namespace {

constexpr std::size_t kThreadStackKib = 256;

struct Result {
  std::size_t stack_kib = 0;
  RealtimeSetup setup;
};

void* set_up_on_this_thread(void* arg) {
  auto* r = static_cast<Result*>(arg);
  r->stack_kib = stack_size_kib();
  test::FakeOs os;
  RealtimeRuntime rt(os, nullptr);
  RealtimeConfig c;  // the default prefault, 512 KiB, is twice this thread's stack
  r->setup = rt.setup(c);
  return nullptr;
}

TEST(StackPrefault, StackSizeOfTheMainThreadIsKnown) {
  // glibc reports the main thread's stack from RLIMIT_STACK (8 MiB by default), never 0 on Linux.
  EXPECT_GT(stack_size_kib(), 64u);
}

TEST(StackPrefault, RequestLargerThanTheThreadStackIsClampedWithAWarning) {
  pthread_attr_t attr;
  ASSERT_EQ(pthread_attr_init(&attr), 0);
  ASSERT_EQ(pthread_attr_setstacksize(&attr, kThreadStackKib * 1024), 0);
  Result r;
  pthread_t t;
  ASSERT_EQ(pthread_create(&t, &attr, set_up_on_this_thread, &r), 0);
  ASSERT_EQ(pthread_join(t, nullptr), 0);
  pthread_attr_destroy(&attr);

  EXPECT_EQ(r.stack_kib, kThreadStackKib);
  EXPECT_EQ(r.setup.stack_prefaulted_kib, kThreadStackKib - 64);
  ASSERT_EQ(r.setup.warnings.size(), 1u);
  EXPECT_EQ(r.setup.warnings[0], "stack prefault of 512 KiB exceeds this thread's 256 KiB stack: prefaulting 192 KiB");
}

TEST(StackPrefault, RequestThatFitsIsTakenAsIs) {
  test::FakeOs os;
  RealtimeRuntime rt(os, nullptr);
  RealtimeConfig c;
  c.prefault_stack_kib = 128;
  const RealtimeSetup& s = rt.setup(c);
  EXPECT_EQ(s.stack_prefaulted_kib, 128u);
  EXPECT_TRUE(s.warnings.empty());
}

}  // namespace
}  // namespace ff::hal::rt
