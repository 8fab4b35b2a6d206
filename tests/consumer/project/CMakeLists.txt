# A project outside quatfeat that uses its package (installed, or its build tree).
cmake_minimum_required(VERSION 3.16)
project(quatfeat_consumer LANGUAGES CXX)

find_package(quatfeat 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE quatfeat::quatfeat)

if(EXPECT_CERES)
  find_package(quatfeat 0.1 CONFIG REQUIRED COMPONENTS ceres)
  add_executable(consumer_ceres main_ceres.cpp)
  target_link_libraries(consumer_ceres PRIVATE quatfeat::ceres)
endif()
