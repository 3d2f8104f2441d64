# Loaded by scripts/build_interfaces.py as CMAKE_PROJECT_INCLUDE (never by a colcon build on a ROS install).
#
# The PyPI ROS wheels export their `<pkg>__rosidl_generator_py` targets with the include directories of
# the machine that built the wheels (/opt/python/cp311-cp311/include/python3.11 and its numpy headers).
# CMake refuses an imported target whose include directory does not exist, so before generation every
# such path is replaced by this interpreter's headers (NEATNAV_PYTHON_INCLUDE, NEATNAV_NUMPY_INCLUDE).
function(_neatnav_fix_wheel_python_includes)
  get_property(targets DIRECTORY "${CMAKE_SOURCE_DIR}" PROPERTY IMPORTED_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs OR NOT "${dirs}" MATCHES "/opt/python/")
      continue()
    endif()
    set(fixed "")
    foreach(dir IN LISTS dirs)
      if(dir MATCHES "^/opt/python/.*/numpy/")
        list(APPEND fixed "${NEATNAV_NUMPY_INCLUDE}")
      elseif(dir MATCHES "^/opt/python/")
        list(APPEND fixed "${NEATNAV_PYTHON_INCLUDE}")
      else()
        list(APPEND fixed "${dir}")
      endif()
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
  endforeach()
endfunction()

# Deferred to the end of the top-level directory: the imported targets exist only after find_package().
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _neatnav_fix_wheel_python_includes)
