# cmake -DLAYERS=layers.cmake -DROOT=DIR -P check_layers.cmake
#
# LAYERS sets DIAMESH_MODULES, and for each module m: FILES_m (absolute
# paths) and BELOW_m (the modules it may include). Every `#include "P"` of a
# module's file, where P names a file under ROOT or a generated header
# "diamesh/...", must belong to m itself or to a module in BELOW_m. A header
# under ROOT that no module lists is an error too: every file has a layer.
# Exits with an error that lists every offending include.
cmake_minimum_required(VERSION 3.25)
include(${LAYERS})
foreach(m IN LISTS DIAMESH_MODULES)
  foreach(f IN LISTS FILES_${m})
    set(owner_${f} ${m})
  endforeach()
endforeach()
set(errors "")
foreach(m IN LISTS DIAMESH_MODULES)
  foreach(f IN LISTS FILES_${m})
    if(NOT EXISTS ${f})
      continue()
    endif()
    file(STRINGS ${f} lines REGEX "^#include \"")
    file(RELATIVE_PATH rel ${ROOT} ${f})
    foreach(line IN LISTS lines)
      string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" inc "${line}")
      set(target_module "")
      if(inc MATCHES "^diamesh/")
        set(target_module diamesh_proto)
      elseif(EXISTS ${ROOT}/${inc})
        set(target_module "${owner_${ROOT}/${inc}}")
        if(target_module STREQUAL "")
          string(APPEND errors "  ${rel}: includes ${inc}, which belongs to no module\n")
          continue()
        endif()
      else()
        continue()  # a library's header
      endif()
      if(NOT target_module STREQUAL m AND NOT target_module IN_LIST BELOW_${m})
        string(JOIN " " below ${BELOW_${m}})
        if(below STREQUAL "")
          set(below "none")
        endif()
        string(APPEND errors
          "  ${rel}: includes ${inc} of ${target_module}, but ${m} may include only "
          "itself and the modules below it (${below})\n")
      endif()
    endforeach()
  endforeach()
endforeach()
if(NOT errors STREQUAL "")
  message(FATAL_ERROR "includes that point up the layers (fix the include, or the "
                      "module's DEPS in its CMakeLists.txt):\n${errors}")
endif()
