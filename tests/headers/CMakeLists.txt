# Every public and internal header compiles on its own, included twice (include guards):
# each header includes what it uses. One object file per header, no test to run; a header
# that stops standing alone breaks the build. One more unit includes every header together
# (no clashes between them); scripts/check-tidy.sh runs clang-tidy on that one instead of
# parsing Eigen and Ceres once per header.
file(GLOB_RECURSE _quatfeat_headers RELATIVE ${PROJECT_SOURCE_DIR}/include
     CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/quatfeat/*.hpp)
set(_core_sources)
set(_ceres_sources)
set(_all_core "")
set(_all_ceres "")
foreach(header IN LISTS _quatfeat_headers)
  string(MAKE_C_IDENTIFIER "${header}" name)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  file(CONFIGURE OUTPUT ${source}
       CONTENT "#include \"${header}\"\n#include \"${header}\"\n")
  if(header MATCHES "^quatfeat/ceres")
    list(APPEND _ceres_sources ${source})
    string(APPEND _all_ceres "#include \"${header}\"\n")
  else()
    list(APPEND _core_sources ${source})
    string(APPEND _all_core "#include \"${header}\"\n")
  endif()
endforeach()
set(_all_source ${CMAKE_CURRENT_BINARY_DIR}/quatfeat_all_headers.cpp)

if(TARGET quatfeat::ceres)
  file(CONFIGURE OUTPUT ${_all_source} CONTENT "${_all_core}${_all_ceres}")
  list(APPEND _ceres_sources ${_all_source})
else()
  file(CONFIGURE OUTPUT ${_all_source} CONTENT "${_all_core}")
  list(APPEND _core_sources ${_all_source})
endif()

add_library(quatfeat_headers_core OBJECT ${_core_sources})
target_link_libraries(quatfeat_headers_core PRIVATE quatfeat::quatfeat)
quatfeat_add_dev_target(quatfeat_headers_core)
if(TARGET quatfeat::ceres)
  add_library(quatfeat_headers_ceres OBJECT ${_ceres_sources})
  target_link_libraries(quatfeat_headers_ceres PRIVATE quatfeat::ceres)
  quatfeat_add_dev_target(quatfeat_headers_ceres)
endif()
