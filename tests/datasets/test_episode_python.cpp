// Interoperability with h5py (Debian's python3-h5py): files ACT's own scripts would write load
// here, and files written here read in Python with the types ACT expects.

#include <gtest/gtest.h>

#include <fstream>

#include "datasets/episode.h"
#include "test_util.h"

namespace craft {
namespace {

using test::TempDir;

class EpisodePython : public ::testing::Test {
 protected:
  void SetUp() override { CRAFT_REQUIRE_PYTHON("numpy h5py"); }
  test::CommandResult python(const TempDir& dir, const std::string& script) {
    const std::string path = dir.file("script.py");
    std::ofstream(path) << script;
    return test::run_command("/usr/bin/python3 " + path);
  }
};

TEST_F(EpisodePython, ReadsAnActFileWrittenByH5py) {
  TempDir dir;
  // The layout of tonyzhaozh/act record_sim_episodes.py: attrs['sim'], qpos/qvel [T, 14],
  // images/<cam> uint8 [T, 480, 640, 3] (smaller here), action [T, 14], all float32.
  const auto r = python(dir, R"(
import h5py, numpy as np
T = 7
with h5py.File(')" + dir.file("episode_0.hdf5") +
                                 R"(', 'w', rdcc_nbytes=1024**2*2) as root:
    root.attrs['sim'] = True
    obs = root.create_group('observations')
    image = obs.create_group('images')
    image.create_dataset('top', (T, 12, 16, 3), dtype='uint8', chunks=(1, 12, 16, 3))
    obs.create_dataset('qpos', (T, 14))
    obs.create_dataset('qvel', (T, 14))
    root.create_dataset('action', (T, 14))
    root['/observations/qpos'][...] = np.arange(T * 14, dtype=np.float32).reshape(T, 14)
    root['/observations/images/top'][...] = 200
)");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Episode ep = datasets::read_episode(dir.file("episode_0.hdf5"));
  EXPECT_TRUE(ep.sim);
  EXPECT_EQ(ep.craft_format, 0);
  EXPECT_DOUBLE_EQ(ep.control_rate_hz, 50.0);
  EXPECT_EQ(ep.qpos.shape, (std::vector<int64_t>{7, 14}));
  EXPECT_FLOAT_EQ(ep.qpos.data[15], 15.0f);
  EXPECT_EQ(ep.images.at("top").shape, (std::vector<int64_t>{7, 12, 16, 3}));
  EXPECT_EQ(ep.images.at("top").data[100], 200);
  EXPECT_FALSE(ep.has_tactile());
}

TEST_F(EpisodePython, FilesWrittenHereReadInH5py) {
  TempDir dir;
  const std::string path = dir.file("episode_0.hdf5");
  Episode ep = test::make_episode(10, 1000.0);
  datasets::write_episode(path, ep);
  const auto r = python(dir, R"(
import h5py, numpy as np
with h5py.File(')" + path + R"(', 'r') as f:
    assert f.attrs['sim'] == True and isinstance(f.attrs['sim'], np.bool_), repr(f.attrs['sim'])
    assert int(f.attrs['craft_format']) == 1
    assert float(f.attrs['tactile_rate_hz']) == 1000.0
    tc = f.attrs['torque_condition']
    tc = tc.decode() if isinstance(tc, bytes) else tc
    assert tc == 'sufficient', tc
    assert f['/observations/qpos'].dtype == np.float32 and f['/observations/qpos'].shape == (10, 16)
    assert f['/observations/tactile'].shape == (200, 2, 5)
    assert f['/observations/images/global'].dtype == np.uint8
    assert f['/labels/affordance'].dtype == np.uint8
    print(float(f['/observations/qpos'][3, 4]), float(f['/observations/tactile'][17, 1, 3]))
)");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  float a = 0, b = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str(), "%f %f", &a, &b), 2) << r.out;
  EXPECT_FLOAT_EQ(a, ep.qpos.data[3 * 16 + 4]);
  EXPECT_FLOAT_EQ(b, ep.tactile.data[17 * 10 + 5 + 3]);
}

}  // namespace
}  // namespace craft
