#pragma once
/// Output finished on a thread of its own, one job at a time, so that the
/// slow and CPU-free part of a frame (its flush, fsync and rename) overlaps
/// the steps that follow instead of holding them up (docs/performance.md).
/// The caller writes the frame from the particles itself (run/particle_frames.hpp,
/// write_particle_frame) and hands over a job that owns what it needs: the
/// uncommitted file, never references into the particles. Call wait() before
/// writing the next frame, so that one frame at a time is in flight (two
/// AtomicFiles for one path may not be open at once) and the last one's
/// error surfaces first: wait() rethrows the error that job raised, if any.
/// wait() also before anything that must see the files on disk (a
/// checkpoint, the summary, the end of a run).
#include <exception>
#include <functional>
#include <memory>
#include <thread>
#include <utility>

#include "lamina/io/atomic_file.hpp"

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
  /// submit() a job that commits `file` (fsync and rename) and then runs
  /// `then`, if given (e.g. listing the frame in a .pvd): the file, written
  /// in the caller's thread, is owned by the job from here on.
  void submit_commit(AtomicFile file, std::function<void()> then = {}) {
    // shared: std::function wants a copyable job, and the file is move-only.
    auto owned = std::make_shared<AtomicFile>(std::move(file));
    submit([owned, then = std::move(then)] {
      owned->commit();
      if (then) then();
    });
  }
  /// Wait for the job in flight, if any, and rethrow the error it raised.
  void wait();

 private:
  std::thread thread_;
  std::exception_ptr error_;
};

}  // namespace lamina
