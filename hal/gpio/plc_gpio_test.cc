#include "hal/gpio/plc_gpio.h"

#include <gtest/gtest.h>

// The lines themselves are tested against the kernel's gpio-sim in the emulated machine
// (tests/hil, ctest hil_gpio_sim); here, what needs no chip.
namespace dfgap::gpio {
namespace {

TEST(PlcGpio, NamesOfEdgesAndBiases) {
  EXPECT_EQ(*trigger_edge_from_name("rising"), TriggerEdge::kRising);
  EXPECT_EQ(*trigger_edge_from_name("falling"), TriggerEdge::kFalling);
  EXPECT_EQ(*trigger_edge_from_name("both"), TriggerEdge::kBoth);
  EXPECT_FALSE(trigger_edge_from_name("up").ok());
  EXPECT_EQ(*bias_from_name("pull-up"), Bias::kPullUp);
  EXPECT_EQ(*bias_from_name("as-is"), Bias::kAsIs);
  EXPECT_FALSE(bias_from_name("pullup").ok());
}

TEST(PlcGpio, SetupErrorsNameTheCause) {
  auto plc = plc::PlcHandshake::create({}, {});
  ASSERT_TRUE(plc.ok());
  PlcGpioConfig c;
  auto none = PlcGpio::start(c, **plc);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no chip"), std::string::npos);
  c.chip = "no-such-gpiochip";
  c.trigger.name = "trigger";
  auto missing = PlcGpio::start(c, **plc);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no-such-gpiochip"), std::string::npos) << missing.error().message;
  c.debounce_ms = -1;
  EXPECT_FALSE(PlcGpio::start(c, **plc).ok());
}

}  // namespace
}  // namespace dfgap::gpio
