craft_add_test(test_core SOURCES test_config.cpp test_fs.cpp test_text.cpp test_compute.cpp
              test_progress.cpp test_worker_thread.cpp test_loop_pacer.cpp test_process.cpp
              LABELS unit)
