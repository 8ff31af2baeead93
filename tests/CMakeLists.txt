# Each source folder has a test folder of the same name that builds one doctest binary;
# ctest sees every doctest case as its own test (doctest_discover_tests).
find_package(doctest REQUIRED)
include(doctest)

add_library(test_main STATIC test_main.cpp)
target_link_libraries(test_main PUBLIC doctest::doctest)

# Where tests find ../shared/data (real Mixamo files); tests skip cleanly when it is absent.
set(MESHRET_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Path to shared/data")

foreach(dir files autograd nn geometry synth meshret train cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
