# scripts/reproduce_fig3.sh at smoke size, from configs/fig3.
add_test(NAME scripts.reproduce_fig3_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_fig3_smoke.sh $<TARGET_FILE:craft_cli>)
set_tests_properties(scripts.reproduce_fig3_smoke PROPERTIES LABELS "slow;sim" TIMEOUT 1500 COST 200
                     ENVIRONMENT "${CRAFT_TEST_ENVIRONMENT};EGL_PLATFORM=surfaceless")
# scripts/reproduce_skating.sh at smoke size, from configs/skating.
add_test(NAME scripts.reproduce_skating_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_skating_smoke.sh $<TARGET_FILE:craft_cli>)
set_tests_properties(scripts.reproduce_skating_smoke PROPERTIES LABELS "slow;sim" TIMEOUT 900 COST 60
                     ENVIRONMENT "${CRAFT_TEST_ENVIRONMENT};EGL_PLATFORM=surfaceless")
# scripts/reproduce_unfastening.sh at smoke size, on cycles in the data set's format.
add_test(NAME scripts.reproduce_unfastening_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_unfastening_smoke.sh $<TARGET_FILE:craft_cli>)
set_tests_properties(scripts.reproduce_unfastening_smoke PROPERTIES LABELS slow TIMEOUT 900 COST 60
                     ENVIRONMENT "${CRAFT_TEST_ENVIRONMENT}")
