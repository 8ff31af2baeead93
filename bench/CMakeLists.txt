# Benchmarks: programs that print tables; they assert nothing and are not tests.
add_executable(bench_autograd bench_autograd.cpp)
target_link_libraries(bench_autograd PRIVATE autograd)

add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE geometry OpenMP::OpenMP_CXX)
target_compile_definitions(bench_geometry PRIVATE MESHRET_SHARED_DATA="${MESHRET_SHARED_DATA}")

# nn benchmark against PyTorch (bench/nn.cmake).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nn.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/nn.cmake)
endif()

add_executable(bench_meshret bench_meshret.cpp)
target_link_libraries(bench_meshret PRIVATE meshret)
target_include_directories(bench_meshret PRIVATE ${PROJECT_SOURCE_DIR})
