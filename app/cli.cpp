// nbv's command line: the subcommands on one CLI11 app, and the report of a usage error. Built
// into the nbv_cli library with the commands, so a test can build and parse the command line
// without running a command (tests/app/test_option_ranges.cpp).
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

namespace nbv::app {

std::string dataDir() {
  if (const char* env = std::getenv("NBV_DATA"); env && *env) return env;
  // Relative to the executable: <prefix>/bin/nbv -> <prefix>/share/nbv (in the build tree, a link
  // to the source tree's data/ at the same place).
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return (std::filesystem::path("..") / NBV_DATA_RELDIR).string();
  return (exe.parent_path() / NBV_DATA_RELDIR).lexically_normal().string();
}

namespace {

/// The subcommand given on the command line (the top-level app when none was recognized).
const CLI::App* givenCommand(const CLI::App& app) {
  const auto given = app.get_subcommands();
  return given.empty() ? &app : given.front();
}

std::string commandPath(const CLI::App& app, const CLI::App* cmd) {
  return cmd == &app ? std::string("nbv") : "nbv " + cmd->get_name();
}

std::string commandNames(const CLI::App& app) {
  std::string names;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + s->get_name();
  return names;
}

void printUsage(const CLI::App& app, const CLI::App* cmd, std::ostream& err) {
  const std::string path = commandPath(app, cmd);
  err << CLI::Formatter().make_usage(cmd, path) << "Run '" << path << " --help' for the options.\n";
}

std::string unknownArgument(const std::string& arg) {
  return (arg.size() > 1 && arg[0] == '-' ? "unknown option '" : "unexpected argument '") + arg +
         "'";
}

/// One line naming what was wrong: CLI11's message, made specific where it is not.
std::string describe(const CLI::ParseError& e, const CLI::App& app, const CLI::App* cmd,
                     const std::vector<std::string>& args) {
  const std::string what = e.what();
  if (cmd == &app) {  // no known command: name the word given instead, if any
    for (const std::string& a : args) {
      if (a.empty() || a == "--help" || a == "-h" || a == "--version") continue;
      if (a[0] != '-') return "unknown command '" + a + "' (commands: " + commandNames(app) + ")";
      return unknownArgument(a);
    }
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::RequiredError))
      return "a command is required (one of: " + commandNames(app) + ")";
  }
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::ExtrasError)) {
    // "The following argument(s) was/were not expected: c b a" (CLI11 lists them last first).
    const auto colon = what.find(": ");
    if (colon != std::string::npos) {
      std::istringstream words(what.substr(colon + 2));
      std::vector<std::string> extras{std::istream_iterator<std::string>(words), {}};
      if (!extras.empty()) {
        std::string line = unknownArgument(extras.back());
        if (extras.size() > 1) line += " (and " + std::to_string(extras.size() - 1) + " more)";
        return line;
      }
    }
  }
  return what;
}

}  // namespace

void addCommands(CLI::App& app, int* exit_code) {
  app.description("nbv: next-best-view control of a stereo camera for target localization");
  app.set_version_flag("--version", std::string("nbv ") + NBV_VERSION);
  app.require_subcommand(1);
  addSimulateCommand(app, exit_code);
  addSceneCommand(app, exit_code);
  addRenderCommand(app, exit_code);
  addRunCommand(app, exit_code);
  addReplayCommand(app, exit_code);
  addCalibrateCommand(app, exit_code);
  addRenderBoardCommand(app, exit_code);
  addRigCommand(app, exit_code);
  addVideoCommand(app, exit_code);
  addDetectorNoiseCommand(app, exit_code);
  addStudyCommand(app, exit_code);
  addDetectCommand(app, exit_code);
  addBagCommand(app, exit_code);
  // One rule for every command: an option or argument given an empty value ('') is a usage
  // error naming it, never taken as "not given" (flags take no value and are not concerned).
  static const CLI::Validator kNonEmptyValue(
      [](std::string& value) {
        return value.empty() ? std::string("an empty value (give one, or leave the option out)")
                             : std::string();
      },
      "");
  // ... and a value longer than any path (PATH_MAX) is refused as such: a 100 KB --methods or
  // --pose was echoed whole in its message, a 100 KB --out failed only when written.
  static const CLI::Validator kBoundedValue(
      [](std::string& value) {
        return value.size() > kMaxValueBytes
                   ? "a value of " + std::to_string(value.size()) + " bytes; nbv takes at most " +
                         std::to_string(kMaxValueBytes) + " (the longest path)"
                   : std::string();
      },
      "");
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    for (CLI::Option* opt : sub->get_options())
      if (opt->get_type_size() != 0 && opt->get_name() != "--help")
        opt->check(kNonEmptyValue)->check(kBoundedValue);
}

namespace {
/// `message` with every long word of the command line in it shortened to its start and its
/// length: a value of 100 KB is named, not echoed whole.
std::string abbreviateValues(std::string message, const std::vector<std::string>& args) {
  constexpr std::size_t kShown = 48;
  for (const std::string& a : args) {
    if (a.size() <= 2 * kShown) continue;
    const std::string shortened =
        a.substr(0, kShown) + "... (" + std::to_string(a.size()) + " bytes)";
    for (std::size_t at = message.find(a); at != std::string::npos;
         at = message.find(a, at + shortened.size()))
      message.replace(at, a.size(), shortened);
  }
  return message;
}
}  // namespace

int reportUsageError(const CLI::ParseError& e, const CLI::App& app,
                     const std::vector<std::string>& args, std::ostream& err) {
  const CLI::App* cmd = givenCommand(app);
  err << commandPath(app, cmd) << ": error: " << abbreviateValues(describe(e, app, cmd, args), args)
      << "\n";
  printUsage(app, cmd, err);
  return 2;
}

void printCommandUsage(const CLI::App& app) {
  printUsage(app, givenCommand(app), std::cerr);
}

}  // namespace nbv::app
