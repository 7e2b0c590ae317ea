# One CMake target per folder, and the rule that imports point down.
#
#   diamesh_module(NAME [EXECUTABLE] FILES f... [DEPS module...] [LIBS lib...])
#
# FILES are the module's sources and headers, relative to the calling
# CMakeLists.txt. DEPS are the diamesh modules below it (linked, and the only
# ones whose headers it may include); LIBS are outside libraries. A module
# with no .cc file is an INTERFACE library.
#
# diamesh_check_layers(), called once after every module is declared, adds
# the target check_layers to ALL: it fails the build when a file includes a
# header of a module that is not below its own one (cmake/check_layers.cmake),
# or when a project header belongs to no module.
function(diamesh_module name)
  cmake_parse_arguments(PARSE_ARGV 1 M "EXECUTABLE" "" "FILES;DEPS;LIBS")
  set(files)
  foreach(f IN LISTS M_FILES)
    list(APPEND files ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  endforeach()
  set(sources ${files})
  list(FILTER sources INCLUDE REGEX "\\.cc$")
  if(M_EXECUTABLE)
    add_executable(${name} ${files})
    set(scope PRIVATE)
  elseif(sources)
    add_library(${name} ${files})
    set(scope PUBLIC)
  else()
    add_library(${name} INTERFACE ${files})
    set(scope INTERFACE)
  endif()
  target_include_directories(${name} ${scope} ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} ${scope} ${M_DEPS} ${M_LIBS})
  diamesh_declare_module(${name} FILES ${files} DEPS ${M_DEPS})
endfunction()

# Records a module for the layering check without making a target (for a
# target made otherwise, such as the generated protobuf code). FILES are
# absolute paths.
function(diamesh_declare_module name)
  cmake_parse_arguments(PARSE_ARGV 1 M "" "" "FILES;DEPS")
  set_property(GLOBAL APPEND PROPERTY DIAMESH_MODULES ${name})
  set_property(GLOBAL PROPERTY DIAMESH_MODULE_${name}_FILES ${M_FILES})
  set_property(GLOBAL PROPERTY DIAMESH_MODULE_${name}_DEPS ${M_DEPS})
endfunction()

function(diamesh_check_layers)
  get_property(modules GLOBAL PROPERTY DIAMESH_MODULES)
  set(text "set(DIAMESH_MODULES ${modules})\n")
  set(all_files)
  foreach(m IN LISTS modules)
    get_property(files GLOBAL PROPERTY DIAMESH_MODULE_${m}_FILES)
    # Everything below m: the closure of its DEPS.
    get_property(pending GLOBAL PROPERTY DIAMESH_MODULE_${m}_DEPS)
    set(below)
    while(pending)
      list(POP_FRONT pending d)
      if(NOT d IN_LIST below)
        list(APPEND below ${d})
        get_property(more GLOBAL PROPERTY DIAMESH_MODULE_${d}_DEPS)
        list(APPEND pending ${more})
      endif()
    endwhile()
    string(APPEND text "set(FILES_${m} ${files})\nset(BELOW_${m} ${below})\n")
    list(APPEND all_files ${files})
  endforeach()
  set(layers ${CMAKE_BINARY_DIR}/layers.cmake)
  file(WRITE ${layers} "${text}")
  add_custom_command(
    OUTPUT ${CMAKE_BINARY_DIR}/check_layers.stamp
    COMMAND ${CMAKE_COMMAND} -DLAYERS=${layers} -DROOT=${PROJECT_SOURCE_DIR}
            -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
    COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_BINARY_DIR}/check_layers.stamp
    DEPENDS ${all_files} ${layers} ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
    COMMENT "Checking that includes point down the module layers")
  add_custom_target(check_layers ALL DEPENDS ${CMAKE_BINARY_DIR}/check_layers.stamp)
endfunction()
