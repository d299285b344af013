// The run configuration file (`perseus run --config run.yaml`, `perseus bench --config`): YAML
// with up to five sections — run, preprocess, slam, map, registration — each a map of keys that
// set fields of PipelineOptions, e.g.
//
//   slam: {window: 25, motion_threshold: 2.4}
//   map: {output_stride: 2}
//   registration: {scale_drift: false}
//
// Every key is listed once, in run_config.cc, with where it goes in PipelineOptions and what it
// does; that one table both reads a file and writes one (`perseus config` prints every key with
// its default value and its description, a file to start from).
#pragma once

#include <string>
#include <vector>

#include "perseus/pipeline/pipeline.h"

namespace perseus::pipeline {

// Fills `options` from the file at `path`; keys the file does not give keep their value. An
// unknown section or key, a value of the wrong type, or one out of its range (the file's
// settings over the defaults are checked as a run checks its options) is an InputError naming
// the file and the key.
void ApplyRunConfig(const std::string& path, PipelineOptions* options);

// The configuration `options` amount to, as a file ApplyRunConfig reads back to the same
// options: every section and key with its value, a comment above each saying what it does. An
// unset run.depth_kind is written as a comment.
std::string FormatRunConfig(const PipelineOptions& options);

// "section.key" of every key, in the order of FormatRunConfig.
std::vector<std::string> RunConfigKeys();

}  // namespace perseus::pipeline
