#include "ddrive/robot/robot_auth.h"

#include <algorithm>

namespace ddrive::robot {
namespace {
constexpr std::size_t kMaxBudgets = 100000;  // addresses tracked before full budgets are forgotten
}

std::string_view policy_name(AuthPolicy policy) {
  return policy == AuthPolicy::kRequired ? "required" : "off";
}

std::string_view refusal_name(AuthRefusal refusal) {
  switch (refusal) {
    case AuthRefusal::kNoAnswer:
      return "no_answer";
    case AuthRefusal::kNoKey:
      return "no_key";
    case AuthRefusal::kWrongAnswer:
      return "wrong_answer";
    case AuthRefusal::kRateLimited:
      return "rate_limited";
  }
  return "unknown";
}

void RobotAuth::set_policy(std::string_view transport, AuthPolicy policy) {
  std::lock_guard lock(mutex_);
  (transport == "serial" ? serial_ : tcp_) = policy;
}

AuthPolicy RobotAuth::policy(std::string_view transport) const {
  std::lock_guard lock(mutex_);
  return transport == "serial" ? serial_ : tcp_;
}

void RobotAuth::set_failure_limit(double failures_per_minute) {
  std::lock_guard lock(mutex_);
  failures_per_minute_ = std::max(0.0, failures_per_minute);
  budgets_.clear();
}

void RobotAuth::set_key(const std::string& robot_id, Bytes key) {
  std::lock_guard lock(mutex_);
  keys_[robot_id] = std::move(key);
}

bool RobotAuth::remove_key(std::string_view robot_id) {
  std::lock_guard lock(mutex_);
  const auto it = keys_.find(robot_id);
  if (it == keys_.end()) return false;
  keys_.erase(it);
  return true;
}

bool RobotAuth::has_key(std::string_view robot_id) const {
  std::lock_guard lock(mutex_);
  return keys_.find(robot_id) != keys_.end();
}

AuthVerdict RobotAuth::check(const api::HelloMessage& hello, std::string_view nonce,
                             std::string_view transport) const {
  std::lock_guard lock(mutex_);
  const auto key = keys_.find(hello.robot_id);
  if (!hello.auth) {
    const AuthPolicy policy = transport == "serial" ? serial_ : tcp_;
    if (policy == AuthPolicy::kRequired || key != keys_.end()) {
      return {AuthRefusal::kNoAnswer, false};
    }
    return {std::nullopt, false};
  }
  if (key == keys_.end()) return {AuthRefusal::kNoKey, false};
  if (!answer_matches(key->second, nonce, hello.robot_id, *hello.auth)) {
    return {AuthRefusal::kWrongAnswer, false};
  }
  return {std::nullopt, true};
}

void RobotAuth::refill(Budget& budget, Clock::time_point now) const {
  const double elapsed = std::chrono::duration<double>(now - budget.last).count();  // [s]
  budget.tokens =
      std::min(failures_per_minute_, budget.tokens + elapsed * failures_per_minute_ / 60.0);
  budget.last = now;
}

bool RobotAuth::limited(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  if (failures_per_minute_ <= 0.0) return false;
  const auto it = budgets_.find(address);
  if (it == budgets_.end()) return false;
  refill(it->second, now);
  return it->second.tokens < 1.0;
}

bool RobotAuth::refuse(const std::string& address, AuthRefusal refusal, Clock::time_point now) {
  refused_[static_cast<std::size_t>(refusal)].fetch_add(1, std::memory_order_relaxed);
  if (refusal == AuthRefusal::kRateLimited) return false;
  std::lock_guard lock(mutex_);
  if (failures_per_minute_ <= 0.0) return false;
  if (budgets_.size() >= kMaxBudgets) {
    // A scan from many addresses must not grow the table without bound: forget the ones that
    // have refilled (they would start full again anyway).
    std::erase_if(budgets_, [&](const auto& item) {
      Budget budget = item.second;
      refill(budget, now);
      return budget.tokens >= failures_per_minute_;
    });
  }
  auto [it, inserted] = budgets_.try_emplace(address, Budget{failures_per_minute_, now});
  Budget& budget = it->second;
  refill(budget, now);
  const bool had_budget = budget.tokens >= 1.0;
  budget.tokens = std::max(0.0, budget.tokens - 1.0);
  return had_budget && budget.tokens < 1.0;
}

std::uint64_t RobotAuth::refused(AuthRefusal refusal) const {
  return refused_[static_cast<std::size_t>(refusal)].load(std::memory_order_relaxed);
}

std::uint64_t RobotAuth::refused_total() const {
  std::uint64_t total = 0;
  for (const auto& count : refused_) total += count.load(std::memory_order_relaxed);
  return total;
}

std::string peer_address(std::string_view transport, std::string_view peer) {
  if (transport != "tcp") return std::string(peer);
  const auto colon = peer.rfind(':');
  return std::string(colon == std::string_view::npos ? peer : peer.substr(0, colon));
}

}  // namespace ddrive::robot
