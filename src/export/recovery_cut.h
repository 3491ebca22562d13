#pragma once
// `craft recovery`: a recovery trajectory (runtime/recovery.h) cut from a recorded episode of
// the user's robot, e.g. the retreat at the end of a good demonstration.

#include <string>
#include <vector>

#include "datasets/episode.h"
#include "runtime/recovery.h"

namespace craft::exporting {

struct RecoveryCut {
  std::string episode;              ///< the episode file
  double from_s = 0.0;              ///< the first step at or after this time (the episode's clock)
  double to_s = 0.0;                ///< the last step at or before this time
  std::vector<std::string> joints;  ///< action entries to replay, by name; empty = all of them
};

/// The recorded commands (/action) of the steps in [from_s, to_s] for the named entries, one
/// waypoint per control step. Error naming the file and the option for a time range outside
/// the episode or holding fewer than 2 steps, and for a name that is no action entry of it.
runtime::RecoveryTrajectory cut_recovery(const RecoveryCut& cut);

}  // namespace craft::exporting
