// Progress lines: frames, fps, ETA; about once a second in place on a terminal, plain lines
// (no '\r') every 10 s otherwise.
#include "pipeline/progress.h"

#include <gtest/gtest.h>

namespace dkvins::pipeline {
namespace {

TEST(Progress, FormatsFramesRateAndEta) {
  EXPECT_EQ(ProgressReporter::Format(120, 2912, "frames", 10.0), "120/2912 frames, 12.0 fps, ETA 3m53s");
  EXPECT_EQ(ProgressReporter::Format(0, 100, "frames", 0.0), "0/100 frames");
  EXPECT_EQ(ProgressReporter::Format(100, 100, "frames", 4.0), "100/100 frames, 25.0 fps");
  EXPECT_EQ(ProgressReporter::Format(7, 0, "images", 1.0), "7 images, 7.0 fps");
  EXPECT_EQ(ProgressReporter::FormatDuration(59.4), "59s");
  EXPECT_EQ(ProgressReporter::FormatDuration(3725), "1h02m");
}

TEST(Progress, TerminalRefreshesInPlaceAboutOnceASecond) {
  std::vector<std::string> out;
  ProgressReporter p(100, "frames", [&](const std::string& s) { out.push_back(s); }, true, 1.0);
  p.UpdateAt(1, 0.1);   // first update prints
  p.UpdateAt(2, 0.5);   // too soon
  p.UpdateAt(10, 1.2);  // a second later
  p.FinishAt(100, 5.0);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].substr(0, 15), "\r1/100 frames, ");
  EXPECT_NE(out[1].find("10/100 frames, 8.3 fps, ETA 11s"), std::string::npos) << out[1];
  EXPECT_EQ(out[2].back(), '\n');
  EXPECT_NE(out[2].find("100/100 frames, 20.0 fps in 5s"), std::string::npos) << out[2];
}

TEST(Progress, RedirectedOutputGetsPlainLines) {
  std::vector<std::string> out;
  ProgressReporter p(100, "frames", [&](const std::string& s) { out.push_back(s); }, false, 10.0);
  for (int i = 1; i <= 100; ++i) p.UpdateAt(i, i * 0.25);  // 25 s
  p.FinishAt(100, 25.0);
  p.FinishAt(100, 26.0);  // once only
  ASSERT_EQ(out.size(), 4u);  // at 0.25 s, 10.25 s, 20.25 s, and the final line
  for (const auto& s : out) {
    EXPECT_EQ(s.find('\r'), std::string::npos) << s;
    EXPECT_EQ(s.rfind("progress: ", 0), 0u) << s;
    EXPECT_EQ(s.back(), '\n');
  }
  EXPECT_EQ(out[1], "progress: 41/100 frames, 4.0 fps, ETA 15s\n");
  EXPECT_EQ(out[3], "progress: 100/100 frames, 4.0 fps in 25s\n");
}

}  // namespace
}  // namespace dkvins::pipeline
