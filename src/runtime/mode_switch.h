#pragma once
// The hierarchical mode switch of CACT (paper Sec. 2.5, steps 5-6): the policy runs while the
// confirmed affordance is no-contact or success; a confirmed failure hands control to the
// recovery replay (raise the driver arm to the safe pose); the arm then holds until the
// operator or the plant signals that the driver's torque was reset; then the policy resumes
// with its chunk queue, temporal ensemble and the affordance filter cleared.

#include <cstdint>
#include <string>

#include "core/config.h"
#include "craft/runtime.h"

namespace craft::runtime {

// The field-table to_json (core/config.h), found by argument-dependent lookup for this
// namespace's structs.
using craft::to_json;

struct ModeSwitchConfig {
  bool recovery_enabled = true;  ///< false: failures are reported but the policy keeps driving
  /// Steps after a resume during which failure cannot re-trigger recovery, so the estimator's
  /// window refills with post-reset samples first.
  int64_t resume_grace_steps = 0;
  template <class V>
  void fields(V& v) {
    v("recovery_enabled", recovery_enabled);
    v("resume_grace_steps", resume_grace_steps);
  }
  void validate(const std::string& source = "") const;
};

/// What changed at this step; the caller acts on the edges.
struct ModeTransition {
  Mode mode = Mode::kPolicy;
  bool entered_recovery = false;  ///< start the recovery replay from the current command
  bool resumed = false;           ///< reset the policy's queue/ensemble and the affordance filter
};

class ModeSwitch {
 public:
  explicit ModeSwitch(ModeSwitchConfig config = {});
  void reset();
  /// confirmed_affordance: the filtered z (domain/episode.h Affordance values);
  /// recovery_done: the replay has reached its last waypoint; torque_reset: the operator's or
  /// plant's signal, read only while awaiting it; sensors_healthy: false while a tactile fault
  /// lasts, when a failure does not start a recovery (the estimate is not to be trusted).
  ModeTransition update(int confirmed_affordance, bool recovery_done, bool torque_reset,
                        bool sensors_healthy = true);
  Mode mode() const { return mode_; }
  int64_t recoveries() const { return recoveries_; }
  const ModeSwitchConfig& config() const { return config_; }

 private:
  ModeSwitchConfig config_;
  Mode mode_ = Mode::kPolicy;
  int64_t recoveries_ = 0;
  int64_t grace_left_ = 0;
};

}  // namespace craft::runtime
