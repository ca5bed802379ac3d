#include "nbv_test/run_nbv.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace nbv::test {
namespace {

/// The child's side: stdin from /dev/null, stdout and stderr to the files, then exec.
[[noreturn]] void execNbv(std::vector<std::string> argv_s, const std::string& out_path,
                          const std::string& err_path, std::vector<std::string> env_s) {
  const int fi = ::open("/dev/null", O_RDONLY);
  const int fo = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int fe = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fi < 0 || fo < 0 || fe < 0) ::_exit(126);
  ::dup2(fi, 0);
  ::dup2(fo, 1);
  ::dup2(fe, 2);
  std::vector<char*> argv, envp;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  ::execve(argv[0], argv.data(), envp.data());
  ::_exit(127);
}

/// The environment, with quarantine_size_mb=0 added to ASAN_OPTIONS when asked.
std::vector<std::string> childEnvironment(bool no_asan_quarantine) {
  std::vector<std::string> env_s;
  std::string asan = "ASAN_OPTIONS=";
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    if (kv.rfind("ASAN_OPTIONS=", 0) == 0)
      asan = kv + ":";
    else
      env_s.push_back(kv);
  }
  if (no_asan_quarantine) asan += "quarantine_size_mb=0:";
  if (asan != "ASAN_OPTIONS=") env_s.push_back(asan.substr(0, asan.size() - 1));
  return env_s;
}

std::vector<std::string> withBinary(const std::vector<std::string>& args) {
  std::vector<std::string> argv{NBV_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

}  // namespace

std::vector<std::string> splitWords(const std::string& line) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (char c : line) {
    if (quote) {
      if (c == quote)
        quote = 0;
      else
        word += c;
    } else if (c == '\'' || c == '"') {
      quote = c;
      in_word = true;
    } else if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

CommandResult runNbv(const std::vector<std::string>& args, const std::filesystem::path& dir,
                     bool no_asan_quarantine) {
  static int counter = 0;
  const int n = counter++;
  const std::string out_path = (dir / ("cmd" + std::to_string(n) + ".stdout")).string();
  const std::string err_path = (dir / ("cmd" + std::to_string(n) + ".stderr")).string();
  CommandResult r;
  const std::vector<std::string> argv = withBinary(args);
  for (const auto& a : argv) r.command += (r.command.empty() ? "" : " ") + a;
  const std::vector<std::string> env = childEnvironment(no_asan_quarantine);
  const pid_t pid = ::fork();
  if (pid == 0) execNbv(argv, out_path, err_path, env);
  if (pid < 0) {
    r.err = "fork failed";
    return r;
  }
  int status = 0;
  struct rusage ru {};
  if (::wait4(pid, &status, 0, &ru) == pid) {
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.max_rss_kb = ru.ru_maxrss;
  }
  r.out = readText(out_path);
  r.err = readText(err_path);
  return r;
}

CommandResult runNbv(const std::string& command_line, const TempDir& dir) {
  return runNbv(splitWords(command_line), dir.path());
}

pid_t spawnNbv(const std::vector<std::string>& args, const TempDir& dir) {
  const std::vector<std::string> argv = withBinary(args);
  const std::vector<std::string> env = childEnvironment(false);
  const pid_t pid = ::fork();
  if (pid == 0) execNbv(argv, dir / "bg_stdout.txt", dir / "bg_stderr.txt", env);
  return pid;
}

}  // namespace nbv::test
