# What `cmake --install build [--prefix P]` puts in place: both binaries in
# bin/, and their man pages in share/man/man1/, generated from each
# binary's --help and --version by help2man (Debian package help2man) so
# that they never drift from the flags (docs/man/*.h2m add the sections
# --help lacks). Without help2man the pages are
# skipped, with a note.
include(GNUInstallDirs)
install(TARGETS diamesh diameshd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(man_dir ${PROJECT_BINARY_DIR}/man)
  set(pages)
  foreach(binary diamesh diameshd)
    if(binary STREQUAL "diamesh")
      set(what "bisection triangulations of nested hypercubic meshes")
      set(help_option --help-all)  # every subcommand's flags
    else()
      set(what "the diamesh mesh service (gRPC, RocksDB)")
      set(help_option --help)
    endif()
    add_custom_command(
      OUTPUT ${man_dir}/${binary}.1
      COMMAND ${CMAKE_COMMAND} -E make_directory ${man_dir}
      COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1
              --name=${what} --help-option=${help_option}
              --include=${PROJECT_SOURCE_DIR}/docs/man/${binary}.h2m
              --output=${man_dir}/${binary}.1 $<TARGET_FILE:${binary}>
      DEPENDS ${binary} ${PROJECT_SOURCE_DIR}/docs/man/${binary}.h2m
      COMMENT "man page ${binary}.1"
      VERBATIM)
    list(APPEND pages ${man_dir}/${binary}.1)
  endforeach()
  add_custom_target(man_pages ALL DEPENDS ${pages})
  install(FILES ${pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "help2man not found: no man pages (apt-get install help2man)")
endif()

# The Python package, when built: build/python/diamesh (the extension, the
# Python layer, the stubs) into the prefix's dist-packages for this Python,
# which Debian's python3 searches (/usr/local/lib/python3.X/dist-packages).
if(DIAMESH_PYTHON)
  set(DIAMESH_PYTHON_INSTALL_DIR
      "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
      CACHE STRING "where cmake --install puts the Python package, under the prefix")
  install(DIRECTORY ${PROJECT_BINARY_DIR}/python/diamesh
          DESTINATION ${DIAMESH_PYTHON_INSTALL_DIR}
          PATTERN "__pycache__" EXCLUDE)
endif()
