#pragma once
// IPv4 client allow-lists from configuration: "192.168.0.10", "10.0.0.0/8". An empty list admits
// every address.
#include <cstdint>
#include <string>
#include <vector>

#include "common/result.h"

namespace dfgap::plc {

class AddressFilter {
 public:
  static Result<AddressFilter> parse(const std::vector<std::string>& entries);
  bool admits(uint32_t address_host_order) const;
  bool empty() const { return nets_.empty(); }

 private:
  struct Net {
    uint32_t address;
    uint32_t mask;
  };
  std::vector<Net> nets_;
};

}  // namespace dfgap::plc
