#pragma once
// A network's trainable parameter counts (`craft info --config`). Torch-free, so that the
// configs' reports can be typed where torch is not compiled; models/checkpoint.h counts them.

#include <cstdint>
#include <map>
#include <string>

#include "core/config.h"

namespace craft::models {

struct ParameterReport {
  int64_t num_params = 0;                  ///< trainable, in total
  std::map<std::string, int64_t> modules;  ///< per child module; "(own)" for the module's own
};

/// {"num_params", "modules": {child name: trainable count}}.
inline Json to_json(const ParameterReport& report) {
  return {{"num_params", report.num_params}, {"modules", report.modules}};
}

}  // namespace craft::models
