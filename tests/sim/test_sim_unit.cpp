// Fast checks of the simulator's parts: config, driver/clutch model, tactile model, scene
// loading and the recovery trajectory file.

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/fs.h"
#include "datasets/episode.h"
#include "sim/driver_model.h"
#include "sim/generate.h"
#include "sim/recovery.h"
#include "sim/sim_config.h"
#include "sim/tactile_model.h"
#include "sim/unscrew_sim.h"
#include "test_util.h"

namespace craft::sim {
namespace {

SimConfig no_render() {
  SimConfig c;
  c.render = false;
  return c;
}

TEST(SimConfig, JsonRoundTripAndValidation) {
  SimConfig c;
  c.episode_s = 12.0;
  c.tactile.rate_hz = 800.0;
  c.firm_grip = false;  // both options off: the flat head and the soft grip
  c.screw_recess = false;
  c.demonstrations.grasp_offset_mm = 3.0;
  const Json j = to_json(c);
  const SimConfig back = parse_fields<SimConfig>(JsonFields(j, "sim"));
  EXPECT_EQ(to_json(back), j);
  Json low = j;
  low["tactile"]["rate_hz"] = 50.0;
  EXPECT_THROW(parse_fields<SimConfig>(JsonFields(low, "sim")), Error);
  Json unknown = j;
  unknown["episode_seconds"] = 3;
  EXPECT_THROW(parse_fields<SimConfig>(JsonFields(unknown, "sim")), Error);
  Json coarse = j;
  coarse["physics_timestep_s"] = 0.002;
  EXPECT_THROW(parse_fields<SimConfig>(JsonFields(coarse, "sim")), Error);
  const auto error_of = [](const Json& json) -> std::string {
    try {
      parse_fields<SimConfig>(JsonFields(json, "sim"));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  Json demo_typo = j;
  demo_typo["demonstrations"]["perturbation"] = 2.0;
  EXPECT_NE(error_of(demo_typo).find("perturbation"), std::string::npos) << error_of(demo_typo);
  Json demo_bad = j;
  demo_bad["demonstrations"]["perturbation_mm"] = -1.0;
  EXPECT_NE(error_of(demo_bad).find("sim.demonstrations.perturbation_mm"), std::string::npos)
      << error_of(demo_bad);
  Json drive_bad = j;
  drive_bad["demonstrations"]["drive_perturbation_mm"] = 2.0;
  EXPECT_NE(error_of(drive_bad).find("sim.demonstrations.drive_perturbation_mm: expected 0..1.5"),
            std::string::npos)
      << error_of(drive_bad);
  Json dwell_bad = j;
  dwell_bad["demonstrations"]["release_dwell_s"] = -0.1;
  EXPECT_NE(error_of(dwell_bad).find("sim.demonstrations.release_dwell_s: expected 0..5 s"),
            std::string::npos)
      << error_of(dwell_bad);
  Json settle_bad = j;
  settle_bad["demonstrations"]["grasp_settle_s"] = 3.0;
  EXPECT_NE(
      error_of(settle_bad).find("sim.demonstrations.grasp_settle_s: expected 0..2 s, found 3"),
      std::string::npos)
      << error_of(settle_bad);
  Json offset_bad = j;
  offset_bad["demonstrations"]["grasp_offset_mm"] = -9.0;
  EXPECT_NE(error_of(offset_bad)
                .find("sim.demonstrations.grasp_offset_mm: expected -8..8 mm (the head's radius), "
                      "found -9"),
            std::string::npos)
      << error_of(offset_bad);
}

TEST(UnscrewSim, UnseatedReasonsNameEveryFailedCondition) {
  BitGeometry seated;
  seated.head_contact = true;
  seated.lateral_m = 0.0002;
  seated.along_m = -0.001;
  seated.tilt_deg = 2.0;
  EXPECT_TRUE(unseated_reasons(seated).empty());
  BitGeometry off = seated;
  off.lateral_m = 0.0016;
  EXPECT_EQ(unseated_reasons(off), std::vector<std::string>{"off the axis"});
  BitGeometry lost;
  lost.head_contact = false;
  lost.lateral_m = 0.002;
  lost.along_m = 0.003;
  lost.tilt_deg = 15.0;
  EXPECT_EQ(unseated_reasons(lost), (std::vector<std::string>{"no head contact", "off the axis",
                                                              "above the recess", "tilted"}));
  BitGeometry deep = seated;
  deep.along_m = -0.004;
  EXPECT_EQ(unseated_reasons(deep), std::vector<std::string>{"below the recess"});
}

DriverParams params(double clutch) {
  DriverParams p;
  p.clutch_nm = clutch;
  p.breakaway_nm = 0.6;
  p.running_nm = 0.2;
  return p;
}

TEST(DriverModel, SufficientTorqueBreaksAwayAndClimbsThePitch) {
  DriverModel d(params(0.9), 1);
  const double dt = 0.001;
  for (int k = 0; k < 5000 && !d.state().released; ++k) d.step(k * dt, dt, true, 15.0);
  EXPECT_TRUE(d.state().loose);
  EXPECT_TRUE(d.state().released);
  EXPECT_NEAR(d.state().screw_angle_rad / (2 * M_PI), 8.0, 0.05);  // 8 mm at 1 mm pitch
  bool breakaway = false;
  for (const auto& e : d.take_events()) breakaway |= e.type == DriverEventType::kBreakaway;
  EXPECT_TRUE(breakaway);
}

TEST(DriverModel, InsufficientTorqueSlipsWithDetentImpulses) {
  DriverModel d(params(0.4), 2);
  const double dt = 0.001;
  for (int k = 0; k < 2000; ++k) d.step(k * dt, dt, true, 15.0);
  EXPECT_FALSE(d.state().loose);
  EXPECT_EQ(d.state().screw_angle_rad, 0.0);
  EXPECT_EQ(d.state().clutch, ClutchState::kSlipping);
  int detents = 0;
  for (const auto& e : d.take_events()) detents += e.type == DriverEventType::kDetent;
  // About 6 detents per clutch turn at the loaded spindle speed (~5 rev/s) for ~2 s.
  EXPECT_GT(detents, 30);
  EXPECT_LT(detents, 120);
}

TEST(SimConfig, SeatLossesRoundTripAndTheirErrors) {
  SimConfig c;
  c.seat_loss.probability = 0.25;
  c.seat_loss.span_s = {0.5, 1.0};
  const Json j = to_json(c);
  EXPECT_EQ(to_json(parse_fields<SimConfig>(JsonFields(j, "sim"))), j);
  const auto error_of = [&](const char* key, const Json& value) -> std::string {
    Json bad = j;
    bad["seat_loss"][key] = value;
    try {
      parse_fields<SimConfig>(JsonFields(bad, "sim"));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(
      error_of("probability", 1.5).find("sim.seat_loss.probability: expected 0..1, found 1.5"),
      std::string::npos)
      << error_of("probability", 1.5);
  EXPECT_NE(error_of("span_s", Json::array({1.0, 0.5})).find("sim.seat_loss.span_s"),
            std::string::npos);
  EXPECT_NE(error_of("press_mm", -1.0).find("sim.seat_loss.press_mm: expected 0..20 mm"),
            std::string::npos);
  EXPECT_NE(error_of("depth_mm", 1.0).find("depth_mm"), std::string::npos);
}

// Off the seat with the motor pushed on (docs/simulator.md, "Labels"): the spindle spins up
// free, the screw stands still and the tip skips once per recess lobe; a re-seat ends the skate,
// and once the screw is out of its thread an unseated bit just runs free.
TEST(DriverModel, ASkatingBitSkipsAcrossTheLobesAndTheScrewStandsStill) {
  DriverParams p = params(0.9);
  DriverModel d(p, 4);
  const double dt = 0.001;
  for (int k = 0; k < 1000; ++k) d.step(k * dt, dt, false, 10.0);
  EXPECT_EQ(d.state().clutch, ClutchState::kSkating);
  EXPECT_FALSE(d.engaged());
  EXPECT_NEAR(d.state().skating_s, 1.0, 1e-9);
  EXPECT_EQ(d.state().screw_angle_rad, 0.0);
  EXPECT_FALSE(d.state().loose);
  int skips = 0;
  for (const auto& e : d.take_events()) {
    if (e.type != DriverEventType::kSkip) continue;
    ++skips;
    EXPECT_NEAR(e.magnitude_nm, p.skip_nm_per_n * 10.0, 1e-12);
  }
  // The free spindle turns about no_load / 2π = 6.4 times in the second (less the spin-up).
  const double turns = p.no_load_rad_s / (2 * M_PI);
  EXPECT_GE(skips, static_cast<int>(p.recess_lobes * (turns - 0.5)));
  EXPECT_LE(skips, static_cast<int>(p.recess_lobes * turns) + 1);
  d.step(1.0, dt, true, 10.0);
  EXPECT_EQ(d.state().skating_s, 0.0);
  EXPECT_TRUE(d.engaged());
  for (int k = 1; k < 5000 && !d.state().released; ++k) d.step(1.0 + k * dt, dt, true, 15.0);
  ASSERT_TRUE(d.state().released);
  d.step(6.0, dt, false, 10.0);
  EXPECT_EQ(d.state().clutch, ClutchState::kFree);
}

TEST(DriverModel, PushToStartNeedsAxialForce) {
  DriverModel d(params(0.9), 3);
  for (int k = 0; k < 500; ++k) d.step(k * 0.001, 0.001, true, 1.0);
  EXPECT_FALSE(d.state().motor_on);
  EXPECT_FALSE(d.engaged());
  d.step(0.5, 0.001, true, 5.0);
  EXPECT_TRUE(d.state().motor_on);
  EXPECT_TRUE(d.engaged());
}

TEST(TactileModel, SampleTimesBaselineAndPressure) {
  TactileConfig c;
  c.rate_hz = 1000.0;
  TactileModel m(c, 7);
  TactileDrive drive;
  std::vector<float> samples;
  std::vector<double> times;
  m.advance(-1.0, 0.0, drive, {}, samples, times);
  ASSERT_EQ(times.size(), 1u);
  for (int k = 0; k < 100; ++k) m.advance(k * 0.001, (k + 1) * 0.001, drive, {}, samples, times);
  ASSERT_EQ(times.size(), 101u);
  ASSERT_EQ(samples.size(), 1010u);
  EXPECT_DOUBLE_EQ(times[20], 0.02);
  for (int ch = 0; ch < 10; ++ch) {
    EXPECT_GE(samples[1000 + ch], c.baseline_ut.lo - 5.0);
    EXPECT_LE(samples[1000 + ch], c.baseline_ut.hi + 5.0);
  }
  // A 10 N press at the pad centre raises the centre magnetometer far more than the others.
  const std::vector<float> before(samples.end() - 10, samples.end());
  drive.pads[0].push_back({0.0, 0.0, 10.0});
  for (int k = 100; k < 300; ++k) m.advance(k * 0.001, (k + 1) * 0.001, drive, {}, samples, times);
  const std::vector<float> after(samples.end() - 10, samples.end());
  EXPECT_GT(after[0] - before[0], 40.0);
  EXPECT_LT(std::abs(after[5] - before[5]), 5.0);  // the other pad is untouched
  for (int i = 1; i < 5; ++i) EXPECT_GT(after[0] - before[0], 2.0 * (after[i] - before[i]));
  // Quantised to the LSB.
  for (float v : after) EXPECT_NEAR(std::remainder(v, c.lsb_ut), 0.0, 1e-3);
}

/// A drive with the motor running the screw, a press near the pad centre and a bit load.
TactileDrive running_drive() {
  TactileDrive drive;
  drive.pads[0].push_back({1.0, -2.0, 4.0});
  drive.bit_axial_n = 6.0;
  drive.driver.motor_on = true;
  drive.driver.spindle_rad_s = 40.0;
  drive.driver.load_fraction = 0.3;
  drive.driver.clutch = ClutchState::kDriving;
  drive.driver.torque_nm = 0.2;
  return drive;
}

// A skate's skips ring the driver's modes: the same skin and seed with and without the driver's
// skip events differ by an impulse train of about 4 per spindle turn (the recess's lobes).
TEST(TactileModel, ASkatesSkipsRingTheDriver) {
  DriverModel driver(params(0.9), 4);
  TactileModel with(TactileConfig{}, 7);
  TactileModel without(TactileConfig{}, 7);
  std::vector<float> a, b;
  std::vector<double> ta, tb;
  TactileDrive drive;
  with.advance(-1.0, 0.0, drive, {}, a, ta);
  without.advance(-1.0, 0.0, drive, {}, b, tb);
  const double dt = 0.001;
  int skips = 0;
  for (int k = 0; k < 1000; ++k) {
    driver.step(k * dt, dt, false, 10.0);
    drive.driver = driver.state();
    const std::vector<DriverEvent> events = driver.take_events();
    skips += static_cast<int>(events.size());
    with.advance(k * dt, (k + 1) * dt, drive, events, a, ta);
    without.advance(k * dt, (k + 1) * dt, drive, {}, b, tb);
  }
  ASSERT_EQ(drive.driver.clutch, ClutchState::kSkating);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(skips, 15);
  double energy = 0.0;
  for (size_t i = 0; i < a.size(); ++i) energy += std::pow(a[i] - b[i], 2);
  const double rms_ut = std::sqrt(energy / static_cast<double>(a.size()));
  EXPECT_GT(rms_ut, 0.3) << skips << " skips";
  EXPECT_LT(rms_ut, 5.0) << skips << " skips";
}

TEST(TactileModel, ThePapersSkinKeepsItsDraws) {
  // Sample 100 of seed 7 as the model of the paper's skin (2 x 5 magnitudes) produced before
  // the simulator made other skins: Table 1 and Fig. 3 rest on these draws.
  TactileModel m(TactileConfig{}, 7);
  const TactileDrive drive = running_drive();
  std::vector<float> samples;
  std::vector<double> times;
  m.advance(-1.0, 0.0, drive, {}, samples, times);
  const std::vector<DriverEvent> detent = {{0.0505, DriverEventType::kDetent, 0.3}};
  for (int k = 0; k < 100; ++k) {
    m.advance(k * 0.001, (k + 1) * 0.001, drive, k == 50 ? detent : std::vector<DriverEvent>{},
              samples, times);
  }
  const std::vector<float> golden = {87.5999985f, 34.0499992f, 55.2000008f, 57.5999985f,
                                     82.9499969f, 61.2000008f, 36.9000015f, 57.1500015f,
                                     45.0f,       58.0499992f};
  ASSERT_EQ(samples.size(), 1010u);
  for (size_t i = 0; i < golden.size(); ++i) EXPECT_EQ(samples[1000 + i], golden[i]) << i;
}

TEST(SimConfig, SkinPatternsAndTheirErrors) {
  EXPECT_EQ(sim_tactile_geometry(TactileConfig{}), paper_tactile_geometry());
  // The paper's episodes keep their [5, 2] layout, the default one.
  const Episode header = sim_episode_header(SimConfig{}, TorqueCondition::kSufficient);
  EXPECT_EQ(header.tactile.shape, (std::vector<int64_t>{0, 2, 5}));
  ASSERT_EQ(header.tactile_layout_mm.shape, (std::vector<int64_t>{5, 2}));
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(header.tactile_layout_mm.data[2 * i], default_tactile_layout_mm()[i][0]);
    EXPECT_EQ(header.tactile_layout_mm.data[2 * i + 1], default_tactile_layout_mm()[i][1]);
  }
  TactileConfig plus;
  plus.sensors = 1;
  plus.taxels = 9;
  plus.pitch_mm = 2.0;
  const TactileGeometry p = sim_tactile_geometry(plus);
  EXPECT_EQ(p.sample_shape(), (std::vector<int64_t>{1, 9}));
  const std::vector<float> plus_layout = {0, 0, -2, 0, 2, 0, 0, -2, 0, 2, -4, 0, 4, 0, 0, -4, 0, 4};
  EXPECT_EQ(p.layout_mm, plus_layout);
  TactileConfig grid;
  grid.pattern = TaxelPattern::kGrid;
  grid.taxels = 16;
  grid.pitch_mm = 4.0;
  grid.axes = 3;
  const TactileGeometry g = sim_tactile_geometry(grid);
  EXPECT_EQ(g.sample_shape(), (std::vector<int64_t>{2, 16, 3}));
  EXPECT_FLOAT_EQ(g.layout_mm[0], -6.0f);  // row-major from (-x, -y)
  EXPECT_FLOAT_EQ(g.layout_mm[1], -6.0f);
  EXPECT_FLOAT_EQ(g.layout_mm[2], -2.0f);
  EXPECT_FLOAT_EQ(g.layout_mm[31], 6.0f);
  EXPECT_EQ(std::vector<float>(g.layout_mm.begin(), g.layout_mm.begin() + 32),
            std::vector<float>(g.layout_mm.begin() + 32, g.layout_mm.end()));

  const auto error_of = [](const std::string& key, const Json& value) -> std::string {
    Json j = to_json(SimConfig{});
    j["tactile"][key] = value;
    try {
      parse_fields<SimConfig>(JsonFields(j, "sim"));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("taxels", 6).find("sim.tactile.taxels: expected 1 + 4k"), std::string::npos)
      << error_of("taxels", 6);
  EXPECT_NE(error_of("pattern", "ring").find("\"plus\" or \"grid\""), std::string::npos);
  EXPECT_NE(error_of("pitch_mm", 12).find("sim.tactile.pitch_mm: expected taxels within the pad"),
            std::string::npos)
      << error_of("pitch_mm", 12);
  EXPECT_NE(error_of("sensors", 3).find("sim.tactile.sensors: expected 1 or 2"), std::string::npos);
  EXPECT_NE(error_of("axes", 2).find("sim.tactile.axes: expected 1"), std::string::npos);
  EXPECT_NE(error_of("rate_hz", 50).find("expected 100..20000 Hz, found 50 Hz"), std::string::npos)
      << error_of("rate_hz", 50);
  EXPECT_NE(error_of("taxels", 4000001).find("at most 1024"), std::string::npos);
  Json grid5 = to_json(SimConfig{});
  grid5["tactile"]["pattern"] = "grid";
  try {
    parse_fields<SimConfig>(JsonFields(grid5, "sim"));
    ADD_FAILURE() << "a grid of 5 taxels was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("k x k taxels"), std::string::npos) << e.what();
  }
}

TEST(TactileModel, FieldVectorsRestNormalAndShearAndTwistInThePlane) {
  TactileConfig c;
  c.sensors = 1;
  c.pattern = TaxelPattern::kGrid;
  c.taxels = 16;
  c.pitch_mm = 4.7;
  c.axes = 3;
  c.rate_hz = 400.0;
  TactileModel m(c, 11);
  EXPECT_EQ(m.geometry().values_per_sample(), 48);
  std::vector<float> samples;
  std::vector<double> times;
  TactileDrive idle;
  for (int k = 0; k < 200; ++k) m.advance(k * 0.001, (k + 1) * 0.001, idle, {}, samples, times);
  ASSERT_EQ(samples.size(), times.size() * 48);
  EXPECT_EQ(times.size(), 80u);  // 0.2 s at 400 Hz
  const std::vector<float> rest(samples.end() - 48, samples.end());
  for (int i = 0; i < 16; ++i) {
    const float x = rest[3 * i], y = rest[3 * i + 1], z = rest[3 * i + 2];
    const float norm = std::sqrt(x * x + y * y + z * z);
    EXPECT_GT(norm, c.baseline_ut.lo - 5.0);
    EXPECT_LT(norm, c.baseline_ut.hi + 5.0);
    EXPECT_GT(z / norm, 0.9) << "taxel " << i << ": the rest field is mostly normal";
  }
  // 10 N of bit load shears the pad: every taxel's in-plane field moves along shear_dir by
  // about shear_gain * 5 N (half the load).
  TactileDrive sheared;
  sheared.bit_axial_n = 10.0;
  for (int k = 200; k < 400; ++k)
    m.advance(k * 0.001, (k + 1) * 0.001, sheared, {}, samples, times);
  const std::vector<float> shear(samples.end() - 48, samples.end());
  const auto dir = m.episode_params().shear_dir;
  for (int i = 0; i < 16; ++i) {
    const double along =
        (shear[3 * i] - rest[3 * i]) * dir[0] + (shear[3 * i + 1] - rest[3 * i + 1]) * dir[1];
    EXPECT_NEAR(along, c.shear_gain_ut_per_n * 5.0, 4.0) << "taxel " << i;
  }
  // The running drive's tones twist the handle: sample-to-sample change is mostly in-plane.
  const TactileDrive running = running_drive();
  const size_t from = samples.size();
  for (int k = 400; k < 900; ++k)
    m.advance(k * 0.001, (k + 1) * 0.001, running, {}, samples, times);
  std::array<double, 3> diff2{};
  for (size_t i = from + 48; i < samples.size(); ++i) {
    diff2[(i - from) % 3] += std::pow(samples[i] - samples[i - 48], 2);
  }
  EXPECT_GT(diff2[0] + diff2[1], 4.0 * diff2[2]) << diff2[0] << " " << diff2[1] << " " << diff2[2];
}

TEST(TactileModel, TheDrivesTwistIsAcrossTheFingersInOppositeSensesOnThePads) {
  TactileConfig c;
  c.pattern = TaxelPattern::kGrid;
  c.taxels = 4;
  c.pitch_mm = 4.0;
  c.axes = 3;
  TactileModel m(c, 5);
  const auto width = static_cast<size_t>(m.geometry().values_per_sample());  // 2 x 4 x 3
  std::vector<float> samples;
  std::vector<double> times;
  const TactileDrive running = running_drive();
  for (int k = 0; k < 600; ++k) m.advance(k * 0.001, (k + 1) * 0.001, running, {}, samples, times);
  // Sample-to-sample change per axis, and summed over each pad's taxels along y, once the SA
  // has settled.
  std::array<double, 3> energy{};
  double pad_product = 0.0, pad0_energy = 0.0, pad1_energy = 0.0;
  for (size_t n = 201; n < times.size(); ++n) {
    std::array<double, 2> pad_y{};
    for (size_t v = 0; v < width; ++v) {
      const double d = samples[n * width + v] - samples[(n - 1) * width + v];
      energy[v % 3] += d * d;
      if (v % 3 == 1) pad_y[v / 12] += d;
    }
    pad_product += pad_y[0] * pad_y[1];
    pad0_energy += pad_y[0] * pad_y[0];
    pad1_energy += pad_y[1] * pad_y[1];
  }
  // Across the fingers (y) the most, normal to the pad (z) the least.
  EXPECT_GT(energy[1], 2.0 * energy[0]) << energy[0] << " " << energy[1] << " " << energy[2];
  EXPECT_GT(energy[0] + energy[1], 4.0 * energy[2]) << energy[2];
  // The two pads' y changes are anti-correlated: one face moves up as the other moves down.
  EXPECT_LT(pad_product / std::sqrt(pad0_energy * pad1_energy), -0.8);
}

TEST(UnscrewSim, SimulatesAnotherSkin) {
  SimConfig c = no_render();
  c.tactile.sensors = 1;
  c.tactile.taxels = 9;
  c.tactile.axes = 3;
  c.tactile.rate_hz = 400.0;
  UnscrewSim sim(c);
  EXPECT_EQ(sim.reset(5, TorqueCondition::kSufficient).tactile.size(), 27u);
  for (int k = 0; k < 25; ++k) sim.step(sim.home_action());
  EXPECT_EQ(sim.observation().tactile_t.size(), 8u);  // 20 ms at 400 Hz
  EXPECT_EQ(sim.observation().tactile.size(), 8u * 27u);
}

TEST(SimEpisodeHeader, AnotherSkinsEpisodeReadsBackWithItsGeometry) {
  SimConfig c = no_render();
  c.episode_s = 1.0;
  c.tactile.pattern = TaxelPattern::kGrid;
  c.tactile.taxels = 4;
  c.tactile.axes = 3;
  c.tactile.rate_hz = 250.0;
  UnscrewSim sim(c);
  Episode ep;
  run_scripted_episode(sim, 3, TorqueCondition::kSufficient, &ep);
  EXPECT_EQ(ep.tactile.shape, (std::vector<int64_t>{246, 2, 4, 3}));  // 0..0.98 s at 250 Hz
  const test::TempDir dir("skin");
  datasets::write_episode(dir.file("skin.hdf5"), ep);
  const Episode back = datasets::read_episode(dir.file("skin.hdf5"));
  EXPECT_EQ(tactile_geometry(back), sim_tactile_geometry(c.tactile));
  EXPECT_EQ(back.tactile.data, ep.tactile.data);
}

TEST(UnscrewSim, SceneLoadsAndHoldsStill) {
  UnscrewSim sim(no_render());
  const Observation& obs = sim.reset(5, TorqueCondition::kSufficient);
  EXPECT_EQ(obs.t_s, 0.0);
  EXPECT_EQ(obs.tactile.size(), 10u);
  EXPECT_TRUE(obs.images.empty());
  EXPECT_EQ(UnscrewSim::action_names().size(), 16u);
  EXPECT_EQ(UnscrewSim::action_names()[7], "left_gripper");
  const auto tcp0 = sim.tcp_pose(Arm::kLeft).pos;
  for (int k = 0; k < 25; ++k) sim.step(sim.home_action());
  EXPECT_NEAR(sim.time_s(), 0.5, 1e-9);
  EXPECT_EQ(sim.observation().tactile.size(), 20u * 10u);
  const auto tcp1 = sim.tcp_pose(Arm::kLeft).pos;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(tcp0[i], tcp1[i], 2e-3);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(sim.observation().qpos[i], sim.home_action()[i], 0.02);
  EXPECT_EQ(sim.truth().label, Affordance::kNoContact);
  EXPECT_FALSE(sim.screw_out());
  EXPECT_FALSE(sim.task_success());
  // The left gripper squeezes the driver handle: the pads read a pressure above baseline.
  Action bad = sim.home_action();
  bad[3] = std::nanf("");
  EXPECT_THROW(sim.step(bad), Error);
}

TEST(UnscrewSim, IkReachesAToolDownPose) {
  UnscrewSim sim(no_render());
  sim.reset(1, TorqueCondition::kSufficient);
  Pose target;
  target.rot = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
  const auto head = sim.screw_head_pose().pos;
  target.pos = {head[0], head[1], head[2] + 0.05};
  std::array<float, kArmJoints> q{};
  for (int j = 0; j < kArmJoints; ++j) q[j] = sim.home_action()[j];
  q = sim.solve_ik(Arm::kLeft, target, q, 100);
  Action a = sim.home_action();
  for (int j = 0; j < kArmJoints; ++j) a[j] = q[j];
  for (int k = 0; k < 50; ++k) sim.step(a);
  const Pose p = sim.tcp_pose(Arm::kLeft);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.pos[i], target.pos[i], 1.5e-3);
  EXPECT_LT(p.rot[8], -0.99);  // tool z points down
}

/// Brings the bit down `offset_mm` off the screw axis (in world x) and presses it 5 mm below the
/// head top, as an engage that missed the centre; returns the truth after 0.6 s of pressing.
/// (The tool points straight down; the press itself deflects the arm sideways.)
SimTruth press_off_axis(bool recess, double offset_mm) {
  SimConfig c = no_render();
  c.screw_recess = recess;
  UnscrewSim sim(c);
  sim.reset(2, TorqueCondition::kInsufficient);  // the clutch slips: the screw stays put
  const auto head = sim.screw_head_pose().pos;
  std::array<float, kArmJoints> q{};
  for (int j = 0; j < kArmJoints; ++j) q[j] = sim.home_action()[j];
  Action a = sim.home_action();
  for (const auto& [height_m, steps] : {std::pair{0.012, 60}, {0.002, 20}, {-0.005, 30}}) {
    Pose target;
    target.rot = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
    target.pos = {head[0] + offset_mm * 1e-3, head[1], head[2] + height_m};
    q = sim.solve_ik(Arm::kLeft, target, q, 100);
    for (int j = 0; j < kArmJoints; ++j) a[j] = q[j];
    for (int k = 0; k < steps; ++k) sim.step(a);
  }
  return sim.truth();
}

// sim.screw_recess: the walls push a bit that comes down 2 mm off the axis into the seat, and
// hold it within their 1.0 mm of play; on the flat head the same press slides off the axis.
TEST(UnscrewSim, RecessGuidesAnOffAxisBitIntoTheSeat) {
  const SimTruth flat = press_off_axis(false, 2.0);
  EXPECT_FALSE(flat.seated);
  EXPECT_TRUE(flat.bit.head_contact);
  EXPECT_GT(flat.bit.lateral_m, 1.5e-3);
  EXPECT_EQ(unseated_reasons(flat.bit), std::vector<std::string>{"off the axis"});
  for (const double offset_mm : {2.0, 0.0}) {
    const SimTruth guided = press_off_axis(true, offset_mm);
    EXPECT_TRUE(guided.seated) << offset_mm << " mm off: " << guided.bit.lateral_m << " m";
    EXPECT_LT(guided.bit.lateral_m, 1.2e-3) << offset_mm << " mm off";
  }
}

// The shipped trajectory is what the recorder gives today, in the runtime's format, and the
// runtime's player replays it on the simulator's 16 action dims.
TEST(Recovery, ShippedFileMatchesTheRecorderAndReplays) {
  const runtime::RecoveryTrajectory file =
      runtime::load_recovery_trajectory(default_recovery_path());
  const runtime::RecoveryTrajectory fresh = record_recovery_trajectory(no_render());
  EXPECT_EQ(file.joints, fresh.joints);
  EXPECT_EQ(file.description, fresh.description);
  ASSERT_EQ(file.waypoints.size(), fresh.waypoints.size());
  for (size_t k = 0; k < file.waypoints.size(); ++k) {
    for (int i = 0; i < 8; ++i) EXPECT_NEAR(file.waypoints[k][i], fresh.waypoints[k][i], 1e-3);
  }
  // Saved and read back, the recording is the same to the file's 1e-6 rounding.
  const test::TempDir scratch("recovery");
  runtime::save_recovery_trajectory(scratch.file("r.json"), fresh);
  const runtime::RecoveryTrajectory back =
      runtime::load_recovery_trajectory(scratch.file("r.json"));
  ASSERT_EQ(back.waypoints.size(), fresh.waypoints.size());
  EXPECT_NEAR(back.waypoints.back()[3], fresh.waypoints.back()[3], 1e-6);
  Action current{};
  for (int i = 0; i < 16; ++i) current[i] = 0.1f * static_cast<float>(i);
  runtime::RecoveryPlayer player(
      &file, runtime::recovery_action_indices(file, UnscrewSim::action_names(), "test"),
      kActionDim);
  player.start(current.data());
  Action first{};
  player.next(first.data());
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(first[i], current[i], 0.05);
  for (int i = 8; i < 16; ++i) EXPECT_EQ(first[i], current[i]);
  Action last = first;
  while (!player.done()) player.next(last.data());
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(last[i], file.waypoints.back()[i], 1e-5);
  write_file_atomic(scratch.file("sim.json"), R"({"episode_s": 15.0, "render": false})");
  EXPECT_THROW(runtime::load_recovery_trajectory(scratch.file("sim.json")), Error);
}

}  // namespace
}  // namespace craft::sim
