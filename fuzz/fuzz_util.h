#pragma once
// What the harnesses share: a scratch folder per process (the readers under test take paths),
// a reader of the fuzzer's bytes, and the entry point.
//
// Each harness is one function `int name(const uint8_t* data, size_t size)`. CRAFT_FUZZ_ENTRY
// makes it the libFuzzer entry point in the fuzz build (CRAFT_FUZZ_LIBFUZZER); the normal test
// suite links the same functions into tests/fuzz's replay of the corpora and regressions.
//
// A harness catches what the library documents as refusing bad input (craft::Error and its
// subclasses); anything else escaping is a bug and reaches the fuzzer as a crash.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace craft::fuzz {

/// A folder under $TMPDIR made on first use and removed at exit, with the process id in its
/// name so parallel fuzzer jobs do not share files.
const std::string& scratch_dir();

/// Writes `size` bytes to scratch_dir()/name, replacing it; returns the path.
std::string write_scratch_file(const std::string& name, const uint8_t* data, size_t size);
std::string write_scratch_file(const std::string& name, const std::string& bytes);

/// Consumes the fuzzer's bytes front to back; past the end every read gives zeros.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  size_t left() const { return size_ - pos_; }
  uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  uint32_t u32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(u8()) << (8 * i);
    return v;
  }
  /// Up to `n` bytes (fewer at the end).
  std::string bytes(size_t n) {
    n = n < left() ? n : left();
    std::string out(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return out;
  }
  /// The raw bits of a float or double, so NaN, Inf and huge values come up as often as any.
  template <class T>
  T raw() {
    uint8_t buf[sizeof(T)] = {};
    for (size_t i = 0; i < sizeof(T); ++i) buf[i] = u8();
    T v;
    std::memcpy(&v, buf, sizeof(T));
    return v;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

/// A bundle folder as one fuzzer input (scripts/fuzz_corpus.py writes them): a flags byte, then
/// per file a u8 name length, the name (a relative path), a u32 little-endian size and the bytes.
/// Names that could leave the folder are skipped; sizes past the end are cut short.
struct PackedBundle {
  bool fix_checksums = false;  ///< flags bit 0: rewrite the manifest's sha256 of every file
  std::vector<std::pair<std::string, std::string>> files;  ///< name, bytes
};
PackedBundle unpack_bundle(const uint8_t* data, size_t size);

/// Writes `pack` into `dir` (emptied first). With fix_checksums, and a manifest.json that is a
/// JSON object with a "files" object, every listed file that exists gets its true sha256, so
/// that the input reaches the parsers behind the checksum check.
void write_bundle(const PackedBundle& pack, const std::string& dir);

/// The episode file at `path` through every reader: inspect_episode (which lists problems
/// instead of throwing), read_episode with and without images, then the in-memory checks.
void read_episode_every_way(const std::string& path);

/// The whole file at `path`; std::runtime_error when unreadable.
std::string read_whole_file(const std::string& path);

}  // namespace craft::fuzz

#ifdef CRAFT_FUZZ_LIBFUZZER
#define CRAFT_FUZZ_ENTRY(fn)                                                \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    return fn(data, size);                                                  \
  }
#else
#define CRAFT_FUZZ_ENTRY(fn)
#endif
