// JsonObjectReader and closestMatch (model/json_reader.h): every bad value is an ats::InputError
// whose field() is the full dotted path of the key and whose message says what is allowed;
// unknown keys are rejected with a did-you-mean (CLI.md "Files": "Unknown keys are an error").
#include "model/json_reader.h"

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/error.h"
#include "tests/support/input_error.h"

namespace ats {
namespace {

using nlohmann::json;

InputError inputError(const std::function<void()>& f) {
  return test::inputErrorFrom(f);
}

bool contains(const std::string& text, const std::string& fragment) {
  return text.find(fragment) != std::string::npos;
}

#define EXPECT_CONTAINS(text, fragment) \
  EXPECT_TRUE(contains((text), (fragment))) << "\"" << (text) << "\" lacks \"" << (fragment) << "\""

const std::vector<std::string> kArefs = {"ground", "common", "diff", "other"};

// --- closestMatch --------------------------------------------------------------------------------

TEST(JsonClosestMatch, PicksTheNearestCandidate) {
  // "gorund" → "ground": swap 'o'/'r' = 2 edits; "common" differs in 5 of 6 letters.
  EXPECT_EQ(closestMatch("gorund", kArefs), "ground");
  // "dif" → "diff": one insertion.
  EXPECT_EQ(closestMatch("dif", kArefs), "diff");
  // An exact word is its own match (distance 0).
  EXPECT_EQ(closestMatch("other", kArefs), "other");
}

TEST(JsonClosestMatch, ReturnsEmptyForFarWords) {
  EXPECT_EQ(closestMatch("xyzzyplugh", kArefs), "");
  EXPECT_EQ(closestMatch("anything", {}), "");
}

TEST(JsonClosestMatch, AcceptsUpToThreeEditsAndNoMore) {
  // "abcd" → "abcdefg": 3 insertions (within the documented ≤ 3);
  // "abcd" → "abcdefgh": 4 insertions (too far).
  EXPECT_EQ(closestMatch("abcd", {"abcdefg"}), "abcdefg");
  EXPECT_EQ(closestMatch("abcd", {"abcdefgh"}), "");
}

// --- required keys, paths
// --------------------------------------------------------------------------

TEST(JsonObjectReader, MissingRequiredKeyNamesItsFullPath) {
  const json doc = {{"ai", {{"device", "/dev/comedi0"}}}};
  const JsonObjectReader root(doc, "");
  const InputError e =
      inputError([&] { root.object("ai").number("scan_rate_Hz", 100, 1e6, "Hz"); });
  EXPECT_EQ(e.field(), "ai.scan_rate_Hz");
  EXPECT_CONTAINS(e.detail(), "required");
}

TEST(JsonObjectReader, MissingNestedObjectNamesIt) {
  const json doc = json::object();
  const JsonObjectReader root(doc, "");
  EXPECT_EQ(inputError([&] { root.object("limits"); }).field(), "limits");
}

TEST(JsonObjectReader, ANullValueCountsAsAbsent) {
  const json doc = {{"rate", nullptr}};
  const JsonObjectReader r(doc, "ai");
  EXPECT_FALSE(r.has("rate"));
  EXPECT_EQ(inputError([&] { r.number("rate", 0, 1, "Hz"); }).field(), "ai.rate");
}

TEST(JsonObjectReader, PathsOfKeysAndArrayElements) {
  const json doc = json::object();
  const JsonObjectReader root(doc, "");
  EXPECT_EQ(root.pathOf("name"), "name");
  EXPECT_EQ(root.elementPath("channels", 2), "channels[2]");
  const JsonObjectReader nested(doc, "ai");
  EXPECT_EQ(nested.pathOf("device"), "ai.device");
  EXPECT_EQ(nested.elementPath("list", 0), "ai.list[0]");
}

TEST(JsonObjectReader, ErrorInsideAnArrayElementNamesTheElement) {
  const json doc = {{"channels", json::array({{{"range", 0}}, {{"range", 1}}, {{"range", -1}}})}};
  const JsonObjectReader root(doc, "");
  const json& channels = root.array("channels");
  ASSERT_EQ(channels.size(), 3u);
  const JsonObjectReader third(channels[2], root.elementPath("channels", 2));
  const InputError e = inputError([&] { third.integer("range", 0, 255); });
  EXPECT_EQ(e.field(), "channels[2].range");
  EXPECT_CONTAINS(e.detail(), "0 <= value <= 255");
}

TEST(JsonObjectReader, RejectsANonObject) {
  const json doc = json::array({1, 2});
  EXPECT_EQ(inputError([&] { JsonObjectReader(doc, "ai"); }).field(), "ai");
  EXPECT_EQ(inputError([&] { JsonObjectReader(doc, ""); }).field(), "(document)");
  const json root = {{"ai", 5}};
  const JsonObjectReader r(root, "");
  EXPECT_EQ(inputError([&] { r.object("ai"); }).field(), "ai");
}

// --- numbers
// ---------------------------------------------------------------------------------------

TEST(JsonObjectReader, NumberInRangeIncludingItsBounds) {
  const json doc = {{"low", 100}, {"high", 1e6}, {"mid", 2500.5}};
  const JsonObjectReader r(doc, "ai");
  EXPECT_EQ(r.number("low", 100, 1e6, "Hz"), 100.0);
  EXPECT_EQ(r.number("high", 100, 1e6, "Hz"), 1e6);
  EXPECT_EQ(r.number("mid", 100, 1e6, "Hz"), 2500.5);
}

TEST(JsonObjectReader, OutOfRangeNumberStatesTheAllowedRange) {
  const json doc = {{"scan_rate_Hz", 50}, {"pretrigger_s", -0.5}};
  const JsonObjectReader r(doc, "ai");
  const InputError low = inputError([&] { r.number("scan_rate_Hz", 100, 20000, "Hz"); });
  EXPECT_EQ(low.field(), "ai.scan_rate_Hz");
  EXPECT_CONTAINS(low.detail(), "50 is out of range");
  EXPECT_CONTAINS(low.detail(), "100 <= value <= 20000 Hz");
  const InputError negative = inputError([&] { r.number("pretrigger_s", 0.01, 10, "s"); });
  EXPECT_EQ(negative.field(), "ai.pretrigger_s");
  EXPECT_CONTAINS(negative.detail(), "-0.5 is out of range");
  EXPECT_CONTAINS(negative.detail(), "0.01 <= value <= 10 s");
}

TEST(JsonObjectReader, ValueJustAboveTheLimitIsShownDistinctFromIt) {
  // 1000000.5 > 1e6: the message must not read "1e+06 is out of range ... <= 1e+06".
  const json doc = {{"rate", 1000000.5}};
  const JsonObjectReader r(doc, "ai");
  const InputError e = inputError([&] { r.number("rate", 100, 1e6, "Hz"); });
  EXPECT_CONTAINS(e.detail(), "1000000.5 is out of range");
}

TEST(JsonObjectReader, NumberOfTheWrongType) {
  const json doc = {{"rate", "5000"}, {"flag", true}};
  const JsonObjectReader r(doc, "ai");
  const InputError text = inputError([&] { r.number("rate", 100, 1e6, "Hz"); });
  EXPECT_EQ(text.field(), "ai.rate");
  EXPECT_CONTAINS(text.detail(), "expected a number");
  EXPECT_CONTAINS(text.detail(), "\"5000\"");
  EXPECT_CONTAINS(inputError([&] { r.number("flag", 0, 1, ""); }).detail(), "expected a number");
}

TEST(JsonObjectReader, NumberDefaultWhenAbsentButValidatedWhenPresent) {
  const json doc = {{"given", 3.0}, {"bad", 99.0}};
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(r.number("absent", 0, 10, "s", 7.5), 7.5);
  EXPECT_EQ(r.number("given", 0, 10, "s", 7.5), 3.0);
  EXPECT_EQ(inputError([&] { r.number("bad", 0, 10, "s", 7.5); }).field(), "bad");
}

// --- integers
// --------------------------------------------------------------------------------------

TEST(JsonObjectReader, IntegerRejectsAFraction) {
  const json doc = {{"channel", 1.5}};
  const JsonObjectReader r(doc, "channels[0]");
  const InputError e = inputError([&] { r.integer("channel", 0, 255); });
  EXPECT_EQ(e.field(), "channels[0].channel");
  EXPECT_CONTAINS(e.detail(), "whole number");
  EXPECT_CONTAINS(e.detail(), "1.5");
}

TEST(JsonObjectReader, IntegerRangeAndType) {
  const json doc = {{"ok", 7}, {"neg", -1}, {"big", 256}, {"text", "3"}, {"whole", 4.0}};
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(r.integer("ok", 0, 255), 7);
  EXPECT_EQ(r.integer("whole", 0, 255), 4);  // 4.0 is a whole number
  const InputError neg = inputError([&] { r.integer("neg", 0, 255); });
  EXPECT_EQ(neg.field(), "neg");
  EXPECT_CONTAINS(neg.detail(), "-1 is out of range");
  EXPECT_CONTAINS(neg.detail(), "0 <= value <= 255");
  EXPECT_CONTAINS(inputError([&] { r.integer("big", 0, 255); }).detail(), "256 is out of range");
  EXPECT_CONTAINS(inputError([&] { r.integer("text", 0, 255); }).detail(), "whole number");
  EXPECT_EQ(r.integer("absent", 0, 255, 42), 42);
  EXPECT_EQ(r.integer("ok", 0, 255, 42), 7);
}

TEST(JsonObjectReader, IntegerKeepsEveryDigitBeyondDoublePrecision) {
  // 2^53 + 1 = 9007199254740993 has no double: a conversion through double would give 2^53.
  const std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
  const std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  const json doc = {{"pos", std::uint64_t{9007199254740993u}},
                    {"neg", std::int64_t{-9007199254740993}},
                    {"max", kMax},
                    {"over", std::uint64_t{9223372036854775808u}}};  // 2^63 = kMax + 1
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(r.integer("pos", kMin, kMax), std::int64_t{9007199254740993});
  EXPECT_EQ(r.integer("neg", kMin, kMax), std::int64_t{-9007199254740993});
  EXPECT_EQ(r.integer("max", kMin, kMax), kMax);
  // 2^63 does not fit an int64 and is above kMax: out of range, not wrapped to kMin.
  EXPECT_CONTAINS(inputError([&] { r.integer("over", kMin, kMax); }).detail(), "out of range");
  // The limit itself is exact in the message: 2^30 = 1073741824 (not "1.07374e+09").
  EXPECT_CONTAINS(inputError([&] { r.integer("pos", 0, std::int64_t{1} << 30); }).detail(),
                  "0 <= value <= 1073741824");
}

// --- booleans and text
// -----------------------------------------------------------------------------

TEST(JsonObjectReader, BooleanAndText) {
  const json doc = {{"invert", true}, {"serial", "P1-21794"}, {"yes", "true"}, {"num", 1}};
  const JsonObjectReader r(doc, "sensors[0]");
  EXPECT_TRUE(r.boolean("invert"));
  EXPECT_FALSE(r.boolean("absent", false));
  EXPECT_TRUE(r.boolean("absent", true));
  EXPECT_EQ(r.text("serial"), "P1-21794");
  EXPECT_EQ(r.text("model", "unknown"), "unknown");
  const InputError b = inputError([&] { r.boolean("yes"); });
  EXPECT_EQ(b.field(), "sensors[0].yes");
  EXPECT_CONTAINS(b.detail(), "true or false");
  const InputError t = inputError([&] { r.text("num"); });
  EXPECT_EQ(t.field(), "sensors[0].num");
  EXPECT_CONTAINS(t.detail(), "expected a string");
}

// --- choices
// ---------------------------------------------------------------------------------------

TEST(JsonObjectReader, ChoiceReturnsTheIndex) {
  const json doc = {{"aref", "diff"}};
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(r.choice("aref", kArefs), 2u);
  EXPECT_EQ(r.choice("absent", kArefs, 3), 3u);
}

TEST(JsonObjectReader, ChoiceRejectsAnUnknownWordAndSuggestsTheNearest) {
  const json doc = {{"aref", "gorund"}};
  const JsonObjectReader r(doc, "channels[1]");
  const InputError e = inputError([&] { r.choice("aref", kArefs); });
  EXPECT_EQ(e.field(), "channels[1].aref");
  EXPECT_CONTAINS(e.detail(), "\"gorund\" is not allowed");
  EXPECT_CONTAINS(e.detail(), "\"ground\", \"common\", \"diff\", \"other\"");
  EXPECT_CONTAINS(e.hint(), "did you mean \"ground\"?");
}

TEST(JsonObjectReader, ChoiceWithoutANearWordGivesNoSuggestion) {
  const json doc = {{"aref", "floating-shield"}};
  const JsonObjectReader r(doc, "");
  const InputError e = inputError([&] { r.choice("aref", kArefs); });
  EXPECT_EQ(e.field(), "aref");
  EXPECT_EQ(e.hint(), "");
}

TEST(JsonObjectReader, ChoiceRejectsANonString) {
  // The number 0 is not the word "0", nor an index.
  const json doc = {{"aref", 0}};
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(inputError([&] { r.choice("aref", {"0", "1"}); }).field(), "aref");
}

// --- arrays, raw
// -----------------------------------------------------------------------------------

TEST(JsonObjectReader, ArrayMustBeAnArrayAndNotEmptyUnlessAllowed) {
  const json doc = {{"empty", json::array()}, {"obj", json::object()}, {"two", {1, 2}}};
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(r.array("two").size(), 2u);
  EXPECT_TRUE(r.array("empty", true).empty());
  const InputError empty = inputError([&] { r.array("empty"); });
  EXPECT_EQ(empty.field(), "empty");
  EXPECT_CONTAINS(empty.detail(), "must not be empty");
  EXPECT_CONTAINS(inputError([&] { r.array("obj"); }).detail(), "expected an array");
}

TEST(JsonObjectReader, RawReturnsTheValueAsItIs) {
  const json doc = {{"sim", {{"seed", 1}}}};
  const JsonObjectReader r(doc, "");
  EXPECT_EQ(r.raw("sim"), json({{"seed", 1}}));
  EXPECT_EQ(inputError([&] { r.raw("absent"); }).field(), "absent");
}

// --- finish
// ----------------------------------------------------------------------------------------

TEST(JsonObjectReader, FinishRejectsAnUnknownKeyWithDidYouMean) {
  const json doc = {{"scan_rate_Hz", 5000}, {"pretriger_s", 0.1}};
  const JsonObjectReader r(doc, "ai", "see the rig-file keys");
  r.number("scan_rate_Hz", 100, 1e6, "Hz");
  r.number("pretrigger_s", 0.01, 10, "s", 0.1);  // absent: known, default taken
  const InputError e = inputError([&] { r.finish(); });
  EXPECT_EQ(e.field(), "ai.pretriger_s");
  EXPECT_CONTAINS(e.detail(), "unknown key");
  EXPECT_EQ(e.hint(), "did you mean 'ai.pretrigger_s'?");
}

TEST(JsonObjectReader, FinishGivesTheHintWhenNoKnownKeyIsNear) {
  const json doc = {{"device", "sim"}, {"colour", "blue"}};
  const JsonObjectReader r(doc, "ai", "see the rig-file keys");
  r.text("device");
  const InputError e = inputError([&] { r.finish(); });
  EXPECT_EQ(e.field(), "ai.colour");
  EXPECT_EQ(e.hint(), "see the rig-file keys");
}

TEST(JsonObjectReader, FinishAcceptsWhenEveryKeyWasRead) {
  const json doc = {{"device", "sim"}, {"subdevice", 1}};
  const JsonObjectReader r(doc, "ai");
  r.text("device");
  EXPECT_TRUE(r.has("subdevice"));  // asking counts as knowing the key
  EXPECT_NO_THROW(r.finish());
}

TEST(JsonObjectReader, FinishAtTheRootUsesTheBareKey) {
  const json doc = {{"name", "x"}, {"nmae", "y"}};
  const JsonObjectReader r(doc, "");
  r.text("name");
  const InputError e = inputError([&] { r.finish(); });
  EXPECT_EQ(e.field(), "nmae");
  EXPECT_EQ(e.hint(), "did you mean 'name'?");
}

}  // namespace
}  // namespace ats
