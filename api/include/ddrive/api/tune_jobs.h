// Tunes in the background with their progress: what a dashboard's progress bar and
// convergence plot poll (POST /api/v1/tune/jobs, GET and DELETE /api/v1/tune/jobs/{id}).
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>

#include "ddrive/api/tune.h"

namespace ddrive::api {

class TuneJobs {
 public:
  // At most `max_running` tunes run at once, each on a thread of its own that first calls
  // `thread_setup` (the server lowers its priority there); the newest `max_kept` are kept.
  explicit TuneJobs(std::size_t max_running = 1, std::size_t max_kept = 8,
                    std::function<void()> thread_setup = {});
  // Cancels every job and waits for their threads.
  ~TuneJobs();
  TuneJobs(const TuneJobs&) = delete;
  TuneJobs& operator=(const TuneJobs&) = delete;

  // Starts a tune; returns the job's document ({"id", "state": "running", "done": 0, "total"}).
  // @throws ApiError 429 when max_running tunes are running already.
  nlohmann::json start(TuneSpec spec);

  // {"id", "state": "running" | "done" | "cancelled", "done", "total", "best", "trace"}: done
  // is the evaluations so far, total the budget's, best the best score so far (null before
  // the first), trace the entries after the first `since`; with "result" (run_tune) once done.
  // @throws ApiError 404 for an unknown id.
  nlohmann::json get(std::string_view id, std::size_t since = 0) const;

  // Stops the job before its next evaluation and forgets it.
  // @throws ApiError 404 for an unknown id.
  void remove(std::string_view id);

 private:
  struct Job;
  nlohmann::json describe(const Job& job, std::size_t since) const;

  std::size_t max_running_;
  std::size_t max_kept_;
  std::function<void()> thread_setup_;
  mutable std::mutex mutex_;
  std::list<std::shared_ptr<Job>> jobs_;     // oldest first
  std::list<std::shared_ptr<Job>> retired_;  // removed, their threads not joined yet
};

}  // namespace ddrive::api
