# Benchmarks: programs that print tables; they assert nothing and are not tests. They read their
# command lines through cli/args.h (library args), as the commands and tools do.
add_executable(bench_autograd bench_autograd.cpp)
target_link_libraries(bench_autograd PRIVATE args autograd)

# MESHRET_SHARED_DATA is a cache variable of tests/CMakeLists.txt, which the top level adds after
# bench/; on a first configure (or with MESHRET_TESTS=OFF) fall back to the same default.
if(DEFINED MESHRET_SHARED_DATA)
  set(_bench_data "${MESHRET_SHARED_DATA}")
else()
  set(_bench_data "${CMAKE_SOURCE_DIR}/../shared/data")
endif()
add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE args formats OpenMP::OpenMP_CXX)
target_compile_definitions(bench_geometry PRIVATE MESHRET_SHARED_DATA="${_bench_data}")

# nn benchmark against PyTorch (bench/nn.cmake).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nn.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/nn.cmake)
endif()

add_executable(bench_meshret bench_meshret.cpp)
target_link_libraries(bench_meshret PRIVATE args meshret)
target_include_directories(bench_meshret PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(bench_refine bench_refine.cpp)
target_link_libraries(bench_refine PRIVATE args train)
target_include_directories(bench_refine PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bench_refine PRIVATE MESHRET_SHARED_DATA="${_bench_data}")

