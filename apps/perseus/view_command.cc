// perseus view PLY... --out FILE.html — point clouds (a run's map.ply or target.ply, a CT
// surface, an SfM model, an eval heat map) in 3D in the browser, one layer per file
// (mapping/map_viewer.h).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/mapping/map_viewer.h"
#include "perseus/util/logging.h"

namespace perseus::cli {
namespace {

struct ViewArgs {
  std::vector<std::string> plys;
  std::string out;
  std::string title;
  mapping::MapViewerOptions viewer;
};

// Colours for the clouds that have none (a CT surface): blue-gray first, then others.
const Color8 kPalette[] = {Color8(120, 160, 200), Color8(200, 170, 110), Color8(140, 200, 140),
                           Color8(200, 130, 180)};

}  // namespace

void AddViewCommand(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view",
      "Point clouds (PLY) in 3D in the browser: one self-contained HTML page, a layer per "
      "file, with measuring");
  cmd->add_option("ply", args->plys, "PLY files (e.g. run/map.ply data/ct_surface.ply)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "The page to write (e.g. view.html)")->required();
  cmd->add_option("--title", args->title, "Title of the page (default: the files' names)");
  cmd->add_option("--max-points", args->viewer.max_points,
                  "Most points in the page over all files; larger clouds are thinned evenly")
      ->check(AtLeast(1000))
      ->capture_default_str();
  cmd->add_option("--unit", args->viewer.unit, "Unit of the coordinates, for measuring")
      ->capture_default_str();
  cmd->callback([args] {
    std::vector<mapping::ViewerLayer> layers;
    std::string names;
    for (size_t i = 0; i < args->plys.size(); ++i) {
      const std::string name = std::filesystem::path(args->plys[i]).filename().string();
      const PointCloud cloud = ReadPly(args->plys[i]);
      layers.push_back(mapping::CloudLayer(name, cloud, kPalette[i % std::size(kPalette)]));
      names += (i ? ", " : "") + name;
    }
    mapping::WriteMapViewer(args->out, layers, {}, args->title.empty() ? names : args->title,
                            args->viewer);
    size_t shown = 0;
    for (const auto& s : mapping::SelectViewerPoints(layers, args->viewer.max_points)) {
      shown += s.size();
    }
    PERSEUS_LOG_INFO("view: {} with {} points of {} file(s); open it in a browser", args->out,
                     shown, layers.size());
  });
}

}  // namespace perseus::cli
