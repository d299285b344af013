// Logging through spdlog. The CLI calls InitLogging once; library code logs with the
// PERSEUS_LOG_* macros (spdlog's default logger), which cost nothing when the level is off.
#pragma once

#include <spdlog/spdlog.h>

namespace perseus {

enum class LogLevel { kQuiet, kInfo, kVerbose };

// Sets the level and a compact pattern ("[perseus] message" on stderr). Idempotent.
void InitLogging(LogLevel level);

}  // namespace perseus

#define PERSEUS_LOG_DEBUG(...) SPDLOG_DEBUG(__VA_ARGS__)
#define PERSEUS_LOG_INFO(...) ::spdlog::info(__VA_ARGS__)
#define PERSEUS_LOG_WARN(...) ::spdlog::warn(__VA_ARGS__)
#define PERSEUS_LOG_ERROR(...) ::spdlog::error(__VA_ARGS__)
