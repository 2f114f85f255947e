// dfgap-edge: the edge application (docs/application.md). Subcommands run, replay, record and
// check-config, each with --help.
#include <CLI/CLI.hpp>

#include "app/edge/commands.h"

int main(int argc, char** argv) {
  using namespace dfgap::edge;
  CLI::App app{"DFGAP Edge: camera -> part segmentation and 6D poses -> Modbus / GPIO (docs/application.md)."};
  app.require_subcommand(1);
  CommonArgs run_args;
  CLI::App* run = app.add_subcommand("run", "The service: capture, inference and publishing until SIGTERM / SIGINT");
  run->add_option("-c,--config", run_args.config, "Configuration (TOML; app/edge/example.toml documents it)");
  run->add_option("--log-level", run_args.log_level, "Replaces log.level: trace, debug, info, warn, error, off");

  ReplayArgs replay_args;
  std::string names;
  int port = -1, status_port = -1;
  bool hold = false;
  bool no_overlays = false, no_modbus = false;
  CLI::App* replay = app.add_subcommand(
      "replay", "Recorded frames through the loop: predictions (JSON Lines), overlays, Modbus; a summary");
  replay->add_option("inputs", replay_args.inputs,
                     "Dataset splits (index.txt, rgb/: scored against their ground truth), recordings (.dfrec) or "
                     "image folders")->required();
  replay->add_option("-o,--out", replay_args.out, "Output folder: predictions.jsonl, overlays/")->required();
  replay->add_option("-c,--config", replay_args.common.config, "Configuration (TOML)");
  replay->add_option("--log-level", replay_args.common.log_level, "Replaces log.level");
  replay->add_option("--model", replay_args.model, "Replaces model.path");
  replay->add_option("--gt", replay_args.gt, "Also score against this split's ground truth (repeatable)");
  replay->add_option("--names", names, "A recording's view names, one a line, in frame order");
  replay->add_option("--modbus-port", port, "Replaces modbus.port (0: any free port, logged)");
  replay->add_option("--status-port", status_port,
                     "Serve the status page and /metrics on this port (0: any free port, logged), bound as "
                     "status_page.bind says (default 127.0.0.1)");
  replay->add_flag("--hold", hold, "Keep the status page up after the last frame, until SIGINT / SIGTERM");
  replay->add_flag("--no-overlays", no_overlays, "No overlay PNGs");
  replay->add_flag("--no-modbus", no_modbus, "No Modbus servers (the register map is still filled)");

  RecordArgs record_args;
  CLI::App* record = app.add_subcommand("record", "The configured camera into a recording (docs/recording.md)");
  record->add_option("-o,--out", record_args.out, "Recording folder (.dfrec)")->required();
  record->add_option("-c,--config", record_args.common.config, "Configuration (TOML)");
  record->add_option("--frames", record_args.frames, "Stop after this many frames (0: at SIGINT / SIGTERM)");
  record->add_option("--log-level", record_args.common.log_level, "Replaces log.level");

  std::string check_path;
  CLI::App* check = app.add_subcommand("check-config", "Check a configuration file; start nothing (exit 2 on errors)");
  check->add_option("config", check_path, "Configuration (TOML)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (*run) return run_command(run_args);
  if (*replay) {
    replay_args.names = names;
    replay_args.overlays = !no_overlays;
    replay_args.modbus = !no_modbus;
    if (port >= 0) replay_args.modbus_port = port;
    if (status_port >= 0) replay_args.status_port = status_port;
    replay_args.hold = hold;
    return replay_command(replay_args);
  }
  if (*record) return record_command(record_args);
  return check_config_command(check_path);
}
