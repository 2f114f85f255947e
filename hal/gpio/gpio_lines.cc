#include "hal/gpio/gpio_lines.h"

#include <charconv>
#include <exception>

#include <gpiod.hpp>

namespace dfgap::gpio {
namespace {

// The binding reports failures as exceptions; they stop here and become error values.
struct Found {
  gpiod::chip chip;
  gpiod::line line;
};

Result<Found> find(const std::string& chip_name, const std::string& line_name) {
  if (line_name.empty()) return Error{"no line name given"};
  try {
    gpiod::chip chip(chip_name, gpiod::chip::OPEN_LOOKUP);
    gpiod::line line = chip.find_line(line_name);
    if (!line) {
      unsigned offset = 0;
      const char* end = line_name.data() + line_name.size();
      auto [p, ec] = std::from_chars(line_name.data(), end, offset);
      if (ec != std::errc() || p != end || offset >= chip.num_lines())
        return Error{"chip " + chip_name + " (" + chip.label() + "): no line named '" + line_name + "'"};
      line = chip.get_line(offset);
    }
    return Found{chip, line};
  } catch (const std::exception& e) {
    return Error{"gpio chip '" + chip_name + "': " + e.what()};
  }
}

std::string holder(const gpiod::line& line) {
  try {
    const std::string c = line.consumer();
    return c.empty() ? "" : " (held by '" + c + "')";
  } catch (const std::exception&) {
    return "";
  }
}

std::string describe(const std::string& chip, const LineConfig& line) {
  return chip + "/" + line.name + (line.active_low ? " (active low)" : "");
}

}  // namespace

Result<Bias> bias_from_name(const std::string& name) {
  if (name == "as-is") return Bias::kAsIs;
  if (name == "disable") return Bias::kDisable;
  if (name == "pull-up") return Bias::kPullUp;
  if (name == "pull-down") return Bias::kPullDown;
  return Error{"bias '" + name + "': expected as-is, disable, pull-up or pull-down"};
}

struct InputLine::Impl {
  gpiod::chip chip;
  gpiod::line line;
};

InputLine::InputLine(std::unique_ptr<Impl> impl, std::string description)
    : impl_(std::move(impl)), description_(std::move(description)) {}

InputLine::~InputLine() {
  try {
    impl_->line.release();
  } catch (const std::exception&) {
  }
}

Result<std::unique_ptr<InputLine>> InputLine::open(const std::string& chip, const LineConfig& config, Bias bias,
                                                   const std::string& consumer) {
  const std::string what = describe(chip, config);
  auto found = find(chip, config.name);
  if (!found) return with_context("input " + what, found.error());
  std::bitset<32> flags;
  if (config.active_low) flags |= gpiod::line_request::FLAG_ACTIVE_LOW;
  if (bias == Bias::kDisable) flags |= gpiod::line_request::FLAG_BIAS_DISABLE;
  if (bias == Bias::kPullUp) flags |= gpiod::line_request::FLAG_BIAS_PULL_UP;
  if (bias == Bias::kPullDown) flags |= gpiod::line_request::FLAG_BIAS_PULL_DOWN;
  try {
    found->line.request({consumer, gpiod::line_request::EVENT_BOTH_EDGES, flags});
  } catch (const std::exception& e) {
    return Error{"input " + what + ": request failed" + holder(found->line) + ": " + e.what()};
  }
  auto impl = std::make_unique<Impl>(Impl{found->chip, found->line});
  return std::unique_ptr<InputLine>(new InputLine(std::move(impl), what));
}

int InputLine::fd() const {
  try {
    return impl_->line.event_get_fd();
  } catch (const std::exception&) {
    return -1;
  }
}

Result<Edge> InputLine::read_edge() {
  try {
    const gpiod::line_event e = impl_->line.event_read();
    return Edge{e.event_type == gpiod::line_event::RISING_EDGE, e.timestamp};
  } catch (const std::exception& e) {
    return Error{"input " + description_ + ": " + e.what()};
  }
}

Result<bool> InputLine::value() const {
  try {
    return impl_->line.get_value() != 0;
  } catch (const std::exception& e) {
    return Error{"input " + description_ + ": " + e.what()};
  }
}

struct OutputLine::Impl {
  gpiod::chip chip;
  gpiod::line line;
};

OutputLine::OutputLine(std::unique_ptr<Impl> impl, std::string description)
    : impl_(std::move(impl)), description_(std::move(description)) {}

OutputLine::~OutputLine() {
  try {
    impl_->line.release();
  } catch (const std::exception&) {
  }
}

Result<std::unique_ptr<OutputLine>> OutputLine::open(const std::string& chip, const LineConfig& config,
                                                     bool initial, const std::string& consumer) {
  const std::string what = describe(chip, config);
  auto found = find(chip, config.name);
  if (!found) return with_context("output " + what, found.error());
  std::bitset<32> flags;
  if (config.active_low) flags |= gpiod::line_request::FLAG_ACTIVE_LOW;
  try {
    found->line.request({consumer, gpiod::line_request::DIRECTION_OUTPUT, flags}, initial ? 1 : 0);
  } catch (const std::exception& e) {
    return Error{"output " + what + ": request failed" + holder(found->line) + ": " + e.what()};
  }
  auto impl = std::make_unique<Impl>(Impl{found->chip, found->line});
  return std::unique_ptr<OutputLine>(new OutputLine(std::move(impl), what));
}

Status OutputLine::set(bool active) {
  try {
    impl_->line.set_value(active ? 1 : 0);
    return Status::Ok();
  } catch (const std::exception& e) {
    return Error{"output " + description_ + ": " + e.what()};
  }
}

}  // namespace dfgap::gpio
