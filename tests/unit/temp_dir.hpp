#pragma once
/// A fresh, empty folder for one test: <tmp>/lamina_<suite>_<name>_<pid>,
/// emptied if an earlier run left it behind.
#include <filesystem>
#include <string>

#include <unistd.h>

namespace lamina::testing {

inline std::filesystem::path temp_dir(const std::string& suite, const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() /
      ("lamina_" + suite + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace lamina::testing
