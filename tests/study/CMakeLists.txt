# The paper's study: sweeps (expansion, shards, resume, failures), the Eq. 6 fit through the study code,
# regimes, the report and its figures, and the sweep/report/predict commands.
millsound_add_test(study_tests SOURCES test_sweep.cpp test_analysis.cpp test_report.cpp test_windows.cpp test_replicates.cpp test_protocol.cpp test_estimators.cpp LIBS millsound::millsound)
target_include_directories(study_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# the CLI tests run the real `millsound` binary
add_dependencies(study_tests millsound_cli)
target_compile_definitions(study_tests PRIVATE MILLSOUND_CLI="$<TARGET_FILE:millsound_cli>")
