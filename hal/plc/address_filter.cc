#include "hal/plc/address_filter.h"

#include <arpa/inet.h>

#include <charconv>

namespace dfgap::plc {

Result<AddressFilter> AddressFilter::parse(const std::vector<std::string>& entries) {
  AddressFilter f;
  for (const std::string& e : entries) {
    const size_t slash = e.find('/');
    const std::string host = e.substr(0, slash);
    int prefix = 32;
    if (slash != std::string::npos) {
      const char* first = e.data() + slash + 1;
      const char* last = e.data() + e.size();
      auto [end, ec] = std::from_chars(first, last, prefix);
      if (ec != std::errc() || end != last || first == last || prefix < 0 || prefix > 32)
        return Error{"client address '" + e + "': prefix length must be 0..32"};
    }
    in_addr a{};
    if (inet_pton(AF_INET, host.c_str(), &a) != 1)
      return Error{"client address '" + e + "': not an IPv4 address (a.b.c.d or a.b.c.d/n)"};
    const uint32_t mask = prefix == 0 ? 0u : ~uint32_t{0} << (32 - prefix);
    f.nets_.push_back({ntohl(a.s_addr) & mask, mask});
  }
  return f;
}

bool AddressFilter::admits(uint32_t address) const {
  if (nets_.empty()) return true;
  for (const Net& n : nets_)
    if ((address & n.mask) == n.address) return true;
  return false;
}

}  // namespace dfgap::plc
