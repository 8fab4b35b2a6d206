# quatfeat_vio: the VIO filter (EKF over three feature parameterizations, evaluation) and
# the simulator (its sources are listed in sim.cmake).
set(QUATFEAT_VIO_FILTER_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/imu_state.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ekf.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/evaluation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/observability.cpp)
include(${CMAKE_CURRENT_SOURCE_DIR}/sim.cmake)
# quatfeat_vio_config: the app's --config reader alone (what its fuzzer links).
add_library(quatfeat_vio_config STATIC config_file.cpp)
quatfeat_module_includes(quatfeat_vio_config)
target_link_libraries(quatfeat_vio_config PUBLIC nlohmann_json::nlohmann_json)
target_compile_features(quatfeat_vio_config PUBLIC cxx_std_17)
quatfeat_add_dev_target(quatfeat_vio_config)
quatfeat_fuzz_coverage(TARGETS quatfeat_vio_config)

add_library(quatfeat_vio STATIC ${QUATFEAT_VIO_FILTER_SOURCES} ${QUATFEAT_VIO_SIM_SOURCES}
  ${CMAKE_CURRENT_SOURCE_DIR}/vio_app.cpp ${CMAKE_CURRENT_SOURCE_DIR}/observability_app.cpp)
quatfeat_module_includes(quatfeat_vio)
target_link_libraries(quatfeat_vio PUBLIC quatfeat::quatfeat quatfeat_common quatfeat_vio_config)
quatfeat_add_dev_target(quatfeat_vio)
quatfeat_fuzz_coverage(SOURCES vio_app.cpp observability_app.cpp)
