#pragma once
// `craft transform`: readable pictures of an episode's mechanoreceptor transform, plus the exact
// tensors the estimator and policy get. OpenCV stays inside render.cpp.

#include <cstdint>
#include <string>
#include <vector>

#include "domain/episode.h"
#include "signals/tactile.h"

namespace craft::viz {

struct TransformRenderReport {
  int64_t step = 0;                ///< the control step rendered
  std::vector<std::string> files;  ///< every file written, in order
};

/// Writes into out_dir (created):
///   step<T>_sa.png          SA maps of both sensors (mm axes, magnetometer marks, colour bar)
///   step<T>_ra.png          RA1/RA2 4-frame scalogram stacks of both sensors (Hz and s axes,
///                           colour bar)
///   timeline.png            Fig. 4-like: tactile magnitudes, RA1 and RA2 scalogram strips of
///                           the left sensor (every frame), the affordance labels
///   step<T>_scalograms.npy  [G*2*k, F, W], step<T>_bandpassed.npy [G, 2, L],
///   step<T>_sa.npy [I, H, W]  exactly TactileEpisodeTransform::step(T), for G RA groups
///   ra1_freqs_hz.npy, ra2_freqs_hz.npy  [num_scales] row frequencies before resampling to F
///   timeline_frames.npy     [num_frames, G, 2, F, W] every frame of the episode
/// step < 0 picks the step whose RA1 band-passed history (every group) has the most energy.
/// Error, naming `source` (the episode's file), when the episode has no tactile data, the
/// config does not fit it or step is out of range.
TransformRenderReport render_transform(const Episode& episode,
                                       const signals::TactileTransformConfig& config,
                                       const std::string& out_dir, int64_t step = -1,
                                       const std::string& source = "episode");

}  // namespace craft::viz
