#include "recorder/episode_layout.h"

#include "hdf5/hdf5_util.h"

namespace craft::recorder {

int written_format_version(const Episode& header,
                           const std::vector<int64_t>& tactile_sample_shape) {
  if (!header.joint_names.empty() || !header.action_names.empty()) return kCraftFormatVersion;
  if (tactile_sample_shape.empty()) return kCraftFormatPaperGeometry;
  const auto& shape = tactile_sample_shape;
  const bool paper_counts =
      shape.size() == 2 && shape[0] == kTactileSensors && shape[1] == kMagnetometersPerSensor;
  const bool v1 =
      paper_counts && header.tactile_names.empty() && header.tactile_layout_mm.rank() != 3;
  return v1 ? kCraftFormatPaperGeometry : kCraftFormatSkins;
}

void write_root_attributes(hid_t file, const Episode& header,
                           const std::vector<int64_t>& tactile_sample_shape,
                           const std::string& where) {
  hdf5::write_attribute_bool(file, "sim", header.sim, where);
  if (header.craft_format > 0) {
    hdf5::write_attribute_int(file, "craft_format",
                              written_format_version(header, tactile_sample_shape), where);
  }
  if (header.craft_format > 0 || header.control_rate_hz != kDefaultControlRateHz) {
    hdf5::write_attribute_double(file, "control_rate_hz", header.control_rate_hz, where);
  }
  if (!tactile_sample_shape.empty()) {
    hdf5::write_attribute_double(file, "tactile_rate_hz", header.tactile_rate_hz, where);
  }
  if (!header.torque_condition.empty()) {
    hdf5::write_attribute_string(file, "torque_condition", header.torque_condition, where);
  }
  if (!header.task.empty()) hdf5::write_attribute_string(file, "task", header.task, where);
  if (!header.labels_source.empty()) {
    hdf5::write_attribute_string(file, "labels_source", header.labels_source, where);
  }
  if (!header.outcome.empty()) hdf5::write_attribute_string(file, "outcome", header.outcome, where);
}

void write_names(hid_t file, hid_t observations, const Episode& header, const std::string& where) {
  if (!header.tactile_layout_mm.empty()) {
    hdf5::write_dataset(observations, "tactile_layout_mm", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE,
                        header.tactile_layout_mm.shape, header.tactile_layout_mm.data.data(),
                        where);
  }
  if (!header.tactile_names.empty()) {
    hdf5::write_strings(observations, "tactile_names", header.tactile_names, where);
  }
  if (!header.joint_names.empty()) {
    hdf5::write_strings(observations, "joint_names", header.joint_names, where);
  }
  if (!header.action_names.empty()) {
    hdf5::write_strings(file, "action_names", header.action_names, where);
  }
}

}  // namespace craft::recorder
