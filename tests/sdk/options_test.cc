// The typed option schema of the SDK: parsing, ranges (no narrowing), lists, choices, required
// options, unknown keys, help rendered from the defaults, and the C description a host reads back.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "ccgs/sdk/options.h"

using namespace ccgs::sdk;

namespace {

enum class Mode { kFast, kExact };

struct Example {
  int count = 12;
  double rate = 0.25;
  bool flag = false;
  std::filesystem::path dir;
  Mode mode = Mode::kExact;
  std::vector<double> weights = {1, 2.5};
  std::uint64_t seed = 7;
};

const OptionSchema<Example>& ExampleSchema() {
  static const OptionSchema<Example> schema{
      Int("count", &Example::count, 1, 100, "how many"),
      Number("rate", &Example::rate, Between(0, 1), "a fraction"),
      Flag("flag", &Example::flag, "a switch"),
      Text("dir", &Example::dir, "a folder").Required(),
      Choice("mode", &Example::mode, {{"fast", Mode::kFast}, {"exact", Mode::kExact}}, "how"),
      List("weights", &Example::weights, "per-class weights"),
      Int("seed", &Example::seed, 0, std::numeric_limits<std::int64_t>::max(), "random seed")};
  return schema;
}

std::string Error(std::vector<std::pair<std::string, std::string>> pairs) {
  try {
    ExampleSchema().Parse(pairs);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST(OptionSchema, ParsesEveryTypeFromText) {
  const Example e = ExampleSchema().Parse({{"count", "40"},
                                           {"rate", "0.5"},
                                           {"flag", "yes"},
                                           {"dir", "/data/masks"},
                                           {"mode", "fast"},
                                           {"weights", "3"},
                                           {"weights", "-1.5"},
                                           {"weights", "1e3"},
                                           {"seed", "18446744073709551"}});
  EXPECT_EQ(e.count, 40);
  EXPECT_DOUBLE_EQ(e.rate, 0.5);
  EXPECT_TRUE(e.flag);
  EXPECT_EQ(e.dir, "/data/masks");
  EXPECT_EQ(e.mode, Mode::kFast);
  EXPECT_EQ(e.weights, (std::vector<double>{3, -1.5, 1000}));
  EXPECT_EQ(e.seed, 18446744073709551u);
  const Example d = ExampleSchema().Parse({{"dir", "x"}});
  EXPECT_EQ(d.count, 12);
  EXPECT_EQ(d.mode, Mode::kExact);
  EXPECT_EQ(d.weights, (std::vector<double>{1, 2.5}));
}

TEST(OptionSchema, RejectsBadValuesNamingKeyAndRange) {
  EXPECT_EQ(Error({{"dir", "x"}, {"count", "0"}}), "option 'count' must be an integer in [1, 100], got '0'");
  EXPECT_EQ(Error({{"dir", "x"}, {"count", "12x"}}), "option 'count' must be an integer in [1, 100], got '12x'");
  EXPECT_EQ(Error({{"dir", "x"}, {"count", "99999999999999999999"}}),
            "option 'count' must be an integer in [1, 100], got '99999999999999999999'");
  EXPECT_EQ(Error({{"dir", "x"}, {"count", "1.5"}}), "option 'count' must be an integer in [1, 100], got '1.5'");
  EXPECT_EQ(Error({{"dir", "x"}, {"rate", "fast"}}), "option 'rate' must be a number in [0, 1], got 'fast'");
  EXPECT_EQ(Error({{"dir", "x"}, {"rate", "inf"}}), "option 'rate' must be a number in [0, 1], got 'inf'");
  EXPECT_EQ(Error({{"dir", "x"}, {"rate", "1e999"}}), "option 'rate' must be a number in [0, 1], got '1e999'");
  EXPECT_EQ(Error({{"dir", "x"}, {"flag", "maybe"}}), "option 'flag' must be true or false, got 'maybe'");
  EXPECT_EQ(Error({{"dir", "x"}, {"mode", "slow"}}), "option 'mode' must be one of fast, exact, got 'slow'");
  EXPECT_EQ(Error({{"dir", "x"}, {"weights", "1"}, {"weights", "x"}}),
            "option 'weights' element 2 must be a number, got 'x'");
  EXPECT_EQ(Error({{"dir", "x"}, {"seed", "-1"}}),
            "option 'seed' must be an integer >= 0, got '-1'");
  EXPECT_EQ(Error({{"dir", "x"}, {"count", "3"}, {"count", "4"}}), "option 'count' is given more than once");
  EXPECT_EQ(Error({}), "option 'dir' is required: a folder");
  EXPECT_EQ(Error({{"dir", "x"}, {"typo", "1"}, {"cuont", "2"}}),
            "unknown option 'cuont', 'typo' (known options: count, rate, flag, dir, mode, weights, seed)");
}

TEST(OptionSchema, IntRangeIsClippedToTheMember) {
  struct Small {
    std::int16_t n = 0;
  };
  static const OptionSchema<Small> schema{Int("n", &Small::n, -1'000'000, 1'000'000, "small")};
  EXPECT_EQ(schema.specs()[0].RangeText(), "[-32768, 32767]");
  try {
    schema.Parse({{"n", "40000"}});
    FAIL() << "40000 narrowed into int16";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "option 'n' must be an integer in [-32768, 32767], got '40000'");
  }
}

TEST(OptionSchema, HelpAndDescriptionComeFromTheDefaults) {
  EXPECT_EQ(ExampleSchema().Help(),
            "count=12: how many\n"
            "rate=0.25: a fraction\n"
            "flag=false: a switch\n"
            "dir=(required): a folder\n"
            "mode=exact: how\n"
            "weights=[1, 2.5]: per-class weights\n"
            "seed=7: random seed");
  const auto c = ExampleSchema().c_specs();
  ASSERT_EQ(c.size(), 7u);
  EXPECT_STREQ(c[0].key, "count");
  EXPECT_EQ(c[0].type, std::uint32_t(CCGS_OPTION_INT));
  EXPECT_EQ(c[0].int_min, 1);
  EXPECT_EQ(c[0].int_max, 100);
  EXPECT_STREQ(c[4].choices, "fast|exact");
  EXPECT_EQ(c[3].flags & CCGS_OPTION_REQUIRED, std::uint32_t(CCGS_OPTION_REQUIRED));
  EXPECT_EQ(c[5].element_type, std::uint32_t(CCGS_OPTION_NUMBER));
  // What a host reads back judges values the same way the plugin does.
  for (std::size_t i = 0; i < c.size(); ++i) {
    const OptionSpec back = SpecFromC(c[i]);
    EXPECT_EQ(back.HelpLine(), ExampleSchema().specs()[i].HelpLine());
    EXPECT_EQ(back.Problem("0"), ExampleSchema().specs()[i].Problem("0")) << back.key;
  }
  EXPECT_EQ(SpecFromC(c[0]).Problem({"5"}, true), "must be a single value (an integer in [1, 100]), not a list");
  EXPECT_EQ(SpecFromC(c[5]).Problem({"5"}, false), "");
}

TEST(OptionSchema, CheckJudgesAStructFilledInCode) {
  Example e;
  e.rate = 2;
  try {
    ExampleSchema().Check(e);
    FAIL() << "rate 2 accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "option 'rate' must be a number in [0, 1], got '2'");
  }
  e.rate = 1;
  EXPECT_NO_THROW(ExampleSchema().Check(e));
}

TEST(OptionSchema, NumbersPrintShortestAndRangesReadNaturally) {
  EXPECT_EQ(detail::FormatNumber(0.2), "0.2");
  EXPECT_EQ(detail::FormatNumber(1.6e-6), "1.6e-06");
  EXPECT_EQ(detail::FormatNumber(30000), "30000");
  OptionSpec s;
  s.type = OptionType::kNumber;
  s.range = Above(0);
  EXPECT_EQ(s.Expected(), "a number > 0");
  s.range = Range{0, 1, false, true};
  EXPECT_EQ(s.Expected(), "a number in [0, 1)");
  s.range = AnyNumber();
  EXPECT_EQ(s.Expected(), "a number");
}
