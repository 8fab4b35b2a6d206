# cmake -P script: configure, build and run the consumer project against quatfeat.
#   MODE=install (default): install quatfeat's Development component into WORK_DIR/prefix
#     and find it there (CMAKE_PREFIX_PATH).
#   MODE=build-tree: find quatfeat in its build tree (quatfeat_DIR=QUATFEAT_BUILD_DIR).
file(REMOVE_RECURSE ${WORK_DIR})
if(NOT MODE)
  set(MODE install)
endif()

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer test: ${what} failed (${rc})\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok\n${out}")
endfunction()

if(MODE STREQUAL "install")
  set(prefix ${WORK_DIR}/prefix)
  run_step("install quatfeat" ${CMAKE_COMMAND} --install ${QUATFEAT_BUILD_DIR}
           --prefix ${prefix} --component Development)
  foreach(header quatfeat.hpp ceres.hpp)
    if(NOT EXISTS ${prefix}/include/quatfeat/${header})
      message(FATAL_ERROR "consumer test: quatfeat/${header} was not installed under ${prefix}")
    endif()
  endforeach()
  set(find_args -DCMAKE_PREFIX_PATH=${prefix})
elseif(MODE STREQUAL "build-tree")
  set(find_args -Dquatfeat_DIR=${QUATFEAT_BUILD_DIR})
else()
  message(FATAL_ERROR "consumer test: unknown MODE '${MODE}'")
endif()

run_step("configure consumer (${MODE})" ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR}
         -B ${WORK_DIR}/build -G ${GENERATOR} ${find_args} -DEXPECT_CERES=${EXPECT_CERES})
run_step("build consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run_step("run consumer" ${WORK_DIR}/build/consumer)
if(EXPECT_CERES)
  run_step("run ceres consumer" ${WORK_DIR}/build/consumer_ceres)
endif()
