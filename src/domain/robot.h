#pragma once
// The robot as data, as the skin is: its joints (qpos and qvel entries), its action entries and
// its cameras, named and sized as the episodes record them (docs/episode-format.md). Run folders
// record the robot they trained on, bundles the robot they serve, and every size check names it.

#include <cstdint>
#include <string>
#include <vector>

namespace craft {

/// A dataset folder's recovery trajectory for its robot (runtime/recovery.h): `craft export`
/// bundles it when given no other, and `craft generate` writes the simulator's there.
inline constexpr const char* kDatasetRecoveryFile = "recovery.json";

/// One camera of the robot: its frames are [H, W, 3] RGB.
struct RobotCamera {
  std::string name;
  int64_t height = 0;  ///< px, as recorded
  int64_t width = 0;
  template <class V>
  void fields(V& v) {
    v("name", name);
    v("height", height);
    v("width", width);
  }
  void validate(const std::string& source = "") const;
  /// "cam_high 480x640".
  std::string text() const;
  bool operator==(const RobotCamera& o) const {
    return name == o.name && height == o.height && width == o.width;
  }
  bool operator!=(const RobotCamera& o) const { return !(*this == o); }
};

struct RobotDescription {
  std::vector<std::string> joint_names;   ///< [D] qpos and qvel entries, in order
  std::vector<std::string> action_names;  ///< [A] action entries, in order
  std::vector<RobotCamera> cameras;       ///< in name order (as an episode's image group)

  /// How run folders and bundle manifests record it (core/config.h).
  template <class V>
  void fields(V& v) {
    v("joint_names", joint_names);
    v("action_names", action_names);
    v("cameras", cameras);
  }
  /// Error "<source>: robot.<field>: expected ..., found ..." for empty or repeated names and
  /// camera sizes below 1 px.
  void validate(const std::string& source = "") const;

  int64_t joints() const { return static_cast<int64_t>(joint_names.size()); }
  int64_t action_dim() const { return static_cast<int64_t>(action_names.size()); }
  std::vector<std::string> camera_names() const;
  /// The camera named `name`; nullptr when the robot has none of that name.
  const RobotCamera* camera(const std::string& name) const;
  /// "7 joints (j1, j2, ..., gripper), 7 actions (the joints); cameras wrist 480x640".
  std::string text() const;
  /// The same joints, commands and camera names (a camera's frame size may differ between
  /// recordings: the policy resizes every frame): what makes a dataset one robot's.
  bool same_robot(const RobotDescription& o) const {
    return joint_names == o.joint_names && action_names == o.action_names &&
           camera_names() == o.camera_names();
  }
  bool operator==(const RobotDescription& o) const {
    return joint_names == o.joint_names && action_names == o.action_names && cameras == o.cameras;
  }
  bool operator!=(const RobotDescription& o) const { return !(*this == o); }
};

/// What one command entry did in recorded episodes: the range of its commands and of its
/// joint's qpos (when it has one), and its largest change between consecutive commands (the
/// first command of an episode counts from the recorded pose). Run folders record these, and
/// export derives default safety limits from them.
struct CommandRange {
  std::string name;
  double lower = 0.0;
  double upper = 0.0;
  double max_step = 0.0;
  template <class V>
  void fields(V& v) {
    v("name", name);
    v("lower", lower);
    v("upper", upper);
    v("max_step", max_step);
  }
};

/// `into` widened to cover `more` as well, entry by entry (an empty `into` takes `more`).
/// Error when the two name other entries.
void widen_command_ranges(std::vector<CommandRange>& into, const std::vector<CommandRange>& more);

/// The paper's robot: two 7-DoF arms with grippers, in ALOHA order (left_j1 ... left_j7,
/// left_gripper, right_j1 ... right_gripper), as the unscrew simulator names them. Its
/// episodes from before joints were named read with these names.
const std::vector<std::string>& paper_robot_joint_names();

/// "<prefix>_0", "<prefix>_1", ...: the names of entries a file does not name.
std::vector<std::string> default_names(int64_t count, const std::string& prefix);

/// The action names of a file that names `action_dim` entries `given` (empty: none) beside
/// `joint_names`: given as they are; else the joint names when there are as many actions as
/// joints (joint targets in joint order, as ACT/ALOHA), else action_0, action_1, ...
std::vector<std::string> resolved_action_names(const std::vector<std::string>& given,
                                               int64_t action_dim,
                                               const std::vector<std::string>& joint_names);

/// "j1, j2, j3, j4, j5, j6, gripper", shortened to the first and last three beyond 8 names.
std::string names_text(const std::vector<std::string>& names);

/// Each of `wanted` in `names`: their indices. Error "<source>: <field>: expected names of
/// <whose> (<names>), found '<name>'" for the first one missing.
std::vector<int64_t> indices_of_names(const std::vector<std::string>& wanted,
                                      const std::vector<std::string>& names,
                                      const std::string& source, const std::string& field,
                                      const std::string& whose);

}  // namespace craft
