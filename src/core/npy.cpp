// .npy reader/writer (owned by the signals work).
