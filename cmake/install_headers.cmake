# Installs one folder's public headers under the single include root of an installation: every
# installed header is included as "ccgs/<folder>/<name>.h" (the SDK's are "ccgs/sdk/<name>.h"), so
# a host application needs only <prefix>/include. In the tree, code includes "framework/..." and
# "exporters/..." from the source root; the copies installed here say "ccgs/framework/..." and
# "ccgs/exporters/..." instead, and nothing else of them changes.
# Run at install time (install(CODE) in ccgs_add_library) with
#   SOURCE_DIR  the library's folder      FOLDER   its path below the project root
#   EXCLUDE     ;-list of regular expressions of file names that stay out (tests, *_impl.h, ...)
if(NOT DEFINED ENV{DESTDIR})
  set(root "${CMAKE_INSTALL_PREFIX}")
else()
  set(root "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}")
endif()
set(destination "${root}/${INCLUDE_DIR}/ccgs/${FOLDER}")
file(GLOB_RECURSE headers RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/*.h")
list(SORT headers)
foreach(header ${headers})
  get_filename_component(name "${header}" NAME)
  set(skip FALSE)
  foreach(pattern ${EXCLUDE})
    if(name MATCHES "${pattern}")
      set(skip TRUE)
    endif()
  endforeach()
  if(skip)
    continue()
  endif()
  file(READ "${SOURCE_DIR}/${header}" text)
  string(REGEX REPLACE "#include \"(framework|exporters)/" "#include \"ccgs/\\1/" text "${text}")
  set(target "${destination}/${header}")
  # Unchanged files keep their time stamps (as install(FILES) does), so rebuilds against the
  # installation stay incremental.
  set(write TRUE)
  if(EXISTS "${target}")
    file(READ "${target}" existing)
    if(existing STREQUAL text)
      set(write FALSE)
    endif()
  endif()
  if(write)
    message(STATUS "Installing: ${target}")
    file(WRITE "${target}" "${text}")
  else()
    message(STATUS "Up-to-date: ${target}")
  endif()
  list(APPEND CMAKE_INSTALL_MANIFEST_FILES "${target}")
endforeach()
