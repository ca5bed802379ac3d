// ProgressLine in a log (stderr not a terminal): one line per interval, and finish() prints the
// latest state only if it was not printed yet.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "commands.hpp"

namespace {

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(ProgressLine, FinishNeverPrintsAnOlderStateAfterANewerOne) {
  testing::internal::CaptureStderr();
  {
    nbv::app::ProgressLine p(false, 0.5);
    p.update("state 1");  // printed: the first line
    p.update("state 2");  // within the interval: pending
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    p.update("state 3");  // printed: the interval has passed
    p.finish();           // state 3 is the latest and already printed
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(count(err, "state 1"), 1) << err;
  EXPECT_EQ(count(err, "state 2"), 0) << err;
  EXPECT_EQ(count(err, "state 3"), 1) << err;
  EXPECT_LT(err.find("state 1"), err.find("state 3")) << err;
}

TEST(ProgressLine, FinishPrintsTheLatestStateOnceWhenItWasPending) {
  testing::internal::CaptureStderr();
  {
    nbv::app::ProgressLine p(false, 60.0);
    p.update("state 1");
    p.update("state 2");
    p.finish();
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(count(err, "state 1"), 1) << err;
  EXPECT_EQ(count(err, "state 2"), 1) << err;
}

TEST(ProgressLine, QuietPrintsNothing) {
  testing::internal::CaptureStderr();
  {
    nbv::app::ProgressLine p(true, 0.0);
    p.update("state 1");
    p.finish();
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}
