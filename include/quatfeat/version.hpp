// quatfeat version (kept equal to project(VERSION) in CMakeLists.txt).
#pragma once

#define QUATFEAT_VERSION_MAJOR 0
#define QUATFEAT_VERSION_MINOR 1
#define QUATFEAT_VERSION_PATCH 0
