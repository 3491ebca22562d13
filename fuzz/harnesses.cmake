# What the fuzz build (fuzz/CMakeLists.txt) and the replay test (tests/fuzz) share.
# fuzz_episode_file (HDF5 bytes) is for sessions by hand: Debian's libhdf5 crashes on some
# malformed files inside the library, which CRAFT cannot fix (docs/fuzzing.md).
set(CRAFT_FUZZ_HARNESSES fuzz_episode fuzz_episode_file fuzz_npy fuzz_config fuzz_bundle
                         fuzz_runtime_step)
# fuzz_runtime_step steps the bundle of this fuzz_bundle seed (scripts/fuzz_corpus.py).
set(CRAFT_FUZZ_DEFINITIONS
    CRAFT_FUZZ_BUNDLE_SEED="${PROJECT_SOURCE_DIR}/fuzz/corpus/fuzz_bundle/bundle_fixed")
