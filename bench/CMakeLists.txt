# Benchmarks: each prints a table and asserts nothing.
# MESHRET_SHARED_DATA is a cache variable of tests/CMakeLists.txt, which the top level adds after
# bench/; on a first configure (or with MESHRET_TESTS=OFF) fall back to the same default.
if(DEFINED MESHRET_SHARED_DATA)
  set(_bench_data "${MESHRET_SHARED_DATA}")
else()
  set(_bench_data "${CMAKE_SOURCE_DIR}/../shared/data")
endif()
add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE geometry OpenMP::OpenMP_CXX)
target_compile_definitions(bench_geometry PRIVATE MESHRET_SHARED_DATA="${_bench_data}")
