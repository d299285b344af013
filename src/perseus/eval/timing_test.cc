#include "perseus/eval/timing.h"

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

TEST(Timing, BeforeAndAfterGlobalBa) {
  const std::string path = testing::TempDir() + "/timing.csv";
  WriteTextFileAtomically(path,
                          "frame,t_ns,phase,ms\n"
                          "0,0,track,10\n0,0,frontend,30\n"
                          "1,40000000,track,12\n1,40000000,frontend,28\n"
                          "2,80000000,track,11\n"
                          "-1,0,global_ba,300\n"
                          "-1,0,mapping,9\n");
  const TimingSummary t = ReadTimingCsv(path);
  EXPECT_EQ(t.num_frames, 3);
  EXPECT_DOUBLE_EQ(t.online_ms, 91);
  EXPECT_DOUBLE_EQ(t.global_ba_ms, 300);
  EXPECT_DOUBLE_EQ(t.ms_per_frame_before_global_ba, 91.0 / 3);
  EXPECT_DOUBLE_EQ(t.after_ms, 309);
  EXPECT_DOUBLE_EQ(t.ms_per_frame_after_global_ba, 400.0 / 3);
  EXPECT_DOUBLE_EQ(t.ms_by_phase.at("frontend"), 58);
  EXPECT_TRUE(t.has_global_ba);
}

TEST(Timing, ReadsFramesCsvOfPerseusRun) {
  const std::string path = testing::TempDir() + "/frames.csv";
  WriteTextFileAtomically(path,
                          "t_ns,status,keyframe,time_ms,flow_px,confident_fraction,reason\n"
                          "0,ok,1,30.000,0.000,1.000,\n40000000,ok,0,10.000,2.1,0.9,\n"
                          "80000000,lost,0,20.000,0,0,low confidence\n");
  const TimingSummary t = ReadTimingCsv(path);
  EXPECT_EQ(t.num_frames, 3);
  EXPECT_DOUBLE_EQ(t.ms_per_frame_before_global_ba, 20.0);
  EXPECT_FALSE(t.has_global_ba);
}

TEST(Timing, BadFilesAreClearErrors) {
  const std::string path = testing::TempDir() + "/timing.csv";
  WriteTextFileAtomically(path, "frame,ms\n0,1\n");
  EXPECT_THROW(ReadTimingCsv(path), InputError);
  WriteTextFileAtomically(path, "frame,t_ns,phase,ms\n0,0,track,abc\n");
  EXPECT_THROW(ReadTimingCsv(path), InputError);
  WriteTextFileAtomically(path, "frame,t_ns,phase,ms\n0,0,track,-1\n");
  EXPECT_THROW(ReadTimingCsv(path), InputError);
  WriteTextFileAtomically(path, "frame,t_ns,phase,ms\n-1,0,global_ba,5\n");
  EXPECT_THROW(ReadTimingCsv(path), InputError);
  EXPECT_THROW(ReadTimingCsv(path + ".missing"), InputError);
}

}  // namespace
}  // namespace perseus::eval
