#pragma once
// Runs the real `boodle` CLI from integration tests.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace boodle::testing {

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

/// Runs the shell command `command`, capturing stdout and (through a file in `scratch`) stderr.
inline CliRun run_shell(const std::string& command, const std::filesystem::path& scratch) {
  const auto err_file = scratch / "stderr.txt";
  const std::string cmd = command + " 2>" + err_file.string();
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream e(err_file);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  return r;
}

/// Runs `boodle ARGS`, capturing stdout and (through a file in `scratch`) stderr.
inline CliRun boodle_cli(const std::string& args, const std::filesystem::path& scratch) {
  return run_shell(std::string(BOODLE_CLI) + " " + args, scratch);
}

}  // namespace boodle::testing
