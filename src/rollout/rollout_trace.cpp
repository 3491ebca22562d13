#include "rollout/rollout_trace.h"

#include <cmath>

namespace craft::rollout {

Json json_or_null(const std::optional<double>& v) {
  return v ? Json(*v) : Json(nullptr);
}

Json to_json(const RolloutRecord& t) {
  Json losses = Json::array();
  for (const SeatLoss& loss : t.seat_losses) {
    losses.push_back({{"t_s", loss.t_s},
                      {"screw_rise_mm", loss.screw_rise_mm},
                      {"bit_lateral_mm", 1000.0 * loss.bit.lateral_m},
                      {"bit_along_mm", 1000.0 * loss.bit.along_m},
                      {"bit_tilt_deg", loss.bit.tilt_deg},
                      {"head_contact", loss.bit.head_contact},
                      {"reasons", loss.reasons}});
  }
  Json grasps = Json::array();
  for (const GraspAttempt& grasp : t.grasps) {
    grasps.push_back({{"t_s", grasp.t_s},
                      {"tcp_from_head_mm", grasp.tcp_from_head_mm},
                      {"head_moved_mm", grasp.head_moved_mm},
                      {"head_tilt_deg", grasp.head_tilt_deg}});
  }
  const CarryTrace& c = t.carry;
  const Json carry{
      {"lifted_s", json_or_null(c.lifted_s)},
      {"lifted_head_tilt_deg", c.lifted_s ? Json(c.lifted_head_tilt_deg) : Json(nullptr)},
      {"dropped_s", json_or_null(c.dropped_s)},
      {"dropped_head_from_tray_mm",
       c.dropped_s ? Json(c.dropped_head_from_tray_mm) : Json(nullptr)},
      {"widest_grip_command_mm", c.lifted_s ? Json(c.widest_grip_command_mm) : Json(nullptr)},
      {"peak_tcp_speed_mm_s", c.lifted_s ? Json(c.peak_tcp_speed_mm_s) : Json(nullptr)},
      {"peak_tcp_accel_m_s2", c.lifted_s ? Json(c.peak_tcp_accel_m_s2) : Json(nullptr)},
      {"opened_s", json_or_null(c.opened_s)},
      {"opened_head_from_tray_mm", c.opened_s ? Json(c.opened_head_from_tray_mm) : Json(nullptr)}};
  Json record{{"index", t.index},
              {"seed", t.seed},
              {"success", t.success},
              {"screw_out", t.screw_out},
              {"seated_s", t.seated_s},
              {"skating_s", t.skating_s},
              {"max_screw_rise_mm", t.max_screw_rise_mm},
              {"closest_bit_offset_mm",
               std::isnan(t.closest_bit_offset_mm) ? Json(nullptr) : Json(t.closest_bit_offset_mm)},
              {"seat_losses", losses},
              {"grasps", grasps},
              {"loose_screw_lift_mm", t.loose_screw_lift_mm},
              {"carry", carry},
              {"screw_end_from_tray_mm", t.screw_end_from_tray_mm},
              {"recoveries", t.recoveries},
              {"recovery_starts_s", t.recovery_starts_s},
              {"false_alarms", t.false_alarms},
              {"torque_resets", t.torque_resets},
              {"duration_s", t.duration_s},
              {"deadline_misses", t.deadline_misses},
              {"sensor_fault_steps", t.sensor_fault_steps},
              {"safety_limited_steps", t.safety_limited_steps},
              {"unsafe_plan_steps", t.unsafe_plan_steps},
              {"breakaway_nm", t.randomization.breakaway_nm},
              {"clutch_nm", t.randomization.clutch_nm}};
  record["perception"] = to_json(t.perception);
  if (t.fault) record["fault"] = to_json(*t.fault);
  if (!t.timeline.empty()) record["timeline"] = t.timeline;
  if (!t.video.empty()) record["video"] = t.video;
  return record;
}

}  // namespace craft::rollout
