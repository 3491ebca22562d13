#pragma once
// The electric screwdriver and the screw as a small explicit model coupled to MuJoCo: a DC motor
// behind a planetary gearbox and a ball-detent slip clutch (torque limit), and a screw that needs
// a breakaway torque to loosen and then climbs its thread by one pitch per turn. MuJoCo supplies
// the contact state (is the bit seated on the head, how hard is it pushed); this model returns the
// screw's angle and rise (which the simulator imposes on the screw through the thread weld) and
// the mechanical events that the tactile model turns into vibration. docs/simulator.md, "Driver".

#include <cstdint>
#include <random>
#include <vector>

namespace craft::sim {

enum class ClutchState : uint8_t {
  kOff,       ///< motor off (the push-to-start switch is open)
  kFree,      ///< motor on, the screw out of its thread: no load
  kWindup,    ///< seated, torque building up against the seized screw
  kDriving,   ///< the screw turns
  kSlipping,  ///< the clutch ratchets: motor turns, spindle and screw stand still
  kCamOut,    ///< the bit rides out of the recess for a moment
  /// Motor on, the bit pushed on the head but off the seat, the screw still in its thread: the
  /// tip skates over the head and skips across the recess lobes; the screw does not turn.
  kSkating,
};
const char* clutch_state_name(ClutchState state);

enum class DriverEventType : uint8_t {
  kDetent,
  kBreakaway,
  kCamOut,
  kStickSlip,
  kRelease,
  kSkip,  ///< the skating tip drops into a recess lobe and is kicked out of it
};

/// A mechanical impulse at time t_s (simulation clock); `magnitude_nm` is the torque released.
struct DriverEvent {
  double t_s = 0.0;
  DriverEventType type = DriverEventType::kDetent;
  double magnitude_nm = 0.0;
};

/// One episode's driver and screw. Torques at the spindle, N·m; speeds rad/s.
struct DriverParams {
  double clutch_nm = 1.0;       ///< the torque setting
  double breakaway_nm = 0.6;    ///< torque that loosens the seized screw
  double running_nm = 0.2;      ///< thread friction once loose (falls as the thread disengages)
  double stall_nm = 2.5;        ///< motor + gearbox stall torque
  double no_load_rad_s = 40.0;  ///< spindle speed without load
  double gear_ratio = 22.0;     ///< motor turns per spindle turn
  int clutch_detents = 6;       ///< ball detents per clutch turn
  double pitch_m = 0.001;
  double thread_length_m = 0.008;
  double windup_s = 0.015;             ///< torque rise time against a seized screw
  double start_force_n = 3.0;          ///< push-to-start: the motor runs above this axial force...
  double stop_force_n = 1.5;           ///< ...and stops below this one
  double cam_out_force_per_nm = 14.0;  ///< axial force per N·m below which the bit cams out
  double cam_out_rate_hz = 3.0;        ///< cam-out rate when far below that force
  double stick_slip_rate_hz = 3.0;     ///< thread stick-slip events while driving
  int recess_lobes = 4;                ///< lobes a skating tip skips across per turn
  double skip_nm_per_n = 0.01;         ///< torque a skip releases per N of push, up to the clutch's
};

struct DriverState {
  ClutchState clutch = ClutchState::kOff;
  bool motor_on = false;
  bool loose = false;            ///< broken away
  bool released = false;         ///< out of the thread
  double screw_angle_rad = 0.0;  ///< unscrewing angle
  double screw_rise_m = 0.0;     ///< pitch * angle / 2π, up to thread_length_m
  double spindle_rad_s = 0.0;    ///< speed of the gearbox output (clutch input)
  double torque_nm = 0.0;        ///< torque through the clutch into the screw
  double load_fraction = 0.0;    ///< torque_nm / stall_nm: how hard the motor works
  double clutch_slip_rad = 0.0;  ///< accumulated slip of the clutch
  double skating_s = 0.0;        ///< how long the present skate has lasted (0 when not skating)
};

class DriverModel {
 public:
  DriverModel(const DriverParams& params, uint64_t seed);

  /// Advances by dt_s from time t_s. `seated`: the bit tip is in the head recess (MuJoCo
  /// geometry); `axial_force_n`: the bit-head contact normal force (MuJoCo).
  void step(double t_s, double dt_s, bool seated, double axial_force_n);

  const DriverState& state() const { return state_; }
  const DriverParams& params() const { return params_; }
  /// The operator turns the torque collar (takes effect at the next seat or detent).
  void set_clutch_nm(double clutch_nm) { params_.clutch_nm = clutch_nm; }
  /// Seated and driving: what the "engaged" label means.
  bool engaged() const { return engaged_; }
  /// Events since the last call, in time order.
  std::vector<DriverEvent> take_events();

 private:
  void approach_speed(double target_rad_s, double dt_s, double tau_s);
  /// step()'s motor-on, seated branches: the seized screw (windup, breakaway, clutch ratchet)
  /// and the loose screw turning out; then the cam-out draw while the bit is under load.
  void step_seized(double t_s, double dt_s);
  void step_turning(double t_s, double dt_s);
  void step_skating(double t_s, double dt_s, double axial_force_n);
  void maybe_cam_out(double t_s, double dt_s, double axial_force_n);
  /// One `type` event at each multiple of `period_rad` that an angle passed going from
  /// `before_rad` to `after_rad` during [t_s, t_s + dt_s], timed by linear interpolation.
  void add_crossings(double before_rad, double after_rad, double period_rad, double t_s,
                     double dt_s, DriverEventType type, double magnitude_nm);

  DriverParams params_;
  DriverState state_;
  std::mt19937_64 rng_;
  std::vector<DriverEvent> events_;
  bool engaged_ = false;
  double windup_elapsed_s_ = 0.0;
  double cam_out_left_s_ = 0.0;
  double stick_slip_dip_ = 0.0;
  double skate_rad_ = 0.0;  ///< spindle turn since the skate began (one skip per lobe)
};

}  // namespace craft::sim
