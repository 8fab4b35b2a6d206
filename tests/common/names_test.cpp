// common/names.hpp (one name table per enum) and the CLI helpers built on it
// (common/cli.hpp addChoice, addChoices, addOnOff).
#include <array>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/cli.hpp"
#include "common/names.hpp"

namespace quatfeat {
namespace {

enum class Colour { kRed, kGreen, kBlue };
constexpr std::array<EnumName<Colour>, 3> kColours{{
    {Colour::kRed, "red"},
    {Colour::kGreen, "green"},
    {Colour::kBlue, "blue"},
}};
const char* toString(Colour c) { return nameOf(kColours, c); }
Colour parseColour(const std::string& s) { return valueNamed(kColours, s, "colour"); }

TEST(CommonNames, EveryValueRoundTripsThroughItsName) {
  for (const Colour c : {Colour::kRed, Colour::kGreen, Colour::kBlue}) {
    EXPECT_EQ(parseColour(toString(c)), c);
  }
  EXPECT_EQ(namesOf(kColours), (std::vector<std::string>{"red", "green", "blue"}));
  EXPECT_EQ(allowedNames(kColours), "red, green or blue");
}

TEST(CommonNames, AnUnknownNameIsRefusedWithTheAllowedOnes) {
  try {
    parseColour("Red");  // names are exact
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "unknown colour 'Red' (red, green or blue)");
  }
  EXPECT_THROW(nameOf(kColours, static_cast<Colour>(7)), std::invalid_argument);
}

struct Parsed {
  std::optional<int> code;
  std::string out, err;
};

Parsed parseWith(CLI::App& app, const std::vector<std::string>& args) {
  std::ostringstream out, err;
  Parsed p;
  p.code = apps::parseArguments(app, args, out, err);
  p.out = out.str();
  p.err = err.str();
  return p;
}

TEST(CommonCli, ChoicesAndOnOffStoreTypedValues) {
  Colour colour = Colour::kGreen;
  std::vector<Colour> colours = {Colour::kRed};
  bool flag = true;
  CLI::App app("test", "test-app");
  apps::addChoice(app, "--colour", &colour, namesOf(kColours), parseColour, toString, "a colour");
  apps::addChoices(app, "--colours", &colours, namesOf(kColours), parseColour, toString, "colours");
  apps::addOnOff(app, "--flag", &flag, "on or off");
  const Parsed p =
      parseWith(app, {"--colour", "blue", "--colours", "green", "red", "--flag", "off"});
  EXPECT_FALSE(p.code.has_value()) << p.err;
  EXPECT_EQ(colour, Colour::kBlue);
  EXPECT_EQ(colours, (std::vector<Colour>{Colour::kGreen, Colour::kRed}));
  EXPECT_FALSE(flag);
}

TEST(CommonCli, DefaultsAreShownByNameAndKeptWhenNotGiven) {
  Colour colour = Colour::kGreen;
  std::vector<Colour> colours = {Colour::kRed, Colour::kBlue};
  bool flag = false;
  CLI::App app("test", "test-app");
  apps::addChoice(app, "--colour", &colour, namesOf(kColours), parseColour, toString, "a colour");
  apps::addChoices(app, "--colours", &colours, namesOf(kColours), parseColour, toString, "colours");
  apps::addOnOff(app, "--flag", &flag, "on or off");
  const std::string help = app.help();
  EXPECT_NE(help.find("=green"), std::string::npos) << help;
  EXPECT_NE(help.find("=red blue"), std::string::npos) << help;
  EXPECT_NE(help.find("=off"), std::string::npos) << help;
  const Parsed p = parseWith(app, {});
  EXPECT_FALSE(p.code.has_value()) << p.err;
  EXPECT_EQ(colour, Colour::kGreen);
  EXPECT_EQ(colours, (std::vector<Colour>{Colour::kRed, Colour::kBlue}));
  EXPECT_FALSE(flag);
}

TEST(CommonCli, AnUnknownChoiceIsExit2NamingTheFlag) {
  Colour colour = Colour::kGreen;
  bool flag = true;
  CLI::App app("test", "test-app");
  apps::addChoice(app, "--colour", &colour, namesOf(kColours), parseColour, toString, "a colour");
  apps::addOnOff(app, "--flag", &flag, "on or off");
  Parsed p = parseWith(app, {"--colour", "purple"});
  EXPECT_EQ(p.code, apps::kExitBadInput);
  EXPECT_NE(p.err.find("--colour: purple"), std::string::npos) << p.err;
  EXPECT_EQ(colour, Colour::kGreen);
  CLI::App app2("test", "test-app");
  apps::addOnOff(app2, "--flag", &flag, "on or off");
  p = parseWith(app2, {"--flag", "yes"});
  EXPECT_EQ(p.code, apps::kExitBadInput);
  EXPECT_NE(p.err.find("--flag: yes"), std::string::npos) << p.err;
  EXPECT_TRUE(flag);
}

}  // namespace
}  // namespace quatfeat
