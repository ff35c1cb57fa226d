// ThreadGroup: the heartbeat table is read (status, supervisor) while threads are still starting.
// The race this guards against shows only under TSan or ASan (tests/sanitizers, docs/results.md).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "runtime/workers.h"

namespace saccade::daemon {
namespace {

TEST(ThreadGroup, AgesAndStaleAreSafeWhileThreadsAreStillStarting) {
  constexpr int kThreads = 64;  // the vector reallocates several times on the way
  ThreadGroup group({});
  std::atomic<long> reads{0};
  // The first thread reads the table the whole time, as the controller's status does while main()
  // starts the engine and control threads after it.
  group.start("reader", 0, [&](Worker& w) {
    while (!w.stopping()) {
      w.beat();
      const auto ages = group.ages();
      const auto stale = group.stale(std::chrono::hours(1));
      // Every thread is in the table before it runs: the reader sees itself at least.
      EXPECT_GE(ages.size(), 1u);
      EXPECT_LE(ages.size(), static_cast<std::size_t>(kThreads + 1));
      EXPECT_TRUE(stale.empty());
      reads.fetch_add(1, std::memory_order_relaxed);
    }
  });
  // Names built with +=: GCC 12 -O3 gives a false -Wrestrict on "w" + std::to_string(i).
  auto name = [](int i) {
    std::string n = "w";
    n += std::to_string(i);
    return n;
  };
  for (int i = 0; i < kThreads; ++i) {
    group.start(name(i), 0, [](Worker& w) {
      while (!w.stopping()) {
        w.beat();
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
  }
  while (reads.load() < 10) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto ages = group.ages();
  ASSERT_EQ(ages.size(), static_cast<std::size_t>(kThreads + 1));
  EXPECT_EQ(ages.front().first, "reader");
  EXPECT_EQ(ages.back().first, name(kThreads - 1));
  EXPECT_EQ(group.names().size(), ages.size());
  group.requestStop();
  group.join();
}

// A thread that answers status (the control server) must list itself from its first request on:
// each thread finds its own name in the table the moment it starts.
TEST(ThreadGroup, EveryThreadIsListedBeforeItRuns) {
  ThreadGroup group({});
  constexpr int kThreads = 32;
  std::atomic<int> listed{0}, ran{0};
  for (int i = 0; i < kThreads; ++i) {
    std::string me = "t";  // += (GCC 12's false -Wrestrict, above)
    me += std::to_string(i);
    group.start(me, 0, [&, me](Worker&) {
      const auto names = group.names();
      if (std::find(names.begin(), names.end(), me) != names.end()) listed.fetch_add(1);
      ran.fetch_add(1);
    });
  }
  while (ran.load() < kThreads) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(listed.load(), kThreads);
  group.requestStop();
  group.join();
}

// Issue 18: an exception escaping a thread's body called std::terminate and ended the daemon.
// Now the thread ends, the process goes on, and the thread shows as stale (the supervisor then
// withholds WATCHDOG=1).
TEST(ThreadGroup, AThreadThatThrowsEndsAloneAndGoesStale) {
  ThreadGroup group({});
  std::atomic<bool> thrown{false};
  group.start("thrower", 0, [&](Worker&) {
    thrown = true;
    throw std::runtime_error("boom");
  });
  group.start("steady", 0, [](Worker& w) {
    while (!w.stopping()) {
      w.beat();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  while (!thrown) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto stale = group.stale(std::chrono::milliseconds(50));
  ASSERT_EQ(stale.size(), 1u);
  EXPECT_EQ(stale[0], "thrower");
  group.requestStop();
  group.join();
}

// Issue 28: the threads started for one task (a recording, the pictures, a sample's preparation)
// go through the group like the others: listed and watched while they run, dropped when finished.
TEST(ThreadGroup, FinishJoinsATaskThreadAndDropsItFromTheList) {
  ThreadGroup group({});
  std::atomic<bool> done{false};
  std::atomic<bool> ended{false};
  Worker& task = group.start("recorder", 0, [&](Worker& w) {
    while (!done && !w.stopping()) {
      w.beat();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // finish() must wait for this
    ended = true;
  });
  auto names = group.names();
  ASSERT_EQ(names.size(), 1u);
  EXPECT_EQ(names[0], "recorder");
  done = true;
  group.finish(task);
  EXPECT_TRUE(ended) << "finish() returned before the task's thread had ended";
  EXPECT_TRUE(group.names().empty());
  EXPECT_TRUE(group.ages().empty());
  EXPECT_TRUE(group.stale(std::chrono::nanoseconds(0)).empty());
  group.requestStop();
  group.join();
}

// finish() beside the group's own join() (a recording stopped while the daemon shuts down):
// whichever takes the thread joins it, the other waits until the task has returned.
TEST(ThreadGroup, FinishBesideJoinWaitsForTheTaskEitherWay) {
  for (int round = 0; round < 20; ++round) {
    ThreadGroup group({});
    std::atomic<bool> ended{false};
    Worker& task = group.start("pictures", 0, [&](Worker& w) {
      while (!w.stopping()) w.beat();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      ended = true;
    });
    group.requestStop();
    std::thread joiner([&] { group.join(); });
    group.finish(task);
    EXPECT_TRUE(ended);
    joiner.join();
  }
}

// threads.h gives sample-prep max_silence_s beyond the heartbeat timeout (one SIFT call it
// cannot interrupt); every other thread is stale after the timeout alone.
TEST(ThreadGroup, AThreadsMaxSilenceDelaysOnlyItsOwnStaleReport) {
  ThreadGroup group({});
  std::atomic<bool> release{false};
  auto silent = [&](Worker&) {
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  };
  Worker& prep = group.start("sample-prep", 0, silent);
  Worker& rec = group.start("recorder", 0, silent);
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  const auto stale = group.stale(std::chrono::milliseconds(20));
  ASSERT_EQ(stale.size(), 1u);
  EXPECT_EQ(stale[0], "recorder");
  release = true;
  group.finish(prep);
  group.finish(rec);
}

}  // namespace
}  // namespace saccade::daemon
