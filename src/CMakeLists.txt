# Support code for the apps: one small static library per topic, each with its own tests.
# Headers are included as "<topic>/<file>.hpp" from this folder.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(common)
add_subdirectory(triangulation)
add_subdirectory(bundle_adjustment)  # needs Ceres: returns early without it
add_subdirectory(vio)
add_subdirectory(numeric_edges)
add_subdirectory(linearity)
