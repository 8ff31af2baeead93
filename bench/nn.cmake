# nn benchmark (bench/bench_nn.cpp); bench/run_nn_bench.sh runs it beside its PyTorch twin
# bench/bench_nn_torch.py and prints the ratio. Included from bench/CMakeLists.txt.
add_executable(bench_nn ${CMAKE_CURRENT_LIST_DIR}/bench_nn.cpp)
target_link_libraries(bench_nn PRIVATE args nn)
