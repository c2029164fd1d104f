// The fuzz corpus as a user meets it (fuzz/corpus, docs/testing.md): every
// broken case makes `lamina check` exit 2 (not a signal, not a hang) with the
// text its first line expects ("# expect: <text>") in the message, and every
// valid case passes the check.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path corpus = fs::path(LAMINA_SOURCE_DIR) / "fuzz" / "corpus";

struct Outcome {
  bool timed_out = false;
  int signal = 0;      ///< the signal that ended it, 0 when it exited
  int code = -1;       ///< exit code when it exited
  std::string errors;  ///< its standard error (standard output is dropped)
};

/// `lamina check <file>`, killed after `limit`.
Outcome check(const fs::path& file, std::chrono::seconds limit) {
  Outcome out;
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return out;
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    dup2(pipe_fds[1], STDERR_FILENO);
    close(pipe_fds[0]);
    execl(LAMINA_BINARY, LAMINA_BINARY, "check", file.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(pipe_fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + limit;
  std::array<char, 4096> buffer{};
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      out.timed_out = true;
      kill(pid, SIGKILL);
      break;
    }
    pollfd p{pipe_fds[0], POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
    const ssize_t n = read(pipe_fds[0], buffer.data(), buffer.size());
    if (n <= 0) break;  // closed: the process is done
    out.errors.append(buffer.data(), static_cast<std::size_t>(n));
  }
  close(pipe_fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) out.signal = WTERMSIG(status);
  if (WIFEXITED(status)) out.code = WEXITSTATUS(status);
  return out;
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// Generous: each check takes well under a second; sanitizer builds are slower.
constexpr std::chrono::seconds limit{60};

TEST(CaseCorpusTest, EveryBrokenCaseExitsTwoWithItsExpectedMessage) {
  const auto files = files_in(corpus / "broken");
  ASSERT_GE(files.size(), 15u);
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    std::string first;
    std::getline(in, first);
    const std::string tag = "# expect: ";
    ASSERT_EQ(first.rfind(tag, 0), 0u) << file << " does not start with \"" << tag << "<text>\"";
    const std::string expected = first.substr(tag.size());
    ASSERT_FALSE(expected.empty()) << file;

    const Outcome r = check(file, limit);
    EXPECT_FALSE(r.timed_out) << file << " hung";
    EXPECT_EQ(r.signal, 0) << file << " died of signal " << r.signal << "\n" << r.errors;
    EXPECT_EQ(r.code, 2) << file << "\n" << r.errors;
    EXPECT_NE(r.errors.find(expected), std::string::npos)
        << file << ": expected \"" << expected << "\" in\n"
        << r.errors;
    EXPECT_EQ(r.errors.rfind("error: " + file.string() + ": ", 0), 0u)
        << file << ": the message names the file\n"
        << r.errors;
  }
}

TEST(CaseCorpusTest, EveryValidCasePassesTheCheck) {
  const auto files = files_in(corpus / "valid");
  ASSERT_GE(files.size(), 3u);
  for (const auto& file : files) {
    const Outcome r = check(file, limit);
    EXPECT_FALSE(r.timed_out) << file << " hung";
    EXPECT_EQ(r.signal, 0) << file << " died of signal " << r.signal;
    EXPECT_EQ(r.code, 0) << file << "\n" << r.errors;
  }
}

}  // namespace
