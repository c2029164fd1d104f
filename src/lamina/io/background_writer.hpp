#pragma once
/// Output written on a thread of its own, one job at a time, so that a
/// frame's write and fsync overlap the steps that follow it instead of
/// holding them up (docs/performance.md). The caller hands over a job that
/// owns its data (a snapshot of the fields, not references into the
/// particles). Call wait() before taking the next snapshot, so that at most
/// one is held besides the particles (submit() waits for the job before as
/// well, but its argument, the snapshot, is built before it is called);
/// wait() rethrows the error that job raised, if any. wait() also before
/// anything that must see the files on disk (a checkpoint, the summary, the
/// end of a run).
#include <exception>
#include <functional>
#include <thread>

namespace lamina {

class BackgroundWriter {
 public:
  BackgroundWriter() = default;
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;
  /// Waits for the job in flight; an error it raised that no wait() collected
  /// is dropped here (a destructor may not throw): call wait() first.
  ~BackgroundWriter();

  /// Wait for the previous job (rethrowing its error), then start `job`.
  void submit(std::function<void()> job);
  /// Wait for the job in flight, if any, and rethrow the error it raised.
  void wait();

 private:
  std::thread thread_;
  std::exception_ptr error_;
};

}  // namespace lamina
