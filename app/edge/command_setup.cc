#include <cstdio>

#include "app/edge/commands.h"
#include "app/edge/log.h"

namespace dfgap::edge {

std::optional<EdgeConfig> configure(const CommonArgs& common) {
  Result<EdgeConfig> loaded = common.config.empty() ? Result<EdgeConfig>(default_config()) : load_config(common.config);
  if (!loaded) {
    std::fprintf(stderr, "%s\n", loaded.error().message.c_str());
    return std::nullopt;
  }
  if (Status s = setup_logging(common.log_level.empty() ? loaded->log.level : common.log_level); !s) {
    std::fprintf(stderr, "%s\n", s.error().message.c_str());
    return std::nullopt;
  }
  return *loaded;
}

}  // namespace dfgap::edge
