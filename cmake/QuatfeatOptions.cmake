# quatfeat_auto_option(NAME DOC): a cache option that is AUTO (the default), ON or OFF. A
# value the parent project set before add_subdirectory() is kept; ON/OFF also accept CMake's
# other boolean spellings, and anything else stops the configure with the option's name.
# Sets NAME_MODE to AUTO, ON or OFF in the caller's scope.
function(quatfeat_auto_option name doc)
  if(DEFINED ${name})
    set(default "${${name}}")
  else()
    set(default AUTO)
  endif()
  set(${name} "${default}" CACHE STRING "${doc}")
  set_property(CACHE ${name} PROPERTY STRINGS AUTO ON OFF)
  string(TOUPPER "${${name}}" mode)
  if(mode MATCHES "^(ON|YES|TRUE|Y|1)$")
    set(mode ON)
  elseif(mode MATCHES "^(OFF|NO|FALSE|N|0)$")
    set(mode OFF)
  elseif(NOT mode STREQUAL "AUTO")
    message(FATAL_ERROR "quatfeat: ${name} is '${${name}}'; use AUTO, ON or OFF")
  endif()
  set(${name}_MODE ${mode} PARENT_SCOPE)
endfunction()
