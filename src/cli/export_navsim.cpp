// sgdrive export-navsim: a data set (the synthetic world included) -> a NAVSIM download that
// NAVSIM's Python tools and `sgdrive import-navsim` read (navsim/export.h).
#include <fmt/format.h>

#include "cli/commands.h"
#include "navsim/export.h"

namespace sgdrive::cli {

void add_export_navsim(CLI::App& app) {
  auto o = std::make_shared<NavsimExportOptions>();
  auto no_sensors = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "export-navsim", "Write a data set as a NAVSIM download: OpenScene log pickles, nuPlan GeoPackage maps, "
                       "JPEG/PCD sensor blobs and a scene filter yaml per split");
  cmd->footer(
      "Point NAVSIM at the result with OPENSCENE_DATA_ROOT=OUT and NUPLAN_MAPS_ROOT=OUT/maps, and use\n"
      "OUT/scene_filter/<split>.yaml as the scene filter. NAVSIM's map API knows nuPlan's four locations:\n"
      "a data set with more maps is written as OUT/part-00, OUT/part-01, ... of four maps each.");
  cmd->add_option("--data", o->data, "Data set file")->required();
  cmd->add_option("--out", o->out, "Output folder (must not exist; appears complete or not at all)")->required();
  cmd->add_option("--split", o->splits, "Splits to export (repeatable; default: all)");
  cmd->add_flag("--no-sensors", *no_sensors, "Write logs and maps only");
  cmd->callback([o, no_sensors] {
    o->sensors = !*no_sensors;
    const NavsimExportSummary s = export_navsim(*o);
    fmt::print("wrote {} in {:.1f} s: {} logs, {} frames, {} scenes, {} sensor files, {:.1f} MB{}\n", o->out,
               s.seconds, s.logs, s.frames, s.scenes, s.sensor_files, s.bytes / 1e6,
               s.parts > 1 ? fmt::format(" in {} parts of up to four maps", s.parts) : "");
  });
}

}  // namespace sgdrive::cli
