# The Python package's extension module quatfeat._quatfeat (nanobind), built when
# QUATFEAT_BUILD_PYTHON is ON (pyproject.toml sets it for `pip install .`). Installed into
# the wheel's quatfeat/ folder with its type stubs (component "python").
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT
  RESULT_VARIABLE _quatfeat_nanobind_found)
if(NOT _quatfeat_nanobind_found EQUAL 0)
  message(FATAL_ERROR "quatfeat: QUATFEAT_BUILD_PYTHON needs nanobind for ${Python_EXECUTABLE} "
                      "(pip install nanobind)")
endif()
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_quatfeat NB_STATIC
  src/module.cpp
  src/arrays.cpp
  src/batch.cpp
  src/apps.cpp)
# The apps through their registry (src/apps: every app the build has, the bundle-adjustment
# ones with Ceres), and the COLMAP reader and writer for copy_colmap_model.
target_link_libraries(_quatfeat PRIVATE quatfeat::quatfeat
                      ${QUATFEAT_LIBRARY_NAMESPACE}quatfeat_app_registry
                      ${QUATFEAT_LIBRARY_NAMESPACE}quatfeat_colmap)
quatfeat_add_dev_target(_quatfeat)

# The package is assembled in the build tree (quatfeat/ with the module beside __init__.py),
# so that it imports from there (PYTHONPATH=<build>/python) and stubgen can import it.
set_target_properties(_quatfeat PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/quatfeat)
foreach(_quatfeat_py __init__.py _apps.py py.typed)
  configure_file(quatfeat/${_quatfeat_py} ${CMAKE_CURRENT_BINARY_DIR}/quatfeat/${_quatfeat_py} COPYONLY)
endforeach()
# The apps' plot scripts, beside the module (quatfeat/plots, which __init__.py points the
# apps at), so that plot=True works wherever the package is installed.
file(GLOB _quatfeat_plot_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/plots/*.py)
foreach(_quatfeat_plot IN LISTS _quatfeat_plot_scripts)
  get_filename_component(_quatfeat_plot_name ${_quatfeat_plot} NAME)
  configure_file(${_quatfeat_plot} ${CMAKE_CURRENT_BINARY_DIR}/quatfeat/plots/${_quatfeat_plot_name}
                 COPYONLY)
endforeach()

# Type stubs from the built module (nanobind's stubgen): _quatfeat/__init__.pyi and
# _quatfeat/batch.pyi, installed beside the module.
set(_quatfeat_stub_dir ${CMAKE_CURRENT_BINARY_DIR}/stubs)
nanobind_add_stub(_quatfeat_stub
  MODULE quatfeat._quatfeat
  RECURSIVE
  INCLUDE_PRIVATE
  OUTPUT_PATH ${_quatfeat_stub_dir}
  OUTPUT ${_quatfeat_stub_dir}/_quatfeat/__init__.pyi ${_quatfeat_stub_dir}/_quatfeat/batch.pyi
  PYTHON_PATH ${CMAKE_CURRENT_BINARY_DIR}
  DEPENDS _quatfeat ${CMAKE_CURRENT_BINARY_DIR}/quatfeat/__init__.py
          ${CMAKE_CURRENT_BINARY_DIR}/quatfeat/_apps.py)

install(TARGETS _quatfeat LIBRARY DESTINATION quatfeat COMPONENT python)
install(FILES ${_quatfeat_plot_scripts} DESTINATION quatfeat/plots COMPONENT python)
install(DIRECTORY ${_quatfeat_stub_dir}/_quatfeat DESTINATION quatfeat COMPONENT python)
