# The VIO simulator's sources, included by src/vio/CMakeLists.txt into quatfeat_vio.
# Owned by the simulator; paths are absolute so the list works from any includer.
set(QUATFEAT_VIO_SIM_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/sim_check.cpp
  ${CMAKE_CURRENT_LIST_DIR}/imu_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/quadcopter.cpp
  ${CMAKE_CURRENT_LIST_DIR}/camera_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/simulator.cpp)
