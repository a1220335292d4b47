# drum/ tests: scene parsing and validation, the CLI's errors, the run driver, impact recording, single contacts, the script runner.
millsound_add_test(test_drum_scene SOURCES test_scene.cpp LIBS millsound::drum)
millsound_add_test(test_drum_run SOURCES test_run.cpp LIBS millsound_drum_internals)
millsound_add_test(test_drum_bed SOURCES test_bed.cpp LIBS millsound_drum_internals)
millsound_add_test(test_drum_single_contact SOURCES test_single_contact.cpp LIBS millsound_drum_internals)
millsound_add_test(test_drum_script SOURCES test_script.cpp LIBS millsound::drum)
# tests that drive the real command line: they need the millsound executable built and its path
if(TARGET millsound_cli)
  foreach(t cli cli_resume)
    millsound_add_test(test_drum_${t} SOURCES test_${t}.cpp LIBS millsound::drum)
    add_dependencies(test_drum_${t} millsound_cli)
    target_compile_definitions(test_drum_${t} PRIVATE MILLSOUND_CLI="$<TARGET_FILE:millsound_cli>")
  endforeach()
endif()
