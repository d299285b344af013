#include "perseus/util/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace perseus {

void InitLogging(LogLevel level) {
  auto logger = spdlog::get("perseus");
  if (!logger) {
    logger = spdlog::stderr_color_mt("perseus");
    spdlog::set_default_logger(logger);
  }
  logger->set_pattern("[%^%l%$] %v");
  switch (level) {
    case LogLevel::kQuiet:
      logger->set_level(spdlog::level::warn);
      break;
    case LogLevel::kInfo:
      logger->set_level(spdlog::level::info);
      break;
    case LogLevel::kVerbose:
      logger->set_level(spdlog::level::debug);
      break;
  }
}

}  // namespace perseus
