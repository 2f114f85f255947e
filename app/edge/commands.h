#pragma once
// dfgap-edge's subcommands (edge_main.cc parses the command line into these). Each returns the
// process's exit code: 0 done (a stop signal included), 1 failed while running, 2 refused at
// setup (configuration, model, camera, ports), its message logged.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/edge/config.h"

namespace dfgap::edge {

struct CommonArgs {
  std::filesystem::path config;  // empty: the defaults
  std::string log_level;         // empty: the configuration's
};

// The configuration a subcommand runs with (the defaults, or the file) and logging set up at its
// level or --log-level's; nothing, with the error already on stderr, when either is refused.
std::optional<EdgeConfig> configure(const CommonArgs& common);

int run_command(const CommonArgs& common);

struct ReplayArgs {
  CommonArgs common;
  std::vector<std::filesystem::path> inputs;  // split folders, recordings, image folders
  std::filesystem::path out;                  // predictions.jsonl, overlays/
  std::vector<std::filesystem::path> gt;      // ground-truth splits to score against (splits given as inputs count)
  std::filesystem::path names;                // a recording's view names, one a line, in frame order
  std::filesystem::path model;                // replaces model.path
  bool overlays = true;
  bool modbus = true;
  std::optional<int> modbus_port;             // replaces modbus.port
  std::optional<int> status_port;             // enables the status page on this port (0: any free)
  bool hold = false;                          // the status page stays up after the last frame, until a stop signal
};
int replay_command(const ReplayArgs& args);

struct RecordArgs {
  CommonArgs common;
  std::filesystem::path out;
  long frames = 0;  // 0: until a stop signal
};
int record_command(const RecordArgs& args);

int check_config_command(const std::filesystem::path& config);

}  // namespace dfgap::edge
