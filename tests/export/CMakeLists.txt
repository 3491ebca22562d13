craft_add_test(test_export_config SOURCES test_export_config.cpp LABELS unit)
# ONNX export (docs/export.md): trains two estimators and two policies, runs ONNX Runtime under
# node on the exported files and the robot-side example on an ONNX-only bundle.
craft_add_test(test_onnx_export SOURCES test_onnx_export.cpp LABELS slow COST 250)
target_compile_definitions(test_onnx_export
                           PRIVATE CRAFT_REPLAY_PATH="$<TARGET_FILE:craft_runtime_replay>")
add_dependencies(test_onnx_export craft_runtime_replay)
