# cmake -DCHECK=<CheckIncludes.cmake> -DWORK=<scratch dir> -P planted.cmake: the include-boundary check on a planted
# tree. A study file and a CLI file that reach an engine header only through a mill header (the state of main
# 75ddeff: drum/study/src/report.cpp -> drum/bed.hpp -> kernels/engine.hpp) must fail it, each named with its
# chain, and so must a mill header reaching the kernels' value headers (material.hpp, types.hpp: whitelisted
# until a4e0d6d); reaching the plain value types of millsound::values (kernels/values) through the mill passes.
# A value header that includes the engine fails too.
file(REMOVE_RECURSE "${WORK}")
file(WRITE "${WORK}/kernels/values/include/millsound/values/vec3.hpp" "#pragma once\n#include <cmath>\n")
file(WRITE "${WORK}/kernels/values/include/millsound/values/material.hpp" "#pragma once\n#include <optional>\n")
file(WRITE "${WORK}/kernels/include/millsound/kernels/engine.hpp" "#pragma once\n#include \"millsound/kernels/types.hpp\"\n")
file(WRITE "${WORK}/kernels/include/millsound/kernels/types.hpp" "#pragma once\n#include \"millsound/values/vec3.hpp\"\n")
file(WRITE "${WORK}/kernels/include/millsound/kernels/material.hpp" "#pragma once\n#include \"millsound/values/material.hpp\"\n")
file(WRITE "${WORK}/drum/include/millsound/drum/scene.hpp" "#pragma once\n#include \"millsound/values/material.hpp\"\n")
file(WRITE "${WORK}/drum/include/millsound/drum/bed.hpp" "#pragma once\n#include \"millsound/drum/scene.hpp\"\n#include \"millsound/kernels/engine.hpp\"\n")
file(WRITE "${WORK}/drum/include/millsound/drum/contact.hpp" "#pragma once\n#include \"millsound/kernels/material.hpp\"\n")
file(WRITE "${WORK}/drum/study/src/report.cpp" "#include \"local.hpp\"\n")
file(WRITE "${WORK}/drum/study/src/local.hpp" "#pragma once\n#include \"millsound/drum/bed.hpp\"\n")
file(WRITE "${WORK}/drum/cli/cmd_run.cpp" "#include <vector>\n#include \"millsound/drum/scene.hpp\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${WORK} -DSTAMP=${WORK}/stamp -P ${CHECK}
                RESULT_VARIABLE failed OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT failed)
  message(FATAL_ERROR "the check passed a study file that reaches kernels/engine.hpp through the mill:\n${out}")
endif()
foreach(chain "drum/study/src/report.cpp -> drum/study/src/local.hpp -> drum/include/millsound/drum/bed.hpp -> kernels/include/millsound/kernels/engine.hpp"
              "drum/include/millsound/drum/bed.hpp -> kernels/include/millsound/kernels/engine.hpp"
              "drum/include/millsound/drum/contact.hpp -> kernels/include/millsound/kernels/material.hpp")
  string(FIND "${out}" "${chain}" at)
  if(at LESS 0)
    message(FATAL_ERROR "the check did not name the chain '${chain}':\n${out}")
  endif()
endforeach()
if(out MATCHES "cmd_run.cpp|values/")
  message(FATAL_ERROR "the check refused a value header of millsound::values reached through the mill:\n${out}")
endif()
# without the engine headers the same tree passes
file(WRITE "${WORK}/drum/include/millsound/drum/bed.hpp" "#pragma once\n#include \"millsound/drum/scene.hpp\"\n#include \"millsound/values/vec3.hpp\"\n")
file(REMOVE "${WORK}/drum/include/millsound/drum/contact.hpp")
execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${WORK} -DSTAMP=${WORK}/stamp -P ${CHECK}
                RESULT_VARIABLE failed OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(failed)
  message(FATAL_ERROR "the check refused a tree within its rules:\n${out}")
endif()
# a value type that includes the engine breaks the direct rule of kernels/values
file(WRITE "${WORK}/kernels/values/include/millsound/values/vec3.hpp" "#pragma once\n#include \"millsound/kernels/types.hpp\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${WORK} -DSTAMP=${WORK}/stamp -P ${CHECK}
                RESULT_VARIABLE failed OUTPUT_VARIABLE out ERROR_VARIABLE out)
string(FIND "${out}" "kernels/values/include/millsound/values/vec3.hpp: #include \"millsound/kernels/types.hpp\"" at)
if(NOT failed OR at LESS 0)
  message(FATAL_ERROR "the check passed a value header that includes the engine:\n${out}")
endif()
file(REMOVE_RECURSE "${WORK}")
message(STATUS "include boundaries: the planted leaks are named with their chains; the value types pass")
