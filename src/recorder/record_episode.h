#pragma once
// An episode held in memory, written through the recorder as a robot would have recorded it:
// its streams appended in time order, then closed with its labels. craft generate writes its
// episodes this way, so every generated episode exercises the recorder.

#include <string>

#include "domain/episode.h"

namespace craft::recorder {

/// Validates `episode` (it needs control-step times, and tactile times with tactile data), then
/// records it to `path` atomically (a temporary file, renamed once closed). EpisodeError for an
/// invalid episode, Error when the recorder fails.
void record_episode(const std::string& path, const Episode& episode, int image_gzip_level = 1);

}  // namespace craft::recorder
