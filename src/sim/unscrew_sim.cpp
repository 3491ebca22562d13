#include "sim/unscrew_sim.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <mutex>
#include <random>

#include "core/error.h"
#include "sim/mujoco_renderer.h"
#include "sim/tactile_model.h"

namespace craft::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSeatLateral_m = 0.0015;   // bit tip within the recess
constexpr double kSeatAxialMin_m = -0.003;  // tip below the head top (soft-contact penetration)
constexpr double kSeatAxialMax_m = 0.0015;
constexpr double kSeatCosTilt = 0.985;  // within ~10 deg of the screw axis
constexpr int kRecessWalls = 8;         // screw_recess_0 ... _7 in the scene
// Collision bit that only the bit's contype has (assets/unscrew.xml), so walls with it as their
// conaffinity touch the bit and nothing else (the right fingers share the bit's other bits).
constexpr int kBitOnlyCollisionBit = 8;
constexpr double kSettle_s = 0.15;      // grip settles before t = 0
constexpr double kLeftGrip_m = 0.0125;  // left fingers squeeze the 16 mm-radius handle
constexpr double kRightOpen_m = 0.03;
constexpr double kScrewSeatZ_m = 0.05;  // head underside on the fixture top
constexpr double kTrayInner_m = 0.034;
constexpr double kSkateConfirm_s = 0.2;  // a skate this long is a failure (docs/simulator.md)

std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}

int require_id(const mjModel* m, int type, const char* name, const std::string& file) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw Error(file + ": the scene has no " + std::string(name));
  return id;
}

std::array<double, 4> quat_mul(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

std::array<double, 4> yaw_quat(double angle) {
  return {std::cos(0.5 * angle), 0.0, 0.0, std::sin(0.5 * angle)};
}

Pose pose_from(const mjtNum* pos, const mjtNum* mat) {
  Pose p;
  for (int i = 0; i < 3; ++i) p.pos[i] = pos[i];
  for (int i = 0; i < 9; ++i) p.rot[i] = mat[i];
  return p;
}

/// The affordance of one physics step, from the driver's mechanical state (docs/simulator.md,
/// "Labels"). Failure means what the paper means: the driver runs against the seized screw but
/// its torque limit is below the breakaway torque, so the clutch ratchets and the screw cannot
/// turn. The torque ramp and cam-outs are labelled by where they lead rather than by whether the
/// screw moved during that millisecond, so a sufficient setting never reads as failure while the
/// motor winds up to breakaway or the bit briefly rides out of the recess. A skating bit (the
/// motor running against the head off the seat, the screw in its thread) is a drive that does
/// not progress and needs the same recovery: failure once it has lasted kSkateConfirm_s, and
/// then from its start (SimTruth::relabel_failure_steps), so that the moment a bit takes to
/// slide into the recess on arrival is not.
Affordance substep_affordance(const DriverModel& driver) {
  const DriverState& ds = driver.state();
  if (ds.clutch == ClutchState::kSkating) {
    return ds.skating_s >= kSkateConfirm_s ? Affordance::kFailure : Affordance::kNoContact;
  }
  if (!driver.engaged()) return Affordance::kNoContact;
  const DriverParams& p = driver.params();
  const bool can_break_away = std::min(p.clutch_nm, p.stall_nm) >= p.breakaway_nm;
  switch (ds.clutch) {
    case ClutchState::kSlipping:
      return Affordance::kFailure;
    case ClutchState::kWindup:
    case ClutchState::kCamOut:
      return ds.loose || can_break_away ? Affordance::kSuccess : Affordance::kFailure;
    default:  // driving, or running free once the screw is out of the thread
      return Affordance::kSuccess;
  }
}

}  // namespace

const char* torque_condition_name(TorqueCondition condition) {
  return condition == TorqueCondition::kSufficient ? "sufficient" : "insufficient";
}

TorqueCondition parse_torque_condition(const std::string& text, const std::string& what) {
  if (text == "sufficient") return TorqueCondition::kSufficient;
  if (text == "insufficient") return TorqueCondition::kInsufficient;
  throw OptionError(what, "expected sufficient or insufficient, found \"" + text + "\"");
}

uint64_t derive_seed(uint64_t base_seed, uint64_t index) {
  uint64_t z = base_seed + 0x9E3779B97F4A7C15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

const std::vector<std::string>& UnscrewSim::action_names() {
  return paper_robot_joint_names();
}

struct UnscrewSim::Impl {
  std::string file;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  mjData* ik = nullptr;
  std::unique_ptr<MujocoRenderer> renderer;
  std::vector<int> camera_ids;

  std::array<int, kActionDim> qpos_adr{};  // ALOHA order; grippers = finger a
  std::array<int, kActionDim> dof_adr{};
  std::array<int, 2> finger_b_qpos{};
  std::array<std::array<int, kArmJoints>, 2> arm_dofs{};
  std::array<std::array<int, kArmJoints>, 2> arm_qpos{};
  std::array<std::array<double, 2>, kArmJoints * 2> joint_range{};
  std::vector<int> comp_dofs;  // gravity-compensated dofs (arms and fingers)
  int screw_body = -1, fixture_body = -1, screw_qpos = -1, screw_dof = -1;
  int thread_eq = -1, thread_stop = -1;
  int pad_geom[2] = {-1, -1};
  int handle_geom = -1, bit_geom = -1, head_geom = -1;
  std::vector<int> recess_geoms;  // the head recess walls, part of the head for the seat
  int tcp_site[2] = {-1, -1};
  int head_site = -1, tray_site = -1;
  std::vector<int> friction_geoms;
  std::vector<int> tinted_mats;

  // Nominal values restored at every reset.
  std::array<double, 3> fixture_pos0{};
  std::array<double, 4> fixture_quat0{};
  std::vector<double> friction0;
  std::vector<float> mat_rgba0;
  std::vector<float> light_diffuse0;

  Action home{};
  std::unique_ptr<DriverModel> driver;
  std::unique_ptr<TactileModel> tactile;
  std::mt19937_64 rng;
  bool release_applied = false;

  ~Impl() {
    renderer.reset();
    if (ik) mj_deleteData(ik);
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }

  /// Looks up the arms' joints, fingers and tool sites in the loaded scene.
  void bind_arms() {
    const std::string& f = file;
    int k = 0;
    for (int arm = 0; arm < 2; ++arm) {
      const std::string side = arm == 0 ? "left" : "right";
      for (int j = 0; j < kArmJoints; ++j) {
        const int jid =
            require_id(m, mjOBJ_JOINT, (side + "_j" + std::to_string(j + 1)).c_str(), f);
        qpos_adr[k] = m->jnt_qposadr[jid];
        dof_adr[k] = m->jnt_dofadr[jid];
        arm_dofs[arm][j] = m->jnt_dofadr[jid];
        arm_qpos[arm][j] = m->jnt_qposadr[jid];
        joint_range[arm * kArmJoints + j] = {m->jnt_range[2 * jid], m->jnt_range[2 * jid + 1]};
        comp_dofs.push_back(m->jnt_dofadr[jid]);
        ++k;
      }
      const int fa = require_id(m, mjOBJ_JOINT, (side + "_finger_a").c_str(), f);
      const int fb = require_id(m, mjOBJ_JOINT, (side + "_finger_b").c_str(), f);
      qpos_adr[k] = m->jnt_qposadr[fa];
      dof_adr[k] = m->jnt_dofadr[fa];
      finger_b_qpos[arm] = m->jnt_qposadr[fb];
      comp_dofs.push_back(m->jnt_dofadr[fa]);
      comp_dofs.push_back(m->jnt_dofadr[fb]);
      ++k;
      tcp_site[arm] = require_id(m, mjOBJ_SITE, (side + "_tcp").c_str(), f);
    }
  }

  /// Looks up the screw, the fixture, the driver, the pads and the tray, and applies the scene
  /// options (recess, firm grip) to the model.
  void bind_scene(const SimConfig& config) {
    const std::string& f = file;
    screw_body = require_id(m, mjOBJ_BODY, "screw", f);
    fixture_body = require_id(m, mjOBJ_BODY, "fixture", f);
    const int screw_joint = require_id(m, mjOBJ_JOINT, "screw", f);
    screw_qpos = m->jnt_qposadr[screw_joint];
    screw_dof = m->jnt_dofadr[screw_joint];
    thread_eq = require_id(m, mjOBJ_EQUALITY, "thread", f);
    thread_stop = require_id(m, mjOBJ_GEOM, "thread_stop", f);
    pad_geom[0] = require_id(m, mjOBJ_GEOM, "left_pad_a", f);
    pad_geom[1] = require_id(m, mjOBJ_GEOM, "left_pad_b", f);
    handle_geom = require_id(m, mjOBJ_GEOM, "driver_handle", f);
    bit_geom = require_id(m, mjOBJ_GEOM, "driver_bit", f);
    head_geom = require_id(m, mjOBJ_GEOM, "screw_head", f);
    head_site = require_id(m, mjOBJ_SITE, "screw_head_top", f);
    for (int wall = 0; wall < kRecessWalls; ++wall) {
      const std::string name = "screw_recess_" + std::to_string(wall);
      const int g = require_id(m, mjOBJ_GEOM, name.c_str(), f);
      m->geom_conaffinity[g] = config.screw_recess ? kBitOnlyCollisionBit : 0;
      recess_geoms.push_back(g);
    }
    tray_site = require_id(m, mjOBJ_SITE, "tray_center", f);
    if (config.firm_grip) {
      for (const char* pad : {"right_pad_a", "right_pad_b"}) {
        const int g = require_id(m, mjOBJ_GEOM, pad, f);
        mjtNum* solimp = m->geom_solimp + mjNIMP * g;
        solimp[0] = 0.99;  // impedance at zero penetration
        solimp[1] = 0.99;  // and at the full width
        solimp[2] = 0.001;
        m->geom_solmix[g] = 100.0;
      }
    }
    for (const char* g : {"left_pad_a", "left_pad_b", "right_pad_a", "right_pad_b", "driver_bit",
                          "screw_head", "screw_shank"}) {
      friction_geoms.push_back(require_id(m, mjOBJ_GEOM, g, f));
    }
    for (const char* mat : {"table", "fixture", "tray"}) {
      tinted_mats.push_back(require_id(m, mjOBJ_MATERIAL, mat, f));
    }
  }

  /// Records the nominal values that every reset restores.
  void record_nominal() {
    for (int i = 0; i < 3; ++i) fixture_pos0[i] = m->body_pos[3 * fixture_body + i];
    for (int i = 0; i < 4; ++i) fixture_quat0[i] = m->body_quat[4 * fixture_body + i];
    for (int g : friction_geoms) friction0.push_back(m->geom_friction[3 * g]);
    for (int mat : tinted_mats) {
      for (int c = 0; c < 4; ++c) mat_rgba0.push_back(m->mat_rgba[4 * mat + c]);
    }
    light_diffuse0.assign(m->light_diffuse, m->light_diffuse + 3 * m->nlight);
  }

  void set_thread_pose(double angle, double rise) {
    mjtNum* data = m->eq_data + thread_eq * mjNEQDATA;
    data[0] = data[1] = data[2] = 0.0;  // anchor at the screw origin
    data[3] = 0.0;
    data[4] = 0.0;
    data[5] = kScrewSeatZ_m + rise;
    const auto q = yaw_quat(angle);
    for (int i = 0; i < 4; ++i) data[6 + i] = q[i];
    data[10] = 1.0;
  }

  void place_screw(double angle, double rise) {
    // World pose = fixture pose composed with the thread pose.
    const mjtNum* fp = m->body_pos + 3 * fixture_body;
    const mjtNum* fq = m->body_quat + 4 * fixture_body;
    mjtNum mat[9];
    mju_quat2Mat(mat, fq);
    const double z = kScrewSeatZ_m + rise;
    for (int i = 0; i < 3; ++i) d->qpos[screw_qpos + i] = fp[i] + mat[3 * i + 2] * z;
    const auto q = quat_mul({fq[0], fq[1], fq[2], fq[3]}, yaw_quat(angle));
    for (int i = 0; i < 4; ++i) d->qpos[screw_qpos + 3 + i] = q[i];
    for (int i = 0; i < 6; ++i) d->qvel[screw_dof + i] = 0.0;
  }

  void apply_action(const Action& a) {
    for (int arm = 0; arm < 2; ++arm) {
      for (int j = 0; j < kArmJoints; ++j) d->ctrl[arm * 9 + j] = a[arm * 8 + j];
      const double grip = std::clamp<double>(a[arm * 8 + 7], 0.0, 0.045);
      d->ctrl[arm * 9 + 7] = grip;
      d->ctrl[arm * 9 + 8] = grip;
    }
  }

  void physics_step() {
    mj_step1(m, d);
    // The arm controllers compensate gravity and Coriolis terms (as a real arm's controller does),
    // so that position targets are reached without sag.
    for (int dof : comp_dofs) d->qfrc_applied[dof] = d->qfrc_bias[dof];
    mj_step2(m, d);
  }

  bool is_bit_on_recess(const mjContact& c) const {
    if (c.geom1 != bit_geom && c.geom2 != bit_geom) return false;
    const int other = c.geom1 == bit_geom ? c.geom2 : c.geom1;
    return std::find(recess_geoms.begin(), recess_geoms.end(), other) != recess_geoms.end();
  }

  /// Contact state of the bit and the pads after a step.
  void read_contacts(bool& seated, double& axial_n, TactileDrive& drive, BitGeometry& bit) const {
    axial_n = 0.0;
    bool head_contact = false;
    drive.pads[0].clear();
    drive.pads[1].clear();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      const bool bit_head = (c.geom1 == bit_geom && c.geom2 == head_geom) ||
                            (c.geom2 == bit_geom && c.geom1 == head_geom);
      if (bit_head) {
        head_contact = true;
        axial_n += std::max<mjtNum>(0.0, f[0]);
        continue;
      }
      if (is_bit_on_recess(c)) {
        // A wall pushes along its normal (c.frame's first row); only that force's share along
        // the screw axis presses the bit into the seat.
        head_contact = true;
        const mjtNum* hm = d->site_xmat + 9 * head_site;
        const double along = c.frame[0] * hm[2] + c.frame[1] * hm[5] + c.frame[2] * hm[8];
        axial_n += std::max<mjtNum>(0.0, f[0]) * std::abs(along);
        continue;
      }
      for (int p = 0; p < 2; ++p) {
        if (c.geom1 != pad_geom[p] && c.geom2 != pad_geom[p]) continue;
        const mjtNum* gp = d->geom_xpos + 3 * pad_geom[p];
        const mjtNum* gm = d->geom_xmat + 9 * pad_geom[p];
        double local[3];
        for (int r = 0; r < 3; ++r) {
          local[r] = gm[0 + r] * (c.pos[0] - gp[0]) + gm[3 + r] * (c.pos[1] - gp[1]) +
                     gm[6 + r] * (c.pos[2] - gp[2]);
        }
        // Layout x runs along the finger (pad z), layout y across it (pad y).
        drive.pads[p].push_back(
            {local[2] * 1000.0, local[1] * 1000.0, std::max<mjtNum>(0.0, f[0])});
      }
    }
    const mjtNum* tip = d->site_xpos + 3 * tcp_site[0];
    const mjtNum* tm = d->site_xmat + 9 * tcp_site[0];
    const mjtNum* head = d->site_xpos + 3 * head_site;
    const mjtNum* hm = d->site_xmat + 9 * head_site;
    const double axis[3] = {hm[2], hm[5], hm[8]};
    const double rel[3] = {tip[0] - head[0], tip[1] - head[1], tip[2] - head[2]};
    const double along = rel[0] * axis[0] + rel[1] * axis[1] + rel[2] * axis[2];
    double lateral2 = 0.0;
    for (int i = 0; i < 3; ++i) lateral2 += std::pow(rel[i] - along * axis[i], 2);
    const double cos_tilt = -(tm[2] * axis[0] + tm[5] * axis[1] + tm[8] * axis[2]);
    seated = head_contact && std::sqrt(lateral2) < kSeatLateral_m && along > kSeatAxialMin_m &&
             along < kSeatAxialMax_m && cos_tilt > kSeatCosTilt;
    bit.head_contact = head_contact;
    bit.lateral_m = std::sqrt(lateral2);
    bit.along_m = along;
    bit.tilt_deg = std::acos(std::clamp(cos_tilt, -1.0, 1.0)) * 180.0 / M_PI;
  }
};

std::vector<std::string> unseated_reasons(const BitGeometry& bit) {
  std::vector<std::string> reasons;
  if (!bit.head_contact) reasons.emplace_back("no head contact");
  if (bit.lateral_m >= kSeatLateral_m) reasons.emplace_back("off the axis");
  if (bit.along_m >= kSeatAxialMax_m) reasons.emplace_back("above the recess");
  if (bit.along_m <= kSeatAxialMin_m) reasons.emplace_back("below the recess");
  if (std::cos(bit.tilt_deg * M_PI / 180.0) <= kSeatCosTilt) reasons.emplace_back("tilted");
  return reasons;
}

UnscrewSim::UnscrewSim(const SimConfig& config) : impl_(std::make_unique<Impl>()), config_(config) {
  config_.validate();
  Impl& s = *impl_;
  s.file = config_.scene_path();
  {
    std::lock_guard<std::mutex> lock(load_mutex());
    char error[1000] = "";
    s.m = mj_loadXML(s.file.c_str(), nullptr, error, sizeof(error));
    if (!s.m) throw Error(s.file + ": MuJoCo cannot load the scene: " + error);
  }
  mjModel* m = s.m;
  m->opt.timestep = config_.physics_timestep_s;
  s.d = mj_makeData(m);
  s.ik = mj_makeData(m);
  const std::string& f = s.file;
  if (m->nu != 18)
    throw Error(f + ": expected 18 actuators (2 x (7 joints + 2 fingers)), found " +
                std::to_string(m->nu));
  s.bind_arms();
  s.bind_scene(config_);
  s.record_nominal();

  // Home: both tools pointing down above the table, found by IK from a bent-arm seed.
  const std::array<float, kArmJoints> bent = {0.f, 0.5f, 0.f, 1.6f, 0.f, 1.04f, 0.f};
  mj_resetData(m, s.d);
  for (int arm = 0; arm < 2; ++arm) {
    for (int j = 0; j < kArmJoints; ++j) s.d->qpos[s.arm_qpos[arm][j]] = bent[j];
  }
  mj_forward(m, s.d);
  Pose left_home, right_home;
  left_home.pos = {-0.14, 0.06, 0.24};
  left_home.rot = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
  right_home.pos = {0.16, -0.02, 0.24};
  right_home.rot = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  const auto ql = solve_ik(Arm::kLeft, left_home, bent, 200);
  const auto qr = solve_ik(Arm::kRight, right_home, bent, 200);
  for (int j = 0; j < kArmJoints; ++j) {
    s.home[j] = ql[j];
    s.home[8 + j] = qr[j];
  }
  s.home[7] = static_cast<float>(kLeftGrip_m);
  s.home[15] = static_cast<float>(kRightOpen_m);

  if (config_.render) {
    for (const auto& cam : config_.cameras) {
      s.camera_ids.push_back(require_id(m, mjOBJ_CAMERA, cam.c_str(), f));
      observation_.images[cam] = NdArray<uint8_t>({config_.image_height, config_.image_width, 3});
    }
    s.renderer = std::make_unique<MujocoRenderer>(m, config_.image_width, config_.image_height);
  }
}

UnscrewSim::~UnscrewSim() = default;

double UnscrewSim::time_s() const {
  return impl_->d->time;
}
const Action& UnscrewSim::home_action() const {
  return impl_->home;
}

const Observation& UnscrewSim::reset(uint64_t seed, TorqueCondition condition) {
  Impl& s = *impl_;
  mjModel* m = s.m;
  mjData* d = s.d;
  s.rng.seed(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const auto draw = [&](const Range& r) { return r.lo + (r.hi - r.lo) * uni(s.rng); };
  const auto jitter = [&](double amount) { return 1.0 + amount * (2.0 * uni(s.rng) - 1.0); };

  EpisodeRandomization& r = randomization_;
  r = EpisodeRandomization{};
  r.seed = seed;
  r.condition = condition;
  r.breakaway_nm = draw(config_.breakaway_nm);
  r.clutch_nm =
      r.breakaway_nm * draw(condition == TorqueCondition::kSufficient ? config_.sufficient_ratio
                                                                      : config_.insufficient_ratio);
  r.running_nm = r.breakaway_nm * draw(config_.running_ratio);
  r.motor_rpm = draw(config_.motor_speed_rpm);
  r.friction_scale = draw(config_.friction_scale);
  r.screw_offset_mm = {config_.screw_jitter_mm * (2.0 * uni(s.rng) - 1.0),
                       config_.screw_jitter_mm * (2.0 * uni(s.rng) - 1.0)};
  r.screw_yaw_deg = config_.screw_yaw_jitter_deg * (2.0 * uni(s.rng) - 1.0);
  r.light_scale = jitter(config_.lighting_jitter);

  // Scene randomisation on this simulator's own model copy.
  for (int i = 0; i < 2; ++i) {
    m->body_pos[3 * s.fixture_body + i] = s.fixture_pos0[i] + 1e-3 * r.screw_offset_mm[i];
  }
  m->body_pos[3 * s.fixture_body + 2] = s.fixture_pos0[2];
  const auto q = quat_mul(s.fixture_quat0, yaw_quat(r.screw_yaw_deg * kPi / 180.0));
  for (int i = 0; i < 4; ++i) m->body_quat[4 * s.fixture_body + i] = q[i];
  for (size_t i = 0; i < s.friction_geoms.size(); ++i) {
    m->geom_friction[3 * s.friction_geoms[i]] = s.friction0[i] * r.friction_scale;
  }
  for (size_t i = 0; i < s.tinted_mats.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      m->mat_rgba[4 * s.tinted_mats[i] + c] = static_cast<float>(
          std::clamp(s.mat_rgba0[4 * i + c] * jitter(config_.texture_jitter), 0.0, 1.0));
    }
  }
  for (int i = 0; i < 3 * m->nlight; ++i) {
    m->light_diffuse[i] = static_cast<float>(s.light_diffuse0[i] * r.light_scale);
  }
  m->eq_active[s.thread_eq] = 1;
  m->geom_contype[s.thread_stop] = 0;
  m->geom_conaffinity[s.thread_stop] = 0;
  s.release_applied = false;

  mj_resetData(m, d);
  for (int arm = 0; arm < 2; ++arm) {
    for (int j = 0; j < kArmJoints; ++j) d->qpos[s.arm_qpos[arm][j]] = s.home[arm * 8 + j];
    d->qpos[s.qpos_adr[arm * 8 + 7]] = s.home[arm * 8 + 7];
    d->qpos[s.finger_b_qpos[arm]] = s.home[arm * 8 + 7];
  }
  s.set_thread_pose(0.0, 0.0);
  s.place_screw(0.0, 0.0);
  s.apply_action(s.home);
  mj_forward(m, d);
  const int settle = static_cast<int>(std::lround(kSettle_s / config_.physics_timestep_s));
  for (int i = 0; i < settle; ++i) s.physics_step();
  d->time = 0.0;

  DriverParams dp;
  dp.clutch_nm = r.clutch_nm;
  dp.breakaway_nm = r.breakaway_nm;
  dp.running_nm = r.running_nm;
  dp.stall_nm = config_.stall_torque_nm;
  dp.no_load_rad_s = r.motor_rpm * 2.0 * kPi / 60.0;
  dp.pitch_m = config_.thread_pitch_mm * 1e-3;
  dp.thread_length_m = config_.thread_length_mm * 1e-3;
  s.driver = std::make_unique<DriverModel>(dp, derive_seed(seed, 1));
  s.tactile = std::make_unique<TactileModel>(config_.tactile, derive_seed(seed, 2));
  truth_ = SimTruth{};
  step_index_ = 0;
  young_skate_steps_ = 0;

  observation_.tactile.clear();
  observation_.tactile_t.clear();
  TactileDrive drive;
  bool seated = false;
  s.read_contacts(seated, drive.bit_axial_n, drive, truth_.bit);
  drive.driver = s.driver->state();
  s.tactile->advance(-1.0, 0.0, drive, {}, observation_.tactile, observation_.tactile_t);
  truth_.bit_axial_n = drive.bit_axial_n;
  truth_.seated = seated;

  observation_.t_s = 0.0;
  for (int i = 0; i < kActionDim; ++i) {
    observation_.qpos[i] = static_cast<float>(d->qpos[s.qpos_adr[i]]);
    observation_.qvel[i] = static_cast<float>(d->qvel[s.dof_adr[i]]);
  }
  if (s.renderer) {
    for (size_t c = 0; c < s.camera_ids.size(); ++c) {
      s.renderer->render(m, d, s.camera_ids[c],
                         observation_.images[config_.cameras[c]].data.data());
    }
  }
  return observation_;
}

void UnscrewSim::set_torque_condition(TorqueCondition condition) {
  Impl& s = *impl_;
  CRAFT_DEMAND(s.driver != nullptr, "UnscrewSim::set_torque_condition before reset()");
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const Range& ratio = condition == TorqueCondition::kSufficient ? config_.sufficient_ratio
                                                                 : config_.insufficient_ratio;
  randomization_.condition = condition;
  randomization_.clutch_nm =
      randomization_.breakaway_nm * (ratio.lo + (ratio.hi - ratio.lo) * uni(s.rng));
  s.driver->set_clutch_nm(randomization_.clutch_nm);
}

const Observation& UnscrewSim::step(const Action& action) {
  Impl& s = *impl_;
  CRAFT_DEMAND(s.driver != nullptr, "UnscrewSim::step before reset()");
  mjModel* m = s.m;
  mjData* d = s.d;
  for (int i = 0; i < kActionDim; ++i) {
    if (!std::isfinite(action[i])) {
      throw Error("UnscrewSim::step: action[" + std::to_string(i) + "] (" + action_names()[i] +
                  ") is not finite");
    }
  }
  s.apply_action(action);
  observation_.tactile.clear();
  observation_.tactile_t.clear();

  const int substeps = config_.substeps();
  const double dt = config_.physics_timestep_s;
  std::array<int, kNumAffordances> votes{};
  bool skate_confirmed = false;  // a skate reached kSkateConfirm_s in this step
  TactileDrive drive;
  drive.gear_ratio = s.driver->params().gear_ratio;
  bool seated = truth_.seated;
  double axial = truth_.bit_axial_n;
  for (int k = 0; k < substeps; ++k) {
    const double t0 = d->time;
    s.driver->step(t0, dt, seated, axial);
    const DriverState& ds = s.driver->state();
    if (!ds.released) {
      s.set_thread_pose(ds.screw_angle_rad, ds.screw_rise_m);
    } else if (!s.release_applied) {
      // Out of the thread: the screw becomes a free body resting on the last thread turn.
      m->eq_active[s.thread_eq] = 0;
      m->geom_contype[s.thread_stop] = 1;
      m->geom_conaffinity[s.thread_stop] = 1;
      for (int i = 0; i < 6; ++i) d->qvel[s.screw_dof + i] = 0.0;
      s.release_applied = true;
    }
    s.physics_step();
    s.read_contacts(seated, axial, drive, truth_.bit);
    drive.bit_axial_n = axial;
    drive.driver = ds;
    s.tactile->advance(t0, d->time, drive, s.driver->take_events(), observation_.tactile,
                       observation_.tactile_t);

    const Affordance label = substep_affordance(*s.driver);
    ++votes[static_cast<int>(label)];
    if (ds.clutch == ClutchState::kSkating && ds.skating_s >= kSkateConfirm_s &&
        ds.skating_s - dt < kSkateConfirm_s) {
      skate_confirmed = true;
    }
    if (ds.clutch == ClutchState::kSlipping) truth_.clutch_slip_s += dt;
    if (ds.clutch == ClutchState::kSkating) truth_.skating_s += dt;
  }
  ++step_index_;
  const DriverState& ds = s.driver->state();
  truth_.clutch = ds.clutch;
  truth_.seated = seated;
  truth_.engaged = s.driver->engaged();
  truth_.screw_loose = ds.loose;
  truth_.screw_released = ds.released;
  truth_.screw_rise_m = ds.screw_rise_m;
  truth_.bit_axial_n = axial;
  truth_.label =
      static_cast<Affordance>(std::max_element(votes.begin(), votes.end()) - votes.begin());
  // A skate is a failure from its first step once it is known to be one: the step it turns one
  // in, and the steps before that ended in it while it was young.
  truth_.relabel_failure_steps = 0;
  if (skate_confirmed) {
    truth_.label = Affordance::kFailure;
    truth_.relabel_failure_steps = young_skate_steps_;
    young_skate_steps_ = 0;
  } else if (ds.clutch == ClutchState::kSkating && ds.skating_s < kSkateConfirm_s) {
    ++young_skate_steps_;
  } else {
    young_skate_steps_ = 0;
  }

  observation_.t_s = d->time;
  for (int i = 0; i < kActionDim; ++i) {
    observation_.qpos[i] = static_cast<float>(d->qpos[s.qpos_adr[i]]);
    observation_.qvel[i] = static_cast<float>(d->qvel[s.dof_adr[i]]);
  }
  if (s.renderer && step_index_ % config_.render_every_steps == 0) {
    for (size_t c = 0; c < s.camera_ids.size(); ++c) {
      s.renderer->render(m, d, s.camera_ids[c],
                         observation_.images[config_.cameras[c]].data.data());
    }
  }
  return observation_;
}

bool UnscrewSim::screw_out() const {
  return impl_->driver && impl_->driver->state().released;
}

bool UnscrewSim::screw_in_place() const {
  const Impl& s = *impl_;
  const mjtNum* p = s.d->xpos + 3 * s.screw_body;
  const mjtNum* c = s.d->site_xpos + 3 * s.tray_site;
  return std::abs(p[0] - c[0]) < kTrayInner_m && std::abs(p[1] - c[1]) < kTrayInner_m &&
         p[2] < c[2] + 0.04 && p[2] > c[2] - 0.01;
}

bool UnscrewSim::task_success() const {
  return screw_out() && screw_in_place();
}

Pose UnscrewSim::tcp_pose(Arm arm) const {
  const Impl& s = *impl_;
  const int site = s.tcp_site[static_cast<int>(arm)];
  return pose_from(s.d->site_xpos + 3 * site, s.d->site_xmat + 9 * site);
}

Pose UnscrewSim::screw_head_pose() const {
  const Impl& s = *impl_;
  return pose_from(s.d->site_xpos + 3 * s.head_site, s.d->site_xmat + 9 * s.head_site);
}

std::array<double, 3> UnscrewSim::tray_center() const {
  const mjtNum* c = impl_->d->site_xpos + 3 * impl_->tray_site;
  return {c[0], c[1], c[2]};
}

std::array<float, kArmJoints> UnscrewSim::solve_ik(Arm arm, const Pose& target,
                                                   const std::array<float, kArmJoints>& seed,
                                                   int iterations) const {
  const Impl& s = *impl_;
  const mjModel* m = s.m;
  mjData* ik = s.ik;
  const int a = static_cast<int>(arm);
  const int site = s.tcp_site[a];
  mju_copy(ik->qpos, s.d->qpos, m->nq);
  Eigen::Matrix<double, kArmJoints, 1> q;
  for (int j = 0; j < kArmJoints; ++j) q[j] = seed[j];
  std::vector<mjtNum> jacp(3 * m->nv), jacr(3 * m->nv);
  Eigen::Matrix<double, 6, kArmJoints> jac;
  constexpr double kDamping = 0.03;
  constexpr double kNullGain = 0.02;
  for (int it = 0; it < iterations; ++it) {
    for (int j = 0; j < kArmJoints; ++j) ik->qpos[s.arm_qpos[a][j]] = q[j];
    mj_kinematics(m, ik);
    mj_comPos(m, ik);
    mj_jacSite(m, ik, jacp.data(), jacr.data(), site);
    const mjtNum* p = ik->site_xpos + 3 * site;
    const mjtNum* r = ik->site_xmat + 9 * site;
    Eigen::Matrix<double, 6, 1> err;
    for (int i = 0; i < 3; ++i) err[i] = target.pos[i] - p[i];
    Eigen::Vector3d rot_err = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d cur(r[c], r[3 + c], r[6 + c]);
      const Eigen::Vector3d want(target.rot[c], target.rot[3 + c], target.rot[6 + c]);
      rot_err += 0.5 * cur.cross(want);
    }
    err.tail<3>() = rot_err;
    for (int row = 0; row < 3; ++row) {
      for (int j = 0; j < kArmJoints; ++j) {
        jac(row, j) = jacp[row * m->nv + s.arm_dofs[a][j]];
        jac(3 + row, j) = jacr[row * m->nv + s.arm_dofs[a][j]];
      }
    }
    const Eigen::Matrix<double, 6, 6> jjt =
        jac * jac.transpose() + kDamping * kDamping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, kArmJoints, 6> pinv = jac.transpose() * jjt.inverse();
    Eigen::Matrix<double, kArmJoints, 1> dq = pinv * err;
    Eigen::Matrix<double, kArmJoints, 1> to_home;
    for (int j = 0; j < kArmJoints; ++j) to_home[j] = s.home[a * 8 + j] - q[j];
    if (s.home[a * 8 + 1] == 0.f) to_home.setZero();  // home not known yet (computing it)
    dq += (Eigen::Matrix<double, kArmJoints, kArmJoints>::Identity() - pinv * jac) *
          (kNullGain * to_home);
    const double norm = dq.norm();
    if (norm > 0.25) dq *= 0.25 / norm;
    q += dq;
    for (int j = 0; j < kArmJoints; ++j) {
      const auto& range = s.joint_range[a * kArmJoints + j];
      q[j] = std::clamp(q[j], range[0], range[1]);
    }
  }
  std::array<float, kArmJoints> out{};
  for (int j = 0; j < kArmJoints; ++j) out[j] = static_cast<float>(q[j]);
  return out;
}

}  // namespace craft::sim
