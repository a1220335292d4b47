# cmake -DSOURCE_DIR=<tree> -DSTAMP=<file> -P CheckIncludes.cmake: the module boundaries of the include graph.
# Each rule (folder@forbidden include regex@why): a folder, the headers it must not include, and why. A violation fails the build naming the file,
# the line and the rule. (Link boundaries are the targets' own: acoustics does not link kernels, the mill does
# not link the study.)
set(rules
  "kernels@millsound/(acoustics|drum|study|validation)/@the engine knows nothing of sound, drums or studies"
  "acoustics@millsound/(kernels|drum|study|validation)/@acoustics needs only an impact list"
  "drum/src@millsound/(study|validation)/@the mill does not know the study or the validation suite"
  "drum/include@millsound/(study|validation)/@the mill does not know the study or the validation suite"
  "drum/study@millsound/kernels/@the study sees only the mill's public API (drum/include), no kernels header"
  "drum/cli@millsound/kernels/@the CLI is a thin layer over the mill's and the study's API (the mill's errors, not the engine's)")
set(failures "")
foreach(rule IN LISTS rules)
  string(REPLACE "@" ";" parts "${rule}")
  list(GET parts 0 dir)
  list(GET parts 1 forbidden)
  list(GET parts 2 reason)
  file(GLOB_RECURSE files "${SOURCE_DIR}/${dir}/*.cpp" "${SOURCE_DIR}/${dir}/*.hpp")
  foreach(f IN LISTS files)
    file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]${forbidden}")
    foreach(l IN LISTS lines)
      file(RELATIVE_PATH rel "${SOURCE_DIR}" "${f}")
      string(APPEND failures "  ${rel}: ${l}\n    (${dir}/ must not include ${forbidden}: ${reason})\n")
    endforeach()
  endforeach()
endforeach()
if(failures)
  message(FATAL_ERROR "module boundary broken:\n${failures}")
endif()
file(WRITE "${STAMP}" "ok\n")
