# What the fuzz build (fuzz/CMakeLists.txt) and the replay test (tests/fuzz) share.
set(CRAFT_FUZZ_HARNESSES fuzz_episode fuzz_npy fuzz_config fuzz_bundle fuzz_runtime_step)
# fuzz_runtime_step steps the bundle of this fuzz_bundle seed (scripts/fuzz_corpus.py).
set(CRAFT_FUZZ_DEFINITIONS
    CRAFT_FUZZ_BUNDLE_SEED="${PROJECT_SOURCE_DIR}/fuzz/corpus/fuzz_bundle/bundle_fixed")
