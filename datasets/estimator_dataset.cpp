#include "datasets/estimator_dataset.h"

#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "core/fs.h"
#include "core/progress.h"

namespace craft::datasets {

namespace {

constexpr const char* kCacheMagic = "CRAFT-ESTIMATOR-CACHE-1";

uint64_t fnv1a(const std::string& text) {
  uint64_t h = 1469598103934665603ULL;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// Episodes are identified by name, size and modification time: a regenerated dataset gets a
// new cache entry instead of stale samples.
Json file_identity(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) throw Error(path + ": cannot stat: " + std::strerror(errno));
  return {base_name(path), static_cast<int64_t>(st.st_size),
          static_cast<int64_t>(st.st_mtim.tv_sec), static_cast<int64_t>(st.st_mtim.tv_nsec)};
}

std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

Episode read_tactile_episode(const std::string& path, EpisodeSummary* summary = nullptr) {
  EpisodeReadOptions options;
  options.images = false;
  std::lock_guard<std::mutex> lock(hdf5_mutex());
  return read_episode(path, options, summary);
}

struct Pick {
  int32_t episode;  ///< index into the requested episode list
  int32_t step;
};

template <typename T>
void write_raw(std::ofstream& out, const std::vector<T>& v) {
  out.write(reinterpret_cast<const char*>(v.data()),
            static_cast<std::streamsize>(v.size() * sizeof(T)));
}

template <typename T>
void read_raw(std::ifstream& in, std::vector<T>& v, size_t n) {
  v.resize(n);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

void save_cache(const std::string& path, const estimator::EstimatorSamples& s, const Json& key) {
  AtomicOutput output(path);
  {
    std::ofstream out(output.temp_path(), std::ios::binary);
    const Json header = {{"key", key},
                         {"sample_shape", s.sample_shape},
                         {"size", s.size()},
                         {"episode_names", s.episode_names}};
    out << kCacheMagic << "\n" << header.dump() << "\n";
    write_raw(out, s.labels);
    write_raw(out, s.episode);
    write_raw(out, s.step);
    write_raw(out, s.data);
    if (!out) throw Error(path + ": cannot write the sample cache");
  }
  output.commit();
}

bool load_cache(const std::string& path, const Json& key, estimator::EstimatorSamples& s) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string magic;
  std::string header_line;
  std::getline(in, magic);
  std::getline(in, header_line);
  if (magic != kCacheMagic) return false;
  Json header;
  try {
    header = Json::parse(header_line);
  } catch (const Json::exception&) {
    return false;
  }
  if (header.value("key", Json()) != key) return false;
  s.sample_shape = header.at("sample_shape").get<std::vector<int64_t>>();
  s.episode_names = header.at("episode_names").get<std::vector<std::string>>();
  const size_t n = header.at("size").get<size_t>();
  read_raw(in, s.labels, n);
  read_raw(in, s.episode, n);
  read_raw(in, s.step, n);
  read_raw(in, s.data, n * static_cast<size_t>(s.sample_size()));
  // A truncated cache reads short: recompute rather than train on garbage.
  return static_cast<bool>(in) && in.peek() == std::char_traits<char>::eof();
}

void copy_output(const signals::TactileStepOutput& out, estimator::EstimatorInput input,
                 const std::vector<int64_t>& shape, float* dst, const std::string& file) {
  const NdArray<float>& src =
      input == estimator::EstimatorInput::kScalograms ? out.scalograms : out.bandpassed;
  const int64_t expected = NdArray<float>::count(shape);
  if (src.size() != expected) {
    throw Error(file + ": the tactile transform gives " + shape_string(src.shape) +
                " per step, expected " + shape_string(shape) +
                " like the other episodes (mixed tactile rates in one dataset?)");
  }
  std::copy(src.data.begin(), src.data.end(), dst);
}

}  // namespace

std::vector<EstimatorEpisodeInfo> scan_estimator_episodes(const std::string& data_dir,
                                                          const std::vector<std::string>& only) {
  std::vector<EstimatorEpisodeInfo> infos;
  std::vector<std::pair<std::string, TactileGeometry>> geometries;
  std::vector<std::pair<std::string, RobotDescription>> robots;
  for (const auto& path : list_episode_files(data_dir)) {
    if (!only.empty() && std::find(only.begin(), only.end(), base_name(path)) == only.end()) {
      continue;
    }
    EpisodeSummary summary;
    const Episode e = read_tactile_episode(path, &summary);
    if (!e.has_tactile())
      throw Error(path + ": /observations/tactile: expected tactile data, found none");
    if (e.labels.empty())
      throw Error(path + ": /labels: expected per-step affordance labels, found none");
    EstimatorEpisodeInfo info;
    info.name = base_name(path);
    info.path = path;
    info.torque_condition = e.torque_condition;
    info.control_rate_hz = e.control_rate_hz;
    info.tactile_rate_hz = e.tactile_rate_hz;
    info.geometry = tactile_geometry(e);
    info.labels = e.labels;
    info.times_s = e.t;
    if (info.times_s.empty()) {
      for (int64_t t = 0; t < e.num_steps(); ++t) {
        info.times_s.push_back(static_cast<double>(t) / e.control_rate_hz);
      }
    }
    info.step_ends = tactile_step_ends(e);
    info.robot = summary.robot;
    info.command_ranges = episode_command_ranges(e);
    geometries.emplace_back(path, info.geometry);
    robots.emplace_back(path, info.robot);
    infos.push_back(std::move(info));
  }
  if (!geometries.empty()) require_one_tactile_geometry(data_dir, geometries);
  if (!robots.empty()) require_one_robot(data_dir, robots);
  return infos;
}

int64_t first_complete_step(const EstimatorEpisodeInfo& info,
                            const signals::TactileTransformConfig& config) {
  // Resolving with the path first names the episode when its rate conflicts with the config.
  config.resolved(info.tactile_rate_hz, info.path);
  const int64_t need = estimator::complete_history_samples(config, info.tactile_rate_hz);
  const auto it = std::lower_bound(info.step_ends.begin(), info.step_ends.end(), need);
  return static_cast<int64_t>(it - info.step_ends.begin());
}

namespace {

using EpisodeInfos = std::vector<const EstimatorEpisodeInfo*>;

/// The split's episodes, in the split's order.
EpisodeInfos choose_episodes(const std::vector<EstimatorEpisodeInfo>& infos,
                             const std::vector<std::string>& episodes, const std::string& what) {
  std::map<std::string, const EstimatorEpisodeInfo*> by_name;
  for (const auto& info : infos) by_name[info.name] = &info;
  EpisodeInfos chosen;
  for (const auto& name : episodes) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) {
      throw Error(what + ": episode '" + name + "' (from the split) is not in the data folder");
    }
    chosen.push_back(it->second);
  }
  if (chosen.empty()) throw Error(what + ": no episodes on this side of the split");
  return chosen;
}

/// Which (episode, step) pairs, sorted by episode and step: per class, a seeded sample of up to
/// windows_per_class steps; otherwise every step at least val_stride_s after the last one taken.
std::vector<Pick> pick_steps(const EpisodeInfos& chosen,
                             const signals::TactileTransformConfig& config, bool per_class,
                             const EstimatorSampling& sampling, const std::string& what) {
  std::vector<Pick> picks;
  if (per_class) {
    std::vector<std::vector<Pick>> candidates(kNumAffordances);
    for (size_t e = 0; e < chosen.size(); ++e) {
      const auto& info = *chosen[e];
      for (int64_t t = first_complete_step(info, config);
           t < static_cast<int64_t>(info.labels.size()); ++t) {
        candidates[info.labels[static_cast<size_t>(t)]].push_back(
            {static_cast<int32_t>(e), static_cast<int32_t>(t)});
      }
    }
    for (int label = 0; label < kNumAffordances; ++label) {
      auto& c = candidates[static_cast<size_t>(label)];
      std::mt19937_64 rng(sampling.seed * 1000003ULL + static_cast<uint64_t>(label));
      const size_t take = std::min(c.size(), static_cast<size_t>(sampling.windows_per_class));
      // Partial Fisher-Yates: the first `take` entries become a seeded sample without
      // replacement, independent of the standard library.
      for (size_t i = 0; i < take; ++i) {
        const size_t j = i + static_cast<size_t>(rng() % (c.size() - i));
        std::swap(c[i], c[j]);
      }
      picks.insert(picks.end(), c.begin(), c.begin() + static_cast<std::ptrdiff_t>(take));
    }
  } else {
    for (size_t e = 0; e < chosen.size(); ++e) {
      const auto& info = *chosen[e];
      double next_s = -1e300;
      for (int64_t t = first_complete_step(info, config);
           t < static_cast<int64_t>(info.labels.size()); ++t) {
        const double time = info.times_s[static_cast<size_t>(t)];
        if (time >= next_s - 1e-9) {
          picks.push_back({static_cast<int32_t>(e), static_cast<int32_t>(t)});
          next_s = time + sampling.val_stride_s;
        }
      }
    }
  }
  std::sort(picks.begin(), picks.end(), [](const Pick& a, const Pick& b) {
    return a.episode != b.episode ? a.episode < b.episode : a.step < b.step;
  });
  if (picks.empty()) {
    throw Error(what + ": no samples (every episode is shorter than the transform's history of " +
                "signals.frame_length_s and num_frames)");
  }
  return picks;
}

/// What the cached samples depend on: the input, the transform, the files and the sampling.
Json cache_key(const EpisodeInfos& chosen, const signals::TactileTransformConfig& config,
               estimator::EstimatorInput input, bool per_class, const EstimatorSampling& sampling) {
  Json files = Json::array();
  for (const auto* info : chosen) files.push_back(file_identity(info->path));
  return {{"input", input == estimator::EstimatorInput::kScalograms ? "scalograms" : "bandpassed"},
          {"signals", to_json(config)},
          {"files", files},
          {"per_class", per_class},
          {"windows_per_class", sampling.windows_per_class},
          {"val_stride_s", sampling.val_stride_s},
          {"seed", sampling.seed}};
}

/// Fills s.data with the transform's output at every pick, one episode at a time on
/// sampling.workers threads; rethrows the first error any of them met.
void transform_picks(const EpisodeInfos& chosen, const std::vector<Pick>& picks,
                     const signals::TactileTransformConfig& config, estimator::EstimatorInput input,
                     const EstimatorSampling& sampling, const std::string& what,
                     estimator::EstimatorSamples& s) {
  const int64_t sample_size = s.sample_size();
  s.data.assign(static_cast<size_t>(s.size() * sample_size), 0.0f);
  // Picks are sorted by episode: [begin, end) ranges per episode.
  std::vector<std::pair<size_t, size_t>> ranges;
  for (size_t i = 0; i < picks.size();) {
    size_t j = i;
    while (j < picks.size() && picks[j].episode == picks[i].episode) ++j;
    ranges.emplace_back(i, j);
    i = j;
  }
  Progress progress(what + " transform", static_cast<int64_t>(ranges.size()), "episode",
                    sampling.progress);
  std::atomic<size_t> next{0};
  std::atomic<int64_t> done{0};
  std::mutex error_mutex;
  std::string first_error;
  std::mutex progress_mutex;
  auto worker = [&]() {
    signals::TactileStepOutput out;
    for (size_t r = next++; r < ranges.size(); r = next++) {
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error.empty()) return;
      }
      try {
        const auto [begin, end] = ranges[r];
        const auto* info = chosen[static_cast<size_t>(picks[begin].episode)];
        const Episode episode = read_tactile_episode(info->path);
        const signals::TactileEpisodeTransform transform(episode, config, info->path);
        for (size_t i = begin; i < end; ++i) {
          transform.step(picks[i].step, out);
          copy_output(out, input, s.sample_shape,
                      s.data.data() + i * static_cast<size_t>(sample_size), info->path);
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.empty()) first_error = e.what();
        return;
      }
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress.update(++done);
    }
  };
  const int workers = std::max(1, std::min<int>(sampling.workers, static_cast<int>(ranges.size())));
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (!first_error.empty()) throw Error(first_error);
  progress.finish();
}

}  // namespace

estimator::EstimatorSamples build_estimator_samples(const std::vector<EstimatorEpisodeInfo>& infos,
                                                    const std::vector<std::string>& episodes,
                                                    const signals::TactileTransformConfig& config,
                                                    estimator::EstimatorInput input, bool per_class,
                                                    const EstimatorSampling& sampling,
                                                    const std::string& what) {
  const EpisodeInfos chosen = choose_episodes(infos, episodes, what);
  const std::vector<Pick> picks = pick_steps(chosen, config, per_class, sampling, what);

  estimator::EstimatorSamples s;
  s.sample_shape =
      estimator::estimator_sample_shape(config, chosen.front()->tactile_rate_hz,
                                        chosen.front()->geometry, input, chosen.front()->path);
  for (const auto* info : chosen) s.episode_names.push_back(info->name);
  for (const auto& p : picks) {
    s.labels.push_back(chosen[static_cast<size_t>(p.episode)]->labels[static_cast<size_t>(p.step)]);
    s.episode.push_back(p.episode);
    s.step.push_back(p.step);
  }

  Json key = Json::object();
  std::string cache_path;
  if (!sampling.cache_dir.empty()) {
    key = cache_key(chosen, config, input, per_class, sampling);
    char name[64];
    std::snprintf(name, sizeof name, "/estimator-%016llx.bin",
                  static_cast<unsigned long long>(fnv1a(key.dump())));
    cache_path = sampling.cache_dir + name;
    estimator::EstimatorSamples cached;
    if (load_cache(cache_path, key, cached) && cached.labels == s.labels && cached.step == s.step) {
      return cached;
    }
  }

  transform_picks(chosen, picks, config, input, sampling, what, s);
  if (!cache_path.empty()) {
    make_dirs(sampling.cache_dir);
    save_cache(cache_path, s, key);
  }
  return s;
}

estimator::EstimatorSamples episode_step_samples(const EstimatorEpisodeInfo& info,
                                                 const signals::TactileTransformConfig& config,
                                                 estimator::EstimatorInput input) {
  const Episode episode = read_tactile_episode(info.path);
  const signals::TactileEpisodeTransform transform(episode, config, info.path);
  estimator::EstimatorSamples s;
  s.sample_shape = estimator::estimator_sample_shape(config, info.tactile_rate_hz, info.geometry,
                                                     input, info.path);
  s.episode_names = {info.name};
  const int64_t steps = transform.num_steps();
  const size_t sample_size = static_cast<size_t>(s.sample_size());
  s.data.assign(static_cast<size_t>(steps) * sample_size, 0.0f);
  signals::TactileStepOutput out;
  for (int64_t t = 0; t < steps; ++t) {
    transform.step(t, out);
    copy_output(out, input, s.sample_shape, s.data.data() + static_cast<size_t>(t) * sample_size,
                info.path);
    s.labels.push_back(info.labels[static_cast<size_t>(t)]);
    s.episode.push_back(0);
    s.step.push_back(static_cast<int32_t>(t));
  }
  return s;
}

}  // namespace craft::datasets
