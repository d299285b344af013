// The perseus subcommands. Each Add*Command registers one subcommand on the app; its callback
// parses nothing itself (CLI11 fills an options struct) and calls the library. Keep these thin.
#pragma once

#include <CLI/CLI.hpp>

namespace perseus::cli {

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
// New subcommands: declare here, define in <name>_command.cc, call in main.cc.

}  // namespace perseus::cli
