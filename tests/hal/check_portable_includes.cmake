# The portable hal code (vmnav::wire, vmnav::hal) runs on the bare-metal image: it may include
# only <cstdint>, <atomic>, Eigen (through the core) and vmnav headers. Fails listing any other
# #include. Run: cmake -DHAL_DIR=<repo>/hal -P check_portable_includes.cmake
file(GLOB_RECURSE files ${HAL_DIR}/wire/*.hpp ${HAL_DIR}/wire/*.cpp
                        ${HAL_DIR}/include/*.hpp ${HAL_DIR}/src/*.cpp)
set(bad "")
foreach(f ${files})
  file(STRINGS ${f} lines REGEX "^[ \t]*#[ \t]*include")
  foreach(l ${lines})
    if(NOT l MATCHES "<cstdint>|<atomic>|\"vmnav/")
      list(APPEND bad "${f}: ${l}")
    endif()
  endforeach()
endforeach()
list(LENGTH files n)
if(n EQUAL 0)
  message(FATAL_ERROR "no portable hal sources found under ${HAL_DIR}")
endif()
if(bad)
  string(REPLACE ";" "\n" bad "${bad}")
  message(FATAL_ERROR "non-portable includes in portable hal code:\n${bad}")
endif()
message(STATUS "${n} portable hal files include only <cstdint>, <atomic> and vmnav headers")
