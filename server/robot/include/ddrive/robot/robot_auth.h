// Who may drive as a robot: the enrolled keys, the policy per transport, the verdict on a HELLO
// and the limit on failed answers per address. Thread-safe.
//
// The rules (api/robot-protocol.md, "Authentication"):
//   - a HELLO with AUTH is admitted only if its id has a key and the answer is right for the
//     nonce of its own connection (so a HELLO captured on another connection is refused);
//   - a HELLO without AUTH is admitted only if the policy of its transport is `off` and its id
//     has no key: an enrolled id always needs its key;
//   - an address that gave `failures_per_minute` wrong answers is refused at once, without a
//     challenge, until its budget refills (token bucket: that many per minute).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "ddrive/api/robot_protocol.h"
#include "ddrive/robot/challenge.h"

namespace ddrive::robot {

enum class AuthPolicy { kOff, kRequired };
std::string_view policy_name(AuthPolicy policy);

enum class AuthRefusal {
  kNoAnswer,     // no AUTH, where the policy or the id's key needs one
  kNoKey,        // AUTH for an id that has no key
  kWrongAnswer,  // the answer is wrong (another key, another nonce) or malformed
  kRateLimited,  // the address gave too many wrong answers lately
};
inline constexpr std::size_t kAuthRefusalKinds = 4;
std::string_view refusal_name(AuthRefusal refusal);

struct AuthVerdict {
  std::optional<AuthRefusal> refusal;  // admitted when empty
  bool authenticated = false;          // admitted on a checked answer
};

class RobotAuth {
 public:
  using Clock = std::chrono::steady_clock;

  // `off` for every transport, 10 failures per minute.
  RobotAuth() = default;

  void set_policy(std::string_view transport, AuthPolicy policy);
  AuthPolicy policy(std::string_view transport) const;
  // 0 turns the limit off.
  void set_failure_limit(double failures_per_minute);

  // Keys, by robot id.
  void set_key(const std::string& robot_id, Bytes key);
  bool remove_key(std::string_view robot_id);
  bool has_key(std::string_view robot_id) const;

  // The verdict on a HELLO that came in answer to `nonce` over `transport`.
  AuthVerdict check(const api::HelloMessage& hello, std::string_view nonce,
                    std::string_view transport) const;

  // Whether `address` is refused at once for its failures.
  bool limited(const std::string& address, Clock::time_point now = Clock::now());
  // Counts a refusal; a failed answer (anything but kRateLimited) also spends the address's
  // budget. True when that failure used the budget up (the address is limited from now on).
  bool refuse(const std::string& address, AuthRefusal refusal,
              Clock::time_point now = Clock::now());

  std::uint64_t refused(AuthRefusal refusal) const;
  std::uint64_t refused_total() const;

 private:
  struct Budget {
    double tokens = 0.0;  // [failures] left
    Clock::time_point last;
  };
  void refill(Budget& budget, Clock::time_point now) const;

  mutable std::mutex mutex_;
  AuthPolicy tcp_ = AuthPolicy::kOff;
  AuthPolicy serial_ = AuthPolicy::kOff;
  std::map<std::string, Bytes, std::less<>> keys_;
  double failures_per_minute_ = 10.0;
  std::unordered_map<std::string, Budget> budgets_;
  std::array<std::atomic<std::uint64_t>, kAuthRefusalKinds> refused_{};
};

// The address a link's failures are counted against: the IP of a TCP peer ("10.0.0.7" of
// "10.0.0.7:51234"), the device of a serial link.
std::string peer_address(std::string_view transport, std::string_view peer);

}  // namespace ddrive::robot
