// Issue 21, defects #25 and #26 for every option at once: every option of every nbv subcommand that
// takes a number shows its range in --help, its default lies inside it, and a value outside it or
// not a number is a usage error (exit code 2) whose message names the option as the user typed
// it. The options are found by walking nbv's own command line (addCommands, the CLI11 app the
// executable parses), so an option added later without a range fails here. Only the parse runs:
// every command line ends with --help, which CLI11 handles after converting and checking the
// values and before any command runs. One process, well under a second. A value inside the range
// must parse, as a control.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"

namespace {

/// nbv's command line. (Its commands' callbacks hold the values the options write: they stay.)
struct Cli {
  CLI::App app;
  int exit_code = 0;
  Cli() { nbv::app::addCommands(app, &exit_code); }
  std::vector<CLI::App*> commands() {
    return app.get_subcommands([](CLI::App*) { return true; });
  }
};

/// The option's value type as CLI11 names it (the type name up to the first ':').
std::string baseType(const CLI::Option* o) {
  const std::string t = o->get_type_name();
  return t.substr(0, t.find(':'));
}

/// Options that take a number: an INT, UINT or FLOAT value (flags take none).
bool takesNumber(const CLI::Option* o) {
  const std::string t = baseType(o);
  return o->get_type_size() > 0 && (t == "INT" || t == "UINT" || t == "FLOAT" || t == "NUMBER");
}

/// The range the option shows (inRange, inIntRange: "in [lo, hi]" or "in (lo, hi]").
struct Range {
  bool lo_open = false;
  long double lo = 0, hi = 0;
};
std::optional<Range> shownRange(const std::string& type_name) {
  for (const char* open : {"in [", "in ("}) {
    const auto at = type_name.find(open);
    if (at == std::string::npos) continue;
    const auto lo = at + 4;
    const auto comma = type_name.find(", ", lo);
    const auto close = type_name.find(']', lo);
    if (comma == std::string::npos || close == std::string::npos || comma > close) continue;
    Range r;
    r.lo_open = open[3] == '(';
    try {
      r.lo = std::stold(type_name.substr(lo, comma - lo));
      r.hi = std::stold(type_name.substr(comma + 2, close - comma - 2));
    } catch (const std::exception&) {
      continue;
    }
    return r;
  }
  return std::nullopt;
}

/// The names a user can type for the option: --long and -s (the positional name if it has none).
std::vector<std::string> typedNames(const CLI::Option* o) {
  std::vector<std::string> names;
  for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
  for (const std::string& s : o->get_snames()) names.push_back("-" + s);
  return names;
}

std::string numberText(long double v, bool integer) {
  char buf[64];
  std::snprintf(buf, sizeof buf, integer ? "%.0Lf" : "%.17Lg", v);
  return buf;
}

/// Values every numeric option must refuse: not numbers, absurd, and just outside its range.
std::vector<std::string> badValues(const CLI::Option* o, const Range& r) {
  const bool integer = baseType(o) != "FLOAT";
  std::vector<std::string> values{"abc",
                                  "nan",
                                  "1e300",
                                  "-1e300",
                                  numberText(r.lo_open ? r.lo : r.lo - 1, integer),
                                  numberText(r.hi + 1, integer)};
  // CLI11 reads an integer with base detection ("010" is 8): a leading zero is refused.
  if (integer && r.hi >= 10) values.push_back("010");
  return values;
}

std::string firstLine(const std::string& s) {
  return s.substr(0, s.find('\n'));
}

TEST(OptionRanges, EveryNumericOptionShowsItsRangeInHelpWithItsDefaultInside) {
  Cli cli;
  int numeric = 0;
  for (CLI::App* sub : cli.commands()) {
    const std::string help = sub->help();
    for (const CLI::Option* o : sub->get_options()) {
      if (!takesNumber(o)) continue;
      ++numeric;
      const std::string where = "nbv " + sub->get_name() + " " + o->get_name();
      const auto range = shownRange(o->get_type_name());
      EXPECT_TRUE(range) << where << ": no range in its type '" << o->get_type_name() << "'";
      // --help shows it on the option's line.
      bool shown = false;
      std::istringstream lines(help);
      for (std::string line; std::getline(lines, line);)
        if (line.find(o->get_name() + " ") != std::string::npos &&
            line.find(o->get_type_name()) != std::string::npos)
          shown = true;
      EXPECT_TRUE(shown) << where << ": --help does not show '" << o->get_type_name() << "':\n"
                         << help;
      const std::string d = o->get_default_str();
      if (!range || d.empty()) continue;
      const long double v = std::stold(d);
      EXPECT_TRUE((range->lo_open ? v > range->lo : v >= range->lo) && v <= range->hi)
          << where << ": the default " << d << " is outside " << o->get_type_name();
    }
  }
  EXPECT_GT(numeric, 0);
}

TEST(OptionRanges, ValuesOutsideTheRangeOrNotNumbersExit2NamingTheOptionAsTyped) {
  Cli all;
  for (CLI::App* sub : all.commands()) {
    for (const CLI::Option* o : sub->get_options()) {
      if (!takesNumber(o)) continue;
      const auto range = shownRange(o->get_type_name());
      if (!range) continue;  // reported by the test above
      Cli cli;               // one per option: CLI11 clears its results before each parse
      std::vector<std::string> names = typedNames(o);
      const bool positional = names.empty();
      if (positional) names.push_back(o->get_name());
      for (const std::string& name : names) {
        for (const std::string& value : badValues(o, *range)) {
          // --name value, and --name=value for a long name. (An option whose value may be left
          // out, --dump-frames, takes a separate word only when no positional wants it: its
          // value is given as --name=value.)
          std::vector<std::vector<std::string>> forms;
          if (positional)
            forms.push_back({sub->get_name(), value});
          else if (o->get_expected_min() > 0)
            forms.push_back({sub->get_name(), name, value});
          if (name.rfind("--", 0) == 0) forms.push_back({sub->get_name(), name + "=" + value});
          for (const std::vector<std::string>& args : forms) {
            std::string line;
            for (const std::string& a : args) line += (line.empty() ? "" : " ") + a;
            try {
              cli.app.parse(line + " --help", false);  // --help: never runs the command
              ADD_FAILURE() << "nbv " << line << ": parsed without error";
            } catch (const CLI::CallForHelp&) {
              ADD_FAILURE() << "nbv " << line << ": accepted";
            } catch (const CLI::ParseError& e) {
              std::ostringstream err;
              EXPECT_EQ(nbv::app::reportUsageError(e, cli.app, args, err), 2) << line;
              // The first line is the error; the usage after it lists options of its own.
              const std::string message = firstLine(err.str());
              EXPECT_NE(message.find(positional ? value : name), std::string::npos)
                  << "nbv " << line << ": " << err.str();
              EXPECT_NE(message.find(value), std::string::npos)
                  << "nbv " << line << ": " << err.str();
            }
          }
        }
        // The control, after those failures on the same app: a value inside the range passes
        // the checks (CLI11 then handles --help).
        const bool integer = baseType(o) != "FLOAT";
        const std::string inside = numberText(range->lo_open ? range->hi : range->lo, integer);
        const std::string line =
            sub->get_name() + " " + (positional ? inside : name + "=" + inside) + " --help";
        try {
          cli.app.parse(line, false);
          ADD_FAILURE() << "nbv " << line << ": no --help";
        } catch (const CLI::CallForHelp&) {
        } catch (const CLI::ParseError& e) {
          ADD_FAILURE() << "nbv " << line << ": " << e.what();
        }
      }
    }
  }
}

// Issue 32: one rule for every command. Every option of every command that takes a value refuses
// an empty one (exit 2 naming the option as typed) instead of taking it as "not given"; flags
// take no value. Walks nbv's own command line like the tests above.
TEST(OptionRanges, EveryOptionWithAValueRefusesAnEmptyOneNamingIt) {
  Cli all;
  int checked = 0;
  for (CLI::App* sub : all.commands()) {
    for (const CLI::Option* o : sub->get_options()) {
      // Flags take no value; an option whose value may be left out (--dump-frames) takes an
      // empty word as "left out", which is what it means there.
      if (o->get_type_size() == 0 || o->get_expected_min() == 0 || o->get_name() == "--help")
        continue;
      const std::vector<std::string> names = typedNames(o);
      for (const std::string& name : names) {
        if (name.rfind("--", 0) != 0) continue;
        Cli cli;
        const std::string line = sub->get_name() + " " + name + " '' --help";
        // The words as given (no shell splitting, which would drop the empty one); CLI11 takes
        // them last first.
        std::vector<std::string> words{"--help", "", name, sub->get_name()};
        try {
          cli.app.parse(words);
          ADD_FAILURE() << "nbv " << line << ": parsed without error";
        } catch (const CLI::CallForHelp&) {
          ADD_FAILURE() << "nbv " << line << ": an empty value accepted";
        } catch (const CLI::ParseError& e) {
          std::ostringstream err;
          EXPECT_EQ(nbv::app::reportUsageError(e, cli.app, {sub->get_name(), name + "="}, err), 2)
              << line;
          // One of its names (an alias such as --objective is reported as --method).
          const std::string message = firstLine(err.str());
          EXPECT_TRUE(std::any_of(
              names.begin(), names.end(),
              [&](const std::string& n) { return message.find(n + ":") != std::string::npos; }))
              << "nbv " << line << ": " << err.str();
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 100) << "the walk found the options";
}

// Issue 32, text options' bounds: every option and argument that takes a value, text ones
// included (--methods, --pose, --family, paths, SEQ), refuses a value longer than any path
// (kMaxValueBytes) as a usage error naming it, at parse time, whatever it would have done with it
// (echo it whole in a message, fail when writing it); the message gives its length, not the
// value. Numeric options refuse it as not a number, with the same shortened value.
TEST(OptionRanges, EveryOptionWithAValueRefusesOneLongerThanAnyPathNamingIt) {
  Cli all;
  int checked = 0;
  const std::string too_long(nbv::app::kMaxValueBytes + 1, 'a');
  for (CLI::App* sub : all.commands()) {
    for (const CLI::Option* o : sub->get_options()) {
      // Flags take no value; --dump-frames's may be left out (the empty-value walk's rule).
      if (o->get_type_size() == 0 || o->get_expected_min() == 0 || o->get_name() == "--help")
        continue;
      std::vector<std::string> names = typedNames(o);
      const bool positional = names.empty();
      if (positional) names.push_back(o->get_name());
      for (const std::string& name : names) {
        if (!positional && name.rfind("--", 0) != 0) continue;
        Cli cli;
        // The words as given, last first (CLI11's order); a positional takes the bare value.
        std::vector<std::string> words{"--help", too_long};
        if (!positional) words.push_back(name);
        words.push_back(sub->get_name());
        const std::string line = sub->get_name() + " " + (positional ? "" : name + " ") + "a*" +
                                 std::to_string(too_long.size()) + " --help";
        try {
          cli.app.parse(words);
          ADD_FAILURE() << "nbv " << line << ": parsed without error";
        } catch (const CLI::CallForHelp&) {
          ADD_FAILURE() << "nbv " << line << ": a value of " << too_long.size()
                        << " bytes accepted";
        } catch (const CLI::ParseError& e) {
          std::ostringstream err;
          std::vector<std::string> typed{sub->get_name()};
          if (!positional) typed.push_back(name);
          typed.push_back(too_long);
          EXPECT_EQ(nbv::app::reportUsageError(e, cli.app, typed, err), 2) << line;
          const std::string message = firstLine(err.str());
          EXPECT_NE(message.find(std::to_string(too_long.size()) + " bytes"), std::string::npos)
              << "nbv " << line << ": " << message.substr(0, 300);
          if (!positional) {
            EXPECT_TRUE(std::any_of(
                names.begin(), names.end(),
                [&](const std::string& n) { return message.find(n + ":") != std::string::npos; }))
                << "nbv " << line << ": " << message.substr(0, 300);
          }
          EXPECT_LT(message.size(), 400u) << "the value is not echoed whole";
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 100) << "the walk found the options";
}

}  // namespace
