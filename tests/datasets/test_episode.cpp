#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/fs.h"
#include "datasets/episode.h"
#include "hdf5/hdf5_util.h"
#include "test_util.h"

namespace craft {
namespace {

using test::make_episode;
using test::TempDir;

/// Opens a written episode for in-place tampering.
class Tamper {
 public:
  explicit Tamper(const std::string& path) {
    hdf5::silence_errors();
    file_ = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(file_, 0);
  }
  ~Tamper() { H5Fclose(file_); }
  void remove(const char* path) { EXPECT_GE(H5Ldelete(file_, path, H5P_DEFAULT), 0); }
  void replace_float64(const char* path, const std::vector<int64_t>& shape, double fill) {
    if (H5Lexists(file_, path, H5P_DEFAULT) > 0) remove(path);
    std::vector<double> data(static_cast<size_t>(NdArray<double>::count(shape)), fill);
    hdf5::write_dataset(file_, path, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, shape, data.data(), "t");
  }
  void replace_float32(const char* path, const std::vector<int64_t>& shape,
                       const std::vector<float>& data) {
    if (H5Lexists(file_, path, H5P_DEFAULT) > 0) remove(path);
    hdf5::write_dataset(file_, path, H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, shape, data.data(), "t");
  }
  void set_double(const char* name, double v) { hdf5::write_attribute_double(file_, name, v, "t"); }
  void set_string(const char* name, const std::string& v) {
    hdf5::write_attribute_string(file_, name, v, "t");
  }
  void remove_attribute(const char* name) { EXPECT_GE(H5Adelete(file_, name), 0); }

 private:
  hid_t file_ = -1;
};

std::vector<EpisodeProblem> problems_of(const std::string& path) {
  return datasets::inspect_episode(path).problems;
}

/// Asserts exactly one problem naming `object` whose text mentions `expected_fragment` and
/// `found_fragment`.
void expect_single_problem(const std::string& path, const std::string& object,
                           const std::string& expected_fragment,
                           const std::string& found_fragment) {
  const auto problems = problems_of(path);
  ASSERT_EQ(problems.size(), 1u) << (problems.empty() ? "no problem"
                                                      : format_problem(path, problems[0]));
  EXPECT_EQ(problems[0].object, object);
  EXPECT_NE(problems[0].expected.find(expected_fragment), std::string::npos)
      << problems[0].expected;
  EXPECT_NE(problems[0].found.find(found_fragment), std::string::npos) << problems[0].found;
  try {
    datasets::read_episode(path);
    FAIL() << "read_episode accepted a bad file";
  } catch (const EpisodeError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": " + object + ": expected"), std::string::npos)
        << e.what();
  }
}

std::string write_valid(const TempDir& dir, const Episode& ep,
                        const std::string& name = "ep.hdf5") {
  const std::string path = dir.file(name);
  datasets::write_episode(path, ep);
  return path;
}

TEST(Episode, RoundTripKeepsEveryField) {
  TempDir dir;
  Episode ep = make_episode(12, 500.0);
  ep.tactile_layout_mm = NdArray<float>({5, 2}, 1.5f);
  ep.images["left_wrist"] = ep.images["global"];
  const std::string path = write_valid(dir, ep);
  const Episode back = datasets::read_episode(path);
  EXPECT_EQ(back.sim, ep.sim);
  EXPECT_EQ(back.craft_format, 1);
  EXPECT_DOUBLE_EQ(back.control_rate_hz, 50.0);
  EXPECT_DOUBLE_EQ(back.tactile_rate_hz, 500.0);
  EXPECT_EQ(back.torque_condition, "sufficient");
  EXPECT_EQ(back.task, "unscrew");
  EXPECT_EQ(back.qpos.shape, ep.qpos.shape);
  EXPECT_EQ(back.qpos.data, ep.qpos.data);
  EXPECT_EQ(back.qvel.data, ep.qvel.data);
  EXPECT_EQ(back.action.data, ep.action.data);
  EXPECT_EQ(back.tactile.shape, (std::vector<int64_t>{120, 2, 5}));
  EXPECT_EQ(back.tactile.data, ep.tactile.data);
  EXPECT_EQ(back.tactile_layout_mm.data, ep.tactile_layout_mm.data);
  EXPECT_EQ(back.labels, ep.labels);
  ASSERT_EQ(back.images.size(), 2u);
  EXPECT_EQ(back.images.at("global").data, ep.images.at("global").data);
  EXPECT_EQ(back.images.at("left_wrist").shape, (std::vector<int64_t>{12, 8, 10, 3}));
}

TEST(Episode, ReadOptionsSelectCameras) {
  TempDir dir;
  Episode ep = make_episode(5, 0.0);
  ep.images["right_wrist"] = ep.images["global"];
  const std::string path = write_valid(dir, ep);
  datasets::EpisodeReadOptions only;
  only.cameras = {"right_wrist"};
  EXPECT_EQ(datasets::read_episode(path, only).images.size(), 1u);
  datasets::EpisodeReadOptions none;
  none.images = false;
  EXPECT_TRUE(datasets::read_episode(path, none).images.empty());
  datasets::EpisodeReadOptions typo;
  typo.cameras = {"right_wirst"};
  try {
    datasets::read_episode(path, typo);
    FAIL();
  } catch (const EpisodeError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'right_wrist'"), std::string::npos);
  }
}

TEST(Episode, TimestampsRoundTripAndAlignJitteredSamples) {
  TempDir dir;
  Episode ep = make_episode(4, 0.0, false);
  ep.control_rate_hz = 50.0;
  ep.t = {0.02, 0.04, 0.06, 0.08};
  // A 430 Hz sensor with jitter: not a multiple of 50 Hz, so only timestamps can align it.
  ep.tactile_rate_hz = 430.0;
  for (int i = 0; i < 34; ++i) ep.tactile_t.push_back(0.001 + i / 430.0 + (i % 3) * 1e-4);
  ep.tactile = NdArray<float>({34, 2, 5}, 45.0f);
  const std::string path = write_valid(dir, ep);
  const Episode back = datasets::read_episode(path);
  ASSERT_EQ(back.tactile_t.size(), 34u);
  const auto ends = tactile_step_ends(back);
  ASSERT_EQ(ends.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    int64_t expected = 0;
    for (double s : ep.tactile_t) expected += s <= ep.t[k];
    EXPECT_EQ(ends[k], expected);
  }
  EXPECT_GT(ends[3], ends[0]);
}

TEST(Episode, StepEndsWithoutTimestampsUseTheRateRatio) {
  const Episode ep = make_episode(3, 1000.0, false);
  EXPECT_EQ(tactile_step_ends(ep), (std::vector<int64_t>{20, 40, 60}));
}

TEST(Episode, FieldVectorsAreKeptAsStoredInAVersion1File) {
  TempDir dir;
  Episode ep = make_episode(2, 100.0, false);
  const std::string path = write_valid(dir, ep);
  std::vector<float> vectors(4 * 10 * 3);
  for (size_t i = 0; i < 40; ++i) {
    vectors[3 * i] = 3.0f;
    vectors[3 * i + 1] = 4.0f;
    vectors[3 * i + 2] = static_cast<float>(i);
  }
  Tamper(path).replace_float32("/observations/tactile", {4, 2, 5, 3}, vectors);
  const Episode back = datasets::read_episode(path);
  EXPECT_EQ(back.craft_format, 1);
  EXPECT_EQ(back.tactile.shape, (std::vector<int64_t>{4, 2, 5, 3}));
  EXPECT_EQ(back.tactile.data, vectors);
  EXPECT_FLOAT_EQ(tactile_magnitudes(back).data[12], std::sqrt(25.0f + 144.0f));
  const datasets::EpisodeSummary summary = datasets::inspect_episode(path);
  EXPECT_EQ(summary.tactile_shape, (std::vector<int64_t>{4, 2, 5, 3}));
  ASSERT_TRUE(summary.tactile_geometry);
  EXPECT_EQ(summary.tactile_geometry->axes, 3);
}

TEST(Episode, AnotherSkinRoundTripsAsVersion2AndThePaperStaysVersion1) {
  TempDir dir;
  Episode ep = make_episode(3, 400.0, false);
  ep.tactile = NdArray<float>({24, 1, 16, 3});
  for (size_t i = 0; i < ep.tactile.data.size(); ++i) ep.tactile.data[i] = 0.5f * (i % 11);
  ep.tactile_layout_mm = NdArray<float>({1, 16, 2});
  for (size_t i = 0; i < 32; ++i) ep.tactile_layout_mm.data[i] = 4.7f * (i % 4);
  ep.tactile_names = {"left_pad"};
  datasets::write_episode(dir.path() + "/xela.hdf5", ep);
  const Episode back = datasets::read_episode(dir.path() + "/xela.hdf5");
  EXPECT_EQ(back.craft_format, 2);
  EXPECT_EQ(back.tactile.shape, ep.tactile.shape);
  EXPECT_EQ(back.tactile.data, ep.tactile.data);
  EXPECT_EQ(back.tactile_layout_mm.shape, ep.tactile_layout_mm.shape);
  EXPECT_EQ(back.tactile_names, ep.tactile_names);
  EXPECT_EQ(tactile_geometry(back), tactile_geometry(ep));
  EXPECT_EQ(datasets::inspect_episode(dir.path() + "/xela.hdf5").tactile_geometry->text(),
            "1 sensor (left_pad) x 16 taxels, 3 axes");
  datasets::write_episode(dir.path() + "/paper.hdf5", make_episode(3, 1000.0, false));
  EXPECT_EQ(datasets::read_episode(dir.path() + "/paper.hdf5").craft_format, 1);
}

TEST(Episode, NamesReadFromFixedLengthStrings) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(2, 100.0, false));
  hdf5::silence_errors();
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, 5);  // numpy's |S5: "right" fills it, "left" is NUL-padded
  const char names[] = "left\0right";
  hdf5::write_dataset(file, "/observations/tactile_names", type, type, {2}, names, "t");
  H5Tclose(type);
  H5Fclose(file);
  EXPECT_EQ(datasets::read_episode(path).tactile_names,
            (std::vector<std::string>{"left", "right"}));
}

TEST(EpisodeFiles, ADatasetOfMixedGeometriesIsRefusedNamingTheFilesOnEachSide) {
  const TactileGeometry paper = paper_tactile_geometry();
  TactileGeometry anyskin = paper;
  anyskin.sensors = 1;
  anyskin.axes = 3;
  anyskin.layout_mm.resize(10);
  TactileGeometry renamed = paper;
  renamed.names = {"l", "r"};
  std::vector<std::pair<std::string, TactileGeometry>> files = {
      {"data/a.hdf5", paper}, {"data/b.hdf5", renamed}, {"data/c.hdf5", anyskin}};
  test::expect_error([&] { datasets::require_one_tactile_geometry("data", files); },
                     {"data: expected one tactile geometry in the dataset, found 2:",
                      "2 sensors (sensor_0, sensor_1) x 5 taxels, 1 axis, taxels within x [-5, "
                      "5], y [-5, 5] mm: a.hdf5, b.hdf5",
                      "1 sensor (sensor_0, sensor_1) x 5 taxels, 3 axes", ": c.hdf5"});
  files.pop_back();
  EXPECT_EQ(datasets::require_one_tactile_geometry("data", files), paper);  // names are labels
  EXPECT_EQ(datasets::group_by_tactile_geometry(files).size(), 1u);
}

/// A 7-joint arm: qpos of its 6 joints and gripper, the same 7 commands, one wrist camera.
Episode seven_joint_episode() {
  Episode ep = make_episode(4, 100.0, false);
  ep.qpos = NdArray<float>({4, 7}, 0.1f);
  ep.qvel = NdArray<float>({4, 7}, 0.0f);
  ep.action = NdArray<float>({4, 7}, 0.2f);
  ep.joint_names = {"j1", "j2", "j3", "j4", "j5", "j6", "gripper"};
  ep.images["wrist"] = NdArray<uint8_t>({4, 6, 8, 3}, 9);
  return ep;
}

TEST(Episode, JointNamesRoundTripAsVersion3AndNameTheRobot) {
  TempDir dir;
  const std::string path = write_valid(dir, seven_joint_episode());
  const Episode back = datasets::read_episode(path);
  EXPECT_EQ(back.craft_format, 3);
  EXPECT_EQ(back.joint_names, seven_joint_episode().joint_names);
  EXPECT_TRUE(back.action_names.empty()) << "the joints' names serve the commands";
  const datasets::EpisodeSummary summary = datasets::inspect_episode(path);
  EXPECT_EQ(summary.robot.action_names, back.joint_names);
  ASSERT_EQ(summary.robot.cameras.size(), 1u);
  EXPECT_EQ(summary.robot.cameras[0], (RobotCamera{"wrist", 6, 8}));
  EXPECT_EQ(
      summary.robot.text(),
      "7 joints (j1, j2, j3, j4, j5, j6, gripper), 7 actions (the joints); cameras wrist 6x8");
  // Unnamed: joint_0 ...; another action width: action_0 ...
  Episode plain = make_episode(4, 100.0, false);
  plain.sim = false;  // the simulator's own are the paper's robot's (below)
  plain.action = NdArray<float>({4, 3}, 0.0f);
  const datasets::EpisodeSummary unnamed =
      datasets::inspect_episode(write_valid(dir, plain, "plain.hdf5"));
  EXPECT_EQ(unnamed.craft_format, 1);
  EXPECT_EQ(unnamed.robot.joint_names.front(), "joint_0");
  EXPECT_EQ(unnamed.robot.action_names,
            (std::vector<std::string>{"action_0", "action_1", "action_2"}));
  // The simulator's recordings from before it named its joints: the paper's robot.
  const datasets::EpisodeSummary sim =
      datasets::inspect_episode(write_valid(dir, make_episode(4, 100.0), "sim.hdf5"));
  EXPECT_EQ(sim.robot.joint_names, paper_robot_joint_names());
  EXPECT_EQ(sim.robot.joint_names.front(), "left_j1");
}

TEST(EpisodeValidation, JointNamesMustFitQposAndBeDistinct) {
  TempDir dir;
  Episode ep = seven_joint_episode();
  ep.joint_names.pop_back();
  test::expect_error([&] { write_valid(dir, ep); },
                     {"/observations/joint_names: expected 7 joint names (one per column of "
                      "/observations/qpos [4, 7]), found 6 names"});
  ep = seven_joint_episode();
  ep.action_names = {"a", "b", "c", "d", "e", "f", "a"};
  test::expect_error([&] { write_valid(dir, ep); },
                     {"/action_names: expected distinct, non-empty action names, found \"a\", "
                      "\"b\""});
}

TEST(EpisodeFiles, ADatasetOfMixedRobotsIsRefusedNamingTheFilesOnEachSide) {
  TempDir dir;
  write_valid(dir, seven_joint_episode(), "a.hdf5");
  write_valid(dir, seven_joint_episode(), "b.hdf5");
  write_valid(dir, make_episode(4, 100.0, false), "c.hdf5");
  test::expect_error([&] { datasets::dataset_robot(datasets::list_episode_files(dir.path())); },
                     {dir.path() + ": expected one robot (joints, actions and cameras) in the "
                                   "dataset, found 2:",
                      "7 joints (j1, j2, j3, j4, j5, j6, gripper), 7 actions (the joints); "
                      "cameras wrist 6x8: a.hdf5, b.hdf5",
                      "16 joints (left_j1, left_j2, left_j3, ..., right_j6, right_j7, "
                      "right_gripper), 16 actions (the joints); cameras none: c.hdf5"});
  std::remove(dir.file("c.hdf5").c_str());
  EXPECT_EQ(datasets::dataset_robot(datasets::list_episode_files(dir.path())).joints(), 7);
}

TEST(Episode, PlainActFileLoads) {
  TempDir dir;
  Episode ep = make_episode(6, 0.0);
  ep.craft_format = 0;
  ep.labels.clear();
  ep.torque_condition.clear();
  const std::string path = write_valid(dir, ep);
  const datasets::EpisodeSummary s = datasets::inspect_episode(path);
  EXPECT_TRUE(s.valid());
  EXPECT_EQ(s.craft_format, 0);
  EXPECT_DOUBLE_EQ(s.control_rate_hz, 50.0);
  EXPECT_FALSE(s.has_labels);
}

TEST(EpisodeValidation, MissingDataset) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode());
  Tamper(path).remove("/action");
  expect_single_problem(path, "/action", "float32 [T, A]", "missing");
}

TEST(EpisodeValidation, WrongDtype) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(20));
  Tamper(path).replace_float64("/observations/qpos", {20, 16}, 0.0);
  expect_single_problem(path, "/observations/qpos", "float32 [T, D]", "float64 [20, 16]");
}

TEST(EpisodeValidation, WrongRank) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(20));
  Tamper(path).replace_float32("/action", {20, 4, 4}, std::vector<float>(320));
  expect_single_problem(path, "/action", "float32 [T, A]", "float32 [20, 4, 4]");
}

TEST(EpisodeValidation, LengthsThatDisagree) {
  TempDir dir;
  Episode ep = make_episode(20);
  const std::string path = write_valid(dir, ep);
  Tamper(path).replace_float32("/observations/qvel", {19, 16}, std::vector<float>(19 * 16));
  expect_single_problem(path, "/observations/qvel", "[20, 16]", "[19, 16]");

  ep.action = NdArray<float>({18, 16});
  EXPECT_THROW(datasets::write_episode(dir.file("bad.hdf5"), ep), EpisodeError);
  EXPECT_FALSE(path_exists(dir.file("bad.hdf5"))) << "a refused write must leave no file";
}

TEST(EpisodeValidation, LabelsOutOfRangeAndWrongLength) {
  Episode ep = make_episode(10);
  ep.labels[4] = 3;
  auto problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].object, "/labels/affordance");
  EXPECT_EQ(problems[0].found, "3 at [4]");
  ep.labels.resize(9, 0);
  ep.labels[4] = 0;
  problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].found, "9 labels");
}

TEST(EpisodeValidation, NonFiniteValuesAreLocated) {
  TempDir dir;
  Episode ep = make_episode(10);
  ep.qpos.data[3 * 16 + 5] = std::numeric_limits<float>::quiet_NaN();
  ep.tactile.data[7 * 10 + 2] = std::numeric_limits<float>::infinity();
  const auto problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0].object, "/observations/qpos");
  EXPECT_EQ(problems[0].found, "nan at [3, 5]");
  EXPECT_EQ(problems[1].object, "/observations/tactile");
  EXPECT_EQ(problems[1].found, "inf at [7, 0, 2]");

  const std::string path = write_valid(dir, make_episode(10));
  std::vector<float> bad(10 * 16, 0.0f);
  bad[17] = -std::numeric_limits<float>::infinity();
  Tamper(path).replace_float32("/action", {10, 16}, bad);
  expect_single_problem(path, "/action", "finite", "-inf at [1, 1]");
}

TEST(EpisodeValidation, EveryProblemIsReportedAtOnce) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(20));
  {
    Tamper t(path);
    t.remove("/observations/qvel");
    t.set_double("control_rate_hz", -5.0);
    t.set_string("torque_condition", "medium");
  }
  const auto problems = problems_of(path);
  std::vector<std::string> objects;
  for (const auto& p : problems) objects.push_back(p.object);
  EXPECT_NE(std::find(objects.begin(), objects.end(), "/observations/qvel"), objects.end());
  EXPECT_NE(std::find(objects.begin(), objects.end(), "attribute control_rate_hz"), objects.end());
  EXPECT_NE(std::find(objects.begin(), objects.end(), "attribute torque_condition"), objects.end());
}

TEST(EpisodeValidation, NonPositiveOrMissingTactileRate) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(10));
  Tamper(path).set_double("tactile_rate_hz", 0.0);
  expect_single_problem(path, "attribute tactile_rate_hz", "positive", "0");
  Tamper(path).remove_attribute("tactile_rate_hz");
  expect_single_problem(path, "attribute tactile_rate_hz", "required", "missing");
}

TEST(EpisodeValidation, InconsistentRatesWithoutTimestamps) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(10, 1000.0));
  Tamper(path).set_double("tactile_rate_hz", 1010.0);
  expect_single_problem(path, "attribute tactile_rate_hz", "integer multiple", "1010 Hz");
  Tamper(path).set_double("tactile_rate_hz", 500.0);
  expect_single_problem(path, "/observations/tactile", "100 samples", "200 samples");
}

TEST(EpisodeValidation, TimestampsNotIncreasing) {
  Episode ep = make_episode(4, 0.0, false);
  ep.t = {0.02, 0.04, 0.04, 0.08};
  auto problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].object, "/observations/t");
  EXPECT_NE(problems[0].found.find("at [2]"), std::string::npos);

  ep.t = {0.02, 0.04, 0.06, 0.08};
  ep.tactile_rate_hz = 100.0;
  ep.tactile = NdArray<float>({8, 2, 5}, 40.0f);
  ep.tactile_t = {0.01, 0.02, 0.03, 0.025, 0.05, 0.06, 0.07, 0.08};
  problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].object, "/observations/tactile_t");
}

TEST(EpisodeValidation, TimestampRateMustMatchTheDeclaredRate) {
  Episode ep = make_episode(6, 0.0, false);
  ep.t = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};  // 10 Hz against a declared 50 Hz
  const auto problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].expected.find("control_rate_hz = 50 Hz"), std::string::npos);
}

// A file that declares a tactile stream it does not hold is refused, naming both objects.
TEST(EpisodeValidation, TactileDescriptionsWithoutTactileData) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(10, 0.0, false));
  Tamper(path).set_double("tactile_rate_hz", 1000.0);
  expect_single_problem(path, "attribute tactile_rate_hz",
                        "only together with /observations/tactile", "1000 Hz without tactile data");
  Tamper(path).remove_attribute("tactile_rate_hz");
  Tamper(path).replace_float32("/observations/tactile_layout_mm", {5, 2},
                               std::vector<float>(10, 1.0f));
  expect_single_problem(path, "/observations/tactile_layout_mm",
                        "only together with /observations/tactile", "[5, 2] without tactile data");
  Tamper(path).remove("/observations/tactile_layout_mm");
  Tamper(path).replace_float64("/observations/tactile_t", {3}, 0.001);
  expect_single_problem(path, "/observations/tactile_t", "only together with /observations/tactile",
                        "without tactile data");
  // The writer refuses the same in memory, before it creates the file.
  Episode ep = make_episode(10, 0.0, false);
  ep.tactile_rate_hz = 500.0;
  test::expect_error(
      [&] { datasets::write_episode(dir.file("declared.hdf5"), ep); },
      {"attribute tactile_rate_hz: expected only together with /observations/tactile"});
  EXPECT_FALSE(path_exists(dir.file("declared.hdf5")));
}

TEST(EpisodeValidation, TactileTimesNeedControlTimes) {
  Episode ep = make_episode(2, 0.0, false);
  ep.tactile_rate_hz = 100.0;
  ep.tactile = NdArray<float>({4, 2, 5}, 40.0f);
  ep.tactile_t = {0.01, 0.02, 0.03, 0.04};
  const auto problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].object, "/observations/t");
}

TEST(EpisodeValidation, WrongTactileAndImageShapes) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(10));
  Tamper(path).replace_float32("/observations/tactile", {200, 2, 5, 2}, std::vector<float>(4000));
  expect_single_problem(path, "/observations/tactile", "[N, S, M, 3] field vectors",
                        "[200, 2, 5, 2]");
  Tamper(path).replace_float32("/observations/tactile", {200, 2, 4}, std::vector<float>(1600));
  expect_single_problem(path, "/observations/tactile_layout_mm", "required for 4 taxels", "none");

  Episode ep = make_episode(10);
  ep.images["global"] = NdArray<uint8_t>({9, 8, 10, 3});
  auto problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].object, "/observations/images/global");
  EXPECT_EQ(problems[0].found, "9 frames");
  ep.images["global"] = NdArray<uint8_t>({10, 8, 10, 4});
  problems = validate_episode(ep);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].expected.find("RGB"), std::string::npos);
}

TEST(EpisodeValidation, BadAttributes) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode());
  Tamper(path).set_string("torque_condition", "medium");
  expect_single_problem(path, "attribute torque_condition", "sufficient", "\"medium\"");
  Tamper(path).set_string("torque_condition", "insufficient");
  Tamper(path).set_double("craft_format", 4.0);
  expect_single_problem(path, "attribute craft_format", "1 to 3", "4");
  Tamper(path).set_double("craft_format", 1.0);
  Tamper(path).set_string("control_rate_hz", "fast");
  expect_single_problem(path, "attribute control_rate_hz", "number", "string");
}

TEST(EpisodeValidation, EmptyFile) {
  TempDir dir;
  const std::string path = dir.file("empty.hdf5");
  std::ofstream(path).close();
  expect_single_problem(path, "file", "HDF5", "empty file (0 bytes)");
}

TEST(EpisodeValidation, NotAnHdf5File) {
  TempDir dir;
  const std::string path = dir.file("notes.hdf5");
  std::ofstream(path) << "this is a text file, not HDF5\n";
  expect_single_problem(path, "file", "an HDF5 file", "not an HDF5 file");
}

TEST(EpisodeValidation, TruncatedFile) {
  TempDir dir;
  const std::string path = write_valid(dir, make_episode(40));
  const std::string bytes = read_file(path);
  write_file_atomic(path, bytes.substr(0, bytes.size() / 2));
  const auto problems = problems_of(path);
  ASSERT_FALSE(problems.empty());
  const std::string all = format_problem(path, problems[0]);
  EXPECT_TRUE(all.find("truncated") != std::string::npos ||
              all.find("readable data") != std::string::npos)
      << all;
  EXPECT_THROW(datasets::read_episode(path), EpisodeError);
}

TEST(EpisodeValidation, MissingFile) {
  TempDir dir;
  expect_single_problem(dir.file("nope.hdf5"), "file", "existing", "no such file");
}

TEST(EpisodeFiles, ListsSortedEpisodesOfAFolder) {
  TempDir dir;
  const Episode ep = make_episode(3, 0.0, false);
  datasets::write_episode(dir.file("episode_2.hdf5"), ep);
  datasets::write_episode(dir.file("episode_1.h5"), ep);
  std::ofstream(dir.file("notes.txt")) << "x";
  const auto files = datasets::list_episode_files(dir.path());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(std::filesystem::path(files[0]).filename(), "episode_1.h5");
  EXPECT_EQ(datasets::list_episode_files(files[1]), std::vector<std::string>{files[1]});
  TempDir empty;
  EXPECT_THROW(datasets::list_episode_files(empty.path()), Error);
  EXPECT_THROW(datasets::list_episode_files(empty.file("missing")), Error);
}

}  // namespace
}  // namespace craft
