#include "perseus/io/yaml_file.h"

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {

YAML::Node LoadYamlFile(const std::string& path, const std::string& what) {
  CheckFileExists(path, what);
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    PERSEUS_THROW_INPUT("{}: not a valid YAML {} ({})", path, what, e.what());
  }
}

}  // namespace perseus
