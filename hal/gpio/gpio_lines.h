#pragma once
// GPIO lines through the kernel's character device (libgpiod 1.6; this file's .cc is the only
// one that includes its C++ binding). Lines are held for as long as their object lives: an
// output keeps its level (a released line falls back to its pull), an input delivers edge events.
// Chips and lines are named in the configuration: a chip by name ("gpiochip0"), label
// ("gpio-sim.0-node0"), path or number; a line by its name, or by its offset as a number.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "common/result.h"

namespace dfgap::gpio {

struct LineConfig {
  std::string name;         // empty: the line is not used
  bool active_low = false;  // logical 1 = electrical low
};

enum class Bias { kAsIs, kDisable, kPullUp, kPullDown };
Result<Bias> bias_from_name(const std::string& name);  // as-is, disable, pull-up, pull-down

struct Edge {
  bool rising = false;   // logical 0 -> 1 (after active_low)
  std::chrono::nanoseconds timestamp{0};  // the kernel's, CLOCK_MONOTONIC
};

class InputLine {
 public:
  static Result<std::unique_ptr<InputLine>> open(const std::string& chip, const LineConfig& line, Bias bias,
                                                 const std::string& consumer);
  ~InputLine();
  int fd() const;  // readable when edges are pending
  // Reads one pending edge (call when fd() is readable). Error: the line is gone.
  Result<Edge> read_edge();
  Result<bool> value() const;  // logical level
  const std::string& description() const { return description_; }

 private:
  struct Impl;
  explicit InputLine(std::unique_ptr<Impl> impl, std::string description);
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

class OutputLine {
 public:
  static Result<std::unique_ptr<OutputLine>> open(const std::string& chip, const LineConfig& line, bool initial,
                                                  const std::string& consumer);
  ~OutputLine();
  Status set(bool active);
  const std::string& description() const { return description_; }

 private:
  struct Impl;
  explicit OutputLine(std::unique_ptr<Impl> impl, std::string description);
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace dfgap::gpio
