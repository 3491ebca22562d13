#include "domain/run_record.h"

#include "core/fs.h"

namespace craft {

RecordedRun read_recorded_run(const std::string& run_dir) {
  RecordedRun run;
  run.dir = run_dir;
  run.path = run_file(run_dir, kRunInfoFile);
  if (!path_exists(run.path)) {
    throw Error(run_dir + ": expected a training run folder with " + kRunInfoFile + ", found " +
                (is_directory(run_dir) ? "a folder without it" : "no such folder"));
  }
  run.json = load_json_file(run.path);
  if (!run.json.is_object()) throw Error(run.path + ": expected a JSON object");
  // run.json holds much more than its readers need (timing, versions, scores): only the data's
  // fields are read, so no unknown-key check.
  JsonFields fields(run.json, "", run.path);
  read_fields(fields, run.data);
  fields.get("kind", run.kind);
  fields.get("status", run.status);
  if (run.json.contains(kRunTactileGeometryKey)) run.data.tactile_geometry.validate(run.path);
  if (run.data.has_robot()) run.data.robot.validate(run.path);
  return run;
}

}  // namespace craft
