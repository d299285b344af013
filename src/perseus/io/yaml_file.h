// Reading a YAML file with yaml-cpp (the run configuration, model cards, a dataset's meta.yaml):
// one place that turns a missing file or a parse error into an InputError naming the file.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

namespace perseus {

// The file's root node (a null node for an empty file or one with only comments). Throws
// InputError "<what>: <path> does not exist" or "<path>: not a valid YAML <what> (<parser's
// message>)".
YAML::Node LoadYamlFile(const std::string& path, const std::string& what);

}  // namespace perseus
