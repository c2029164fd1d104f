#pragma once
/// Error types that map onto the program's documented exit codes.
#include <stdexcept>
#include <string>

namespace lamina {

/// Exit codes of the `lamina` command (docs/case-format.md lists them).
enum class ExitCode : int {
  success = 0,
  failure = 1,     ///< an internal error (a bug): please report it
  bad_input = 2,   ///< the case file or the command line is wrong
  unstable = 3,    ///< the run went unstable and was stopped
  io_failure = 4,  ///< an output could not be written
};

/// A problem with user input: the message names the file, key and expectation.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The simulation blew up: the message names the particle, quantity and time.
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output file or folder could not be written.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lamina
