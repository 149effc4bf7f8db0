// The one reader of JSON input fields: every refusal names the field by its JSON pointer.
#include "ddrive/api/json_fields.h"

#include <gtest/gtest.h>

namespace ddrive::api {
namespace {

using nlohmann::json;

// The pointer and the reason of what `read` throws.
template <class Read>
std::pair<std::string, std::string> refusal(Read read) {
  try {
    read();
  } catch (const ConfigError& error) {
    return {error.pointer(), error.reason()};
  }
  return {"(nothing thrown)", ""};
}

TEST(JsonFields, AnUnknownMemberIsNamedWithItsKeyEscaped) {
  // RFC 6901: "a/b~c" is the token "a~1b~0c".
  const json value = {{"a/b~c", 1}};
  EXPECT_EQ(refusal([&] { JsonFields(value, "/plant", {"seed"}); }).first, "/plant/a~1b~0c");
  EXPECT_EQ(refusal([&] { JsonFields(json::array(), "/plant", {"seed"}); }),
            std::make_pair(std::string("/plant"), std::string("must be an object")));
}

TEST(JsonFields, EachReaderChecksItsTypeAndLeavesAnAbsentValueAlone) {
  const json value = {{"lag", 0.5}, {"ticks", 1440.0}, {"on", true}, {"gain", {1.0, 0.95}}};
  const JsonFields fields(value, "/plant", {"lag", "ticks", "on", "gain", "absent"});
  double lag = 0.0;
  fields.number_in("lag", lag, 0.0, 1.0, "s");
  EXPECT_EQ(lag, 0.5);
  int ticks = 0;
  fields.integer("ticks", ticks, 0.0, 1e6);  // 1440.0 has no fractional part: a whole number
  EXPECT_EQ(ticks, 1440);
  bool on = false;
  fields.boolean("on", on);
  EXPECT_TRUE(on);
  std::array<double, 2> gain{};
  fields.numbers("gain", gain);
  EXPECT_EQ(gain[1], 0.95);
  double untouched = 7.0;
  fields.number("absent", untouched);
  EXPECT_EQ(untouched, 7.0);
  EXPECT_EQ(refusal([&] { fields.require("absent"); }).first, "/plant/absent");
}

TEST(JsonFields, ARefusalSaysWhatTheValueMustBe) {
  const json value = {{"lag", 2.0}, {"ticks", 1.5}, {"on", 1}, {"gain", {1.0}}, {"mode", "x"}};
  const JsonFields fields(value, "", {"lag", "ticks", "on", "gain", "mode"});
  double lag = 0.0;
  EXPECT_EQ(refusal([&] { fields.number_in("lag", lag, 0.0, 1.0, "s"); }).second,
            "must be in [0, 1] s, got 2");
  int ticks = 0;
  EXPECT_EQ(refusal([&] { fields.integer("ticks", ticks, 0.0, 10.0); }).second,
            "must be a whole number");
  bool on = false;
  EXPECT_EQ(refusal([&] { fields.boolean("on", on); }).second, "must be true or false");
  std::array<double, 2> gain{};
  EXPECT_EQ(refusal([&] { fields.numbers("gain", gain); }).second, "must be an array of 2 numbers");
  enum class Mode { kA, kB };
  constexpr std::pair<std::string_view, Mode> kModes[] = {{"a", Mode::kA}, {"b", Mode::kB}};
  Mode mode = Mode::kA;
  EXPECT_EQ(refusal([&] { fields.choice("mode", mode, Names<Mode>{kModes}); }),
            std::make_pair(std::string("/mode"), std::string("must be one of \"a\", \"b\"")));
  // NaN cannot come from JSON text, but can from a document built in code.
  EXPECT_EQ(refusal([&] { JsonFields::as_number(json(std::nan("")), "/x"); }).second,
            "must be a finite number");
}

}  // namespace
}  // namespace ddrive::api
