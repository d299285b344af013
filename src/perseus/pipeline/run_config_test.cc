#include "perseus/pipeline/run_config.h"

#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::pipeline {
namespace {

using ::testing::HasSubstr;

TEST(RunConfig, SetsTheOptionsItNamesAndLeavesTheRest) {
  const std::string path = testing::TempDir() + "/run.yaml";
  WriteTextFileAtomically(
      path,
      "run: {mode: rgbd, threaded: true, depth_kind: model}\n"
      "preprocess: {size: 256}\n"
      "slam: {window: 30, photometric_weight: 0.01, photometric_in_frontend: false,\n"
      "       photometric_in_frontend_rgb: true, measured_photometric_in_frontend: true,\n"
      "       measured_dark_level: 4, measured_prior_scale_freedom: 0.25,\n"
      "       backend_proximity_distance: 40,\n"
      "       backend_edges_per_keyframe: 12, backend_rounds: 5, updates_per_keyframe: 3,\n"
      "       finish_threads: 1, frontend_threads: 1, cell_mean_correction_in_rgb_mode: false,\n"
      "       border_px: 2, border_px_in_rgb_mode: 6}\n"
      "map: {min_parallax_deg: 2.0, visibility_neighbours: 4,\n"
      "     occlusion_test_depth_over_median: 0, min_parallax_deg_in_rgb_mode: 3.5}\n"
      "registration: {scale_drift: false, scale_drift_knot_spacing_s: 3, robot_refinement: false,\n"
      "               robot_refinement_information: 0.5, robot_refinement_smoothing_s: 0.1}\n");
  PipelineOptions o;
  const PipelineOptions defaults;
  ApplyRunConfig(path, &o);
  EXPECT_EQ(o.mode, SlamMode::kRgbd);
  EXPECT_TRUE(o.threaded);
  EXPECT_EQ(o.depth_kind, slam::DepthPriorKind::kModel);
  EXPECT_TRUE(o.slam.measured_prior.photometric_in_frontend);
  EXPECT_EQ(o.slam.measured_prior.dark_level, 4);
  EXPECT_DOUBLE_EQ(o.slam.measured_prior.prior_scale_freedom, 0.25);
  EXPECT_FALSE(defaults.depth_kind.has_value()) << "unset: from the depth source";
  EXPECT_EQ(o.preprocess.output_width, 256);
  EXPECT_EQ(o.slam.window, 30);
  EXPECT_DOUBLE_EQ(o.slam.photometric_weight, 0.01);
  EXPECT_FALSE(o.slam.photometric_in_frontend);
  EXPECT_TRUE(o.slam.photometric_in_frontend_rgb);
  EXPECT_DOUBLE_EQ(o.slam.backend_proximity_distance, 40.0);
  EXPECT_EQ(o.slam.backend_edges_per_keyframe, 12);
  EXPECT_EQ(o.slam.backend_rounds, 5);
  EXPECT_EQ(o.slam.updates_per_keyframe, 3);
  EXPECT_EQ(o.slam.finish_threads, 1);
  EXPECT_EQ(o.slam.frontend_threads, 1);
  EXPECT_FALSE(o.slam_in_rgb_mode.cell_mean_correction);
  EXPECT_TRUE(defaults.slam_in_rgb_mode.cell_mean_correction);
  EXPECT_DOUBLE_EQ(o.slam.correspondence.border_px, 2.0);
  EXPECT_DOUBLE_EQ(o.slam_in_rgb_mode.border_px, 6.0);
  EXPECT_DOUBLE_EQ(o.map.min_parallax_deg, 2.0);
  EXPECT_EQ(o.map.visibility_neighbours, 4);
  EXPECT_DOUBLE_EQ(o.map.occlusion_test_depth_over_median, 0.0);
  EXPECT_DOUBLE_EQ(o.map_in_rgb_mode.min_parallax_deg, 3.5);
  EXPECT_EQ(o.map_in_rgb_mode.visibility_neighbours,
            defaults.map_in_rgb_mode.visibility_neighbours);
  EXPECT_FALSE(o.scale_drift.enabled);
  EXPECT_DOUBLE_EQ(o.scale_drift.knot_spacing_s, 3.0);
  EXPECT_FALSE(o.robot_refinement.enabled);
  EXPECT_DOUBLE_EQ(o.robot_refinement.slam.information_scale, 0.5);
  EXPECT_DOUBLE_EQ(o.robot_refinement.smoothing_half_window_s, 0.1);
  EXPECT_EQ(o.robot_refinement.slam.rounds, defaults.robot_refinement.slam.rounds);
  EXPECT_DOUBLE_EQ(o.slam.motion_threshold, defaults.slam.motion_threshold);
  EXPECT_EQ(o.slam.backend_ba_iterations, defaults.slam.backend_ba_iterations);
}

TEST(RunConfig, MistakesNameTheFileAndTheKey) {
  const std::string path = testing::TempDir() + "/bad.yaml";
  auto error_of = [&](const std::string& text) {
    WriteTextFileAtomically(path, text);
    PipelineOptions o;
    try {
      ApplyRunConfig(path, &o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error_of("slam: {windw: 3}\n"),
              ::testing::AllOf(HasSubstr(path), HasSubstr("unknown key 'slam.windw'")));
  EXPECT_THAT(error_of("slam: {window: many}\n"),
              HasSubstr("'slam.window' has a value of the wrong type"));
  EXPECT_THAT(error_of("slams: {window: 3}\n"), HasSubstr("unknown section 'slams'"));
  EXPECT_THAT(error_of("run: {mode: stereo}\n"), HasSubstr("run.mode: expected rgb or rgbd"));
  EXPECT_THAT(
      error_of("run: {depth_kind: sensor}\n"),
      ::testing::AllOf(HasSubstr(path),
                       HasSubstr("run.depth_kind: expected model or measured, found 'sensor'")));
  EXPECT_THAT(error_of("slam: [1, 2\n"), HasSubstr("not a valid YAML run configuration"));
  EXPECT_THAT(error_of("slam: {window: -3}\n"),
              ::testing::AllOf(HasSubstr(path), HasSubstr("'slam.window: -3' is out of range")));
  EXPECT_THAT(error_of("slam: {window: 20}\nmap: {output_stride: 0}\n"),
              HasSubstr("'map.output_stride: 0' is out of range"));
}

// What FormatRunConfig writes is a run configuration that ApplyRunConfig reads back to the same
// options: the defaults, and options that differ from them in every kind of key.
TEST(RunConfig, WhatItWritesReadsBackToTheSameOptions) {
  const std::string path = testing::TempDir() + "/roundtrip.yaml";
  const PipelineOptions defaults;
  WriteTextFileAtomically(path, FormatRunConfig(defaults));
  PipelineOptions changed;
  changed.mode = SlamMode::kRgbd;
  changed.slam.window = 17;
  changed.slam.motion_threshold = 2.0;
  changed.slam.photometric_weight = 1e-5;
  changed.map.output_stride = 3;
  changed.map.min_parallax_deg = 2.0;  // integral-valued double
  changed.preprocess.output_width = changed.preprocess.output_height = 256;
  changed.scale_drift.enabled = false;
  changed.registration.max_time_offset_ns = 120'500'000;
  changed.source.max_frames = 40;
  ApplyRunConfig(path, &changed);  // the defaults' file puts every key back
  EXPECT_EQ(FormatRunConfig(changed), FormatRunConfig(defaults));
  EXPECT_FALSE(changed.depth_kind.has_value()) << "written as a comment while unset";
  EXPECT_EQ(changed.slam.window, defaults.slam.window);
  EXPECT_EQ(changed.registration.max_time_offset_ns, defaults.registration.max_time_offset_ns);

  PipelineOptions custom;
  custom.mode = SlamMode::kRgbd;
  custom.depth_kind = slam::DepthPriorKind::kMeasured;
  custom.slam.window = 17;
  custom.slam.photometric_weight = 1e-5;
  custom.slam.correspondence.border_px = 0.1 + 0.2;  // not exactly representable in decimal
  custom.map.min_parallax_deg = 2.0;
  custom.preprocess.output_width = custom.preprocess.output_height = 256;
  custom.scale_drift.enabled = false;
  custom.registration.max_time_offset_ns = 120'500'000;
  custom.source.max_frames = 40;
  WriteTextFileAtomically(path, FormatRunConfig(custom));
  PipelineOptions read;
  ApplyRunConfig(path, &read);
  EXPECT_EQ(FormatRunConfig(read), FormatRunConfig(custom));
  EXPECT_EQ(read.mode, SlamMode::kRgbd);
  EXPECT_EQ(read.depth_kind, slam::DepthPriorKind::kMeasured);
  EXPECT_EQ(read.slam.window, 17);
  EXPECT_EQ(read.slam.photometric_weight, 1e-5);
  EXPECT_EQ(read.slam.correspondence.border_px, 0.1 + 0.2);
  EXPECT_EQ(read.map.min_parallax_deg, 2.0);
  EXPECT_EQ(read.preprocess.output_height, 256);
  EXPECT_FALSE(read.scale_drift.enabled);
  EXPECT_EQ(read.registration.max_time_offset_ns, 120'500'000);
  EXPECT_EQ(read.source.max_frames, 40);
}

// Every key is written once, under its section, with a comment above it.
TEST(RunConfig, EveryKeyIsWrittenOnceWithItsDescription) {
  const std::vector<std::string> keys = RunConfigKeys();
  EXPECT_GE(keys.size(), 70u);
  EXPECT_EQ(std::set<std::string>(keys.begin(), keys.end()).size(), keys.size());
  const std::string text = FormatRunConfig(PipelineOptions{});
  for (const std::string& key : keys) {
    const std::string name = key.substr(key.find('.') + 1);
    const size_t at = text.find("\n  " + name + ": ");
    const size_t commented = text.find("\n  # " + name + ":");
    ASSERT_TRUE(at != std::string::npos || commented != std::string::npos) << key;
    const size_t line = at != std::string::npos ? at : commented;
    // The line before the key is its description.
    const size_t previous = text.rfind('\n', line - 1);
    EXPECT_EQ(text.substr(previous + 1, 4), "  # ") << key;
  }
  for (const char* section : {"run:", "preprocess:", "slam:", "map:", "registration:"}) {
    EXPECT_THAT(text, HasSubstr(std::string("\n") + section + "\n"));
  }
  for (size_t start = 0, end; start < text.size(); start = end + 1) {
    end = text.find('\n', start);
    EXPECT_LE(end - start, 96u) << text.substr(start, end - start);
  }
}

TEST(RunConfig, AnEmptyFileOrSectionChangesNothing) {
  const std::string path = testing::TempDir() + "/empty.yaml";
  const PipelineOptions defaults;
  for (const char* text : {"", "# nothing\n", "slam:\nmap:\n"}) {
    WriteTextFileAtomically(path, text);
    PipelineOptions o;
    ApplyRunConfig(path, &o);
    EXPECT_EQ(FormatRunConfig(o), FormatRunConfig(defaults)) << text;
  }
}

}  // namespace
}  // namespace perseus::pipeline
