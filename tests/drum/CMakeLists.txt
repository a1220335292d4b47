# drum/ tests: scene parsing and validation, the CLI's errors, the run driver, impact recording.
millsound_add_test(test_drum_scene SOURCES test_scene.cpp LIBS millsound::drum)
if(TARGET millsound_cli)
  millsound_add_test(test_drum_cli SOURCES test_cli.cpp LIBS millsound::drum)
  add_dependencies(test_drum_cli millsound_cli)
  target_compile_definitions(test_drum_cli PRIVATE MILLSOUND_CLI="$<TARGET_FILE:millsound_cli>")
endif()
millsound_add_test(test_drum_run SOURCES test_run.cpp LIBS millsound::drum)
