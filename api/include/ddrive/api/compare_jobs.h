// Scorecard runs in the background with their progress: what a dashboard's progress bar
// polls (POST /api/v1/compare/jobs, GET and DELETE /api/v1/compare/jobs/{id}).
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

#include "ddrive/api/scorecard.h"

namespace ddrive::api {

class CompareJobs {
 public:
  // At most `max_running` jobs run at once, each on a thread of its own that first calls
  // `thread_setup` (the server lowers its priority there); the newest `max_kept` are kept.
  explicit CompareJobs(std::size_t max_running = 2, std::size_t max_kept = 16,
                       std::function<void()> thread_setup = {});
  // Cancels every job and waits for their threads.
  ~CompareJobs();
  CompareJobs(const CompareJobs&) = delete;
  CompareJobs& operator=(const CompareJobs&) = delete;

  // Starts a run of the suite; returns the job's document ({"id", "state": "running",
  // "done": 0, "total"}).
  // @throws ApiError 429 when max_running jobs are running already.
  nlohmann::json start(Suite suite);

  // {"id", "state": "running" | "done" | "cancelled", "done", "total"}, with "result"
  // (scorecard_to_json) once done.
  // @throws ApiError 404 for an unknown id.
  nlohmann::json get(std::string_view id) const;

  // Stops the job before its next run and forgets it.
  // @throws ApiError 404 for an unknown id.
  void remove(std::string_view id);

 private:
  struct Job;
  nlohmann::json describe(const Job& job) const;

  std::size_t max_running_;
  std::size_t max_kept_;
  std::function<void()> thread_setup_;
  mutable std::mutex mutex_;
  std::list<std::shared_ptr<Job>> jobs_;     // oldest first
  std::list<std::shared_ptr<Job>> retired_;  // removed, their threads not joined yet
};

}  // namespace ddrive::api
