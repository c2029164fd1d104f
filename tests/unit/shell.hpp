#pragma once
/// Run a shell command for a test and keep what it printed (stdout and
/// stderr together) and its exit code (-1 when it did not exit normally).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace lamina::testing {

struct ShellResult {
  int code = -1;
  std::string output;  ///< stdout and stderr together
};

inline ShellResult shell(const std::string& command) {
  ShellResult r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace lamina::testing
