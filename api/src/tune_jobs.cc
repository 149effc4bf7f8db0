#include "ddrive/api/tune_jobs.h"

#include <algorithm>
#include <cstdio>
#include <random>

#include "ddrive/api/problem.h"

namespace ddrive::api {

struct TuneJobs::Job {
  std::string id;
  TuneSpec spec;
  std::atomic<bool> cancel{false};
  std::atomic<bool> finished{false};
  mutable std::mutex mutex;  // guards trace and result
  nlohmann::json trace = nlohmann::json::array();
  std::optional<nlohmann::json> result;
  std::thread thread;
};

namespace {

std::string fresh_id() {
  static std::mutex mutex;
  static std::mt19937_64 random{std::random_device{}()};
  std::lock_guard lock(mutex);
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(random()));
  return text;
}

}  // namespace

TuneJobs::TuneJobs(std::size_t max_running, std::size_t max_kept,
                   std::function<void()> thread_setup)
    : max_running_(max_running), max_kept_(max_kept), thread_setup_(std::move(thread_setup)) {}

TuneJobs::~TuneJobs() {
  std::list<std::shared_ptr<Job>> jobs;
  {
    std::lock_guard lock(mutex_);
    jobs.swap(jobs_);
    jobs.splice(jobs.end(), retired_);
  }
  for (const auto& job : jobs) job->cancel = true;
  for (const auto& job : jobs) {
    if (job->thread.joinable()) job->thread.join();
  }
}

nlohmann::json TuneJobs::describe(const Job& job, std::size_t since) const {
  const bool finished = job.finished.load();
  const char* state = !finished ? "running" : job.cancel.load() ? "cancelled" : "done";
  nlohmann::json out{
      {"id", job.id}, {"state", state}, {"total", job.spec.search.budget.evaluations}};
  std::lock_guard lock(job.mutex);
  out["done"] = job.trace.size();
  out["best"] = job.trace.empty() ? nlohmann::json(nullptr) : job.trace.back()["best"];
  nlohmann::json trace = nlohmann::json::array();
  for (std::size_t i = since; i < job.trace.size(); ++i) trace.push_back(job.trace[i]);
  out["trace"] = std::move(trace);
  if (finished && !job.cancel.load() && job.result) out["result"] = *job.result;
  return out;
}

nlohmann::json TuneJobs::start(TuneSpec spec) {
  std::shared_ptr<Job> job = std::make_shared<Job>();
  job->id = fresh_id();
  job->spec = std::move(spec);
  std::list<std::shared_ptr<Job>> dropped;
  {
    std::lock_guard lock(mutex_);
    const auto running = std::count_if(jobs_.begin(), jobs_.end(),
                                       [](const auto& j) { return !j->finished.load(); });
    if (static_cast<std::size_t>(running) >= max_running_) {
      ApiError error(429, "at most " + std::to_string(max_running_) +
                              " tunes run at once: wait for one to finish");
      error.retry_after = 5;
      throw error;
    }
    // Threads of removed jobs that have ended are joined here, and finished jobs past the
    // cap go, the oldest first.
    for (auto it = retired_.begin(); it != retired_.end();) {
      if ((*it)->finished.load()) {
        dropped.push_back(*it);
        it = retired_.erase(it);
      } else {
        ++it;
      }
    }
    while (jobs_.size() >= max_kept_) {
      auto oldest = std::find_if(jobs_.begin(), jobs_.end(),
                                 [](const auto& j) { return j->finished.load(); });
      if (oldest == jobs_.end()) break;
      dropped.push_back(*oldest);
      jobs_.erase(oldest);
    }
    jobs_.push_back(job);
    job->thread = std::thread([job, setup = thread_setup_] {
      if (setup) setup();
      nlohmann::json result = run_tune(
          job->spec,
          [&job](const TraceEntry& entry) {
            nlohmann::json item = trace_entry_to_json(entry);
            std::lock_guard trace_lock(job->mutex);
            job->trace.push_back(std::move(item));
          },
          &job->cancel);
      if (!job->cancel.load()) {
        std::lock_guard result_lock(job->mutex);
        job->result = std::move(result);
      }
      job->finished = true;
    });
  }
  for (const auto& old : dropped) {
    if (old->thread.joinable()) old->thread.join();
  }
  return describe(*job, 0);
}

nlohmann::json TuneJobs::get(std::string_view id, std::size_t since) const {
  std::lock_guard lock(mutex_);
  for (const auto& job : jobs_) {
    if (job->id == id) return describe(*job, since);
  }
  throw ApiError(404, "no such tune job");
}

void TuneJobs::remove(std::string_view id) {
  std::lock_guard lock(mutex_);
  const auto it =
      std::find_if(jobs_.begin(), jobs_.end(), [&](const auto& j) { return j->id == id; });
  if (it == jobs_.end()) throw ApiError(404, "no such tune job");
  // Its thread stops before its next evaluation; it is joined later, not in this request.
  (*it)->cancel = true;
  retired_.splice(retired_.end(), jobs_, it);
}

}  // namespace ddrive::api
