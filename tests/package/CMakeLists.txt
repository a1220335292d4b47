# Installs millsound into a scratch prefix, then builds and runs a tiny consumer project against the
# installed package with find_package(millsound) — the path an embedding tool takes.
set(prefix ${CMAKE_BINARY_DIR}/package-test/prefix)
set(consumer_build ${CMAKE_BINARY_DIR}/package-test/consumer-build)
add_test(NAME package.install
  COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${prefix})
# The README's library-API program, extracted from README.md at configure time (the ```cpp block under "## The
# library API: a complete program"), is built by the consumer project as written and run on the tiny CI drum.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
file(READ ${PROJECT_SOURCE_DIR}/README.md readme)
string(FIND "${readme}" "## The library API: a complete program" section)
if(section LESS 0)
  message(FATAL_ERROR "README.md has no section '## The library API: a complete program' (tests/package extracts its program)")
endif()
string(SUBSTRING "${readme}" ${section} -1 readme)
string(FIND "${readme}" "```cpp\n" open)
string(FIND "${readme}" "\n```\n" close)
if(open LESS 0 OR close LESS open)
  message(FATAL_ERROR "README.md: no ```cpp block in '## The library API: a complete program'")
endif()
math(EXPR first "${open} + 7")
math(EXPR length "${close} + 1 - ${first}")
string(SUBSTRING "${readme}" ${first} ${length} readme_program)
set(readme_example ${CMAKE_BINARY_DIR}/package-test/readme_example.cpp)
file(CONFIGURE OUTPUT ${readme_example} CONTENT "${readme_program}" @ONLY)

add_test(NAME package.configure_consumer
  COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/consumer -B ${consumer_build}
          -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DMILLSOUND_README_EXAMPLE=${readme_example})
add_test(NAME package.build_consumer COMMAND ${CMAKE_COMMAND} --build ${consumer_build})
add_test(NAME package.run_consumer COMMAND ${consumer_build}/millsound_consumer)
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP millsound_installed)
set_tests_properties(package.configure_consumer PROPERTIES FIXTURES_REQUIRED millsound_installed FIXTURES_SETUP consumer_configured)
set_tests_properties(package.build_consumer PROPERTIES FIXTURES_REQUIRED consumer_configured FIXTURES_SETUP consumer_built)
set_tests_properties(package.run_consumer PROPERTIES FIXTURES_REQUIRED consumer_built PASS_REGULAR_EXPRESSION "consumer ok")
set(readme_out ${CMAKE_BINARY_DIR}/package-test/readme_example_out)
add_test(NAME package.readme_example
  COMMAND sh -c "rm -rf '${readme_out}' && '${consumer_build}/millsound_readme_example' drum/scenes/sweeps/tiny_drum.toml '${readme_out}'"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(package.readme_example PROPERTIES FIXTURES_REQUIRED consumer_built
  PASS_REGULAR_EXPRESSION "E80 [^\n]* J, [0-9]+ impacts, [0-9]+ samples, P1 [^\n]*\nbare engine: 0\\.[0-9]+ s simulated")

# The installed `millsound report` draws the figures with the installed plot_report.py (found relative to
# the installed executable, not through this source tree) on a tiny synthetic finished sweep.
add_executable(package_installed_report installed_report.cpp)
target_link_libraries(package_installed_report PRIVATE millsound::millsound millsound_options)
target_include_directories(package_installed_report PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../study)
target_compile_definitions(package_installed_report PRIVATE MILLSOUND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME package.installed_report
  COMMAND package_installed_report ${prefix}/${CMAKE_INSTALL_BINDIR}/millsound
          ${prefix}/${CMAKE_INSTALL_DATADIR}/millsound/report/plot_report.py)
set_tests_properties(package.installed_report PROPERTIES FIXTURES_REQUIRED millsound_installed
  PASS_REGULAR_EXPRESSION "installed report ok: 7 figures")
set_tests_properties(package.run_consumer package.installed_report package.readme_example PROPERTIES ${MILLSOUND_TEST_PROPERTIES})
