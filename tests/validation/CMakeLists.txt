# drum/validation/ tests: the Chung & Ooi suite as a library call and as `millsound validate`.
millsound_add_test(test_validation SOURCES test_chung_ooi.cpp LIBS millsound::validation)
if(TARGET millsound_cli)
  millsound_add_test(test_validation_cli SOURCES test_validate_cli.cpp LIBS nlohmann_json::nlohmann_json)
  add_dependencies(test_validation_cli millsound_cli)
  target_compile_definitions(test_validation_cli PRIVATE MILLSOUND_CLI="$<TARGET_FILE:millsound_cli>")
endif()
