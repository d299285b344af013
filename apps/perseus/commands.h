// The perseus subcommands. Each Add*Command registers one subcommand on the app; its callback
// parses nothing itself (CLI11 fills an options struct) and calls the library. Keep these thin.
#pragma once

#include <cstdlib>
#include <string>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

namespace perseus::cli {

// Range checks for numeric options whose messages read as a user would write them ("--every: 0
// is not > 0"; CLI11's own PositiveNumber prints the largest double as its upper bound). `op` is
// one of >, >=, <, <=; chain two for an interval: AtLeast(0) & LessThan(0.5).
inline CLI::Validator NumberCheck(double bound, const std::string& op) {
  return CLI::Validator(
      [bound, op](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || *end != '\0') return fmt::format("{} is not a number", value);
        const bool ok = op == ">"    ? v > bound
                        : op == ">=" ? v >= bound
                        : op == "<"  ? v < bound
                                     : v <= bound;
        return ok ? "" : fmt::format("{} is not {} {}", value, op, bound);
      },
      fmt::format("{} {}", op, bound));
}
inline CLI::Validator GreaterThan(double bound) { return NumberCheck(bound, ">"); }
inline CLI::Validator AtLeast(double bound) { return NumberCheck(bound, ">="); }
inline CLI::Validator LessThan(double bound) { return NumberCheck(bound, "<"); }
inline CLI::Validator AtMost(double bound) { return NumberCheck(bound, "<="); }

void AddCameraCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddSimulateCommand(CLI::App& app);
void AddHandEyeCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddInferCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);
void AddUndistortCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);
void AddBenchCommand(CLI::App& app);
void AddSfmCommand(CLI::App& app);
void AddConfigCommand(CLI::App& app);
void AddViewCommand(CLI::App& app);
// New subcommands: declare here, define in <name>_command.cc, call in main.cc.

}  // namespace perseus::cli
