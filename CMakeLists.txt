cmake_minimum_required(VERSION 3.25)
project(meshret LANGUAGES CXX)

# meshret: geometry-aware motion retargeting (MeshRet, NeurIPS 2024) on its own autograd.
# One static library per folder; dependencies point one way (docs/DESIGN.md section 2):
#   autograd <- nn <- meshret <- train <- cli,   geometry <- formats <- synth, meshret.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MESHRET_NATIVE "Compile for this machine's CPU (-march=native)" ON)
option(MESHRET_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(MESHRET_TESTS "Build the tests" ON)
option(MESHRET_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
option(MESHRET_TSAN "Build with ThreadSanitizer (clang only, with its OpenMP runtime libomp)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)

add_compile_options(-Wall -Wextra)
# GCC 12 reports false "may be used uninitialized" warnings inside Eigen's AVX-512 kernels, in
# every file that multiplies Eigen matrices; the warning is off for GCC 12 only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-maybe-uninitialized)
endif()
# Eigen must not start threads of its own: the project's OpenMP loops own the cores
# (STYLE.md rule 9), so that results are identical for any thread count.
add_compile_definitions(EIGEN_DONT_PARALLELIZE)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g -DNDEBUG")
if(MESHRET_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-march=native)
  # GCC 12.2 with AVX-512 miscompiles some small int64 vector constructions in its SLP vectorizer
  # (tools/compiler_checks/gcc12_slp_avx512.cpp shows one): run that check with the build's own
  # flags and, when it fails, build without that pass rather than with silently wrong numbers.
  # geometry/ and meshret/ lose up to a third of their speed without it (the penetration metric),
  # so they (and formats/, once part of geometry/) keep it with 128-bit vectors preferred, when the
  # same check passes that way.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set(slp_check ${CMAKE_CURRENT_SOURCE_DIR}/tools/compiler_checks/gcc12_slp_avx512.cpp)
    try_run(MESHRET_SLP_RUN MESHRET_SLP_COMPILED ${CMAKE_BINARY_DIR}/compiler_checks ${slp_check}
            COMPILE_DEFINITIONS -O3 -march=native -w)
    if(MESHRET_SLP_COMPILED AND NOT MESHRET_SLP_RUN EQUAL 0)
      add_compile_options(-fno-tree-slp-vectorize)
      try_run(MESHRET_SLP128_RUN MESHRET_SLP128_COMPILED ${CMAKE_BINARY_DIR}/compiler_checks ${slp_check}
              COMPILE_DEFINITIONS -O3 -march=native -ftree-slp-vectorize -mprefer-vector-width=128 -w)
      if(MESHRET_SLP128_COMPILED AND MESHRET_SLP128_RUN EQUAL 0)
        set(MESHRET_SLP_SAFE_FLAGS -ftree-slp-vectorize -mprefer-vector-width=128)
      endif()
      list(JOIN MESHRET_SLP_SAFE_FLAGS " " safe_flags)
      message(STATUS "GCC ${CMAKE_CXX_COMPILER_VERSION} with -march=native miscompiles tools/compiler_checks/"
                     "gcc12_slp_avx512.cpp: building with -fno-tree-slp-vectorize (geometry/, formats/ and meshret/: "
                     "${safe_flags})")
    endif()
  endif()
endif()
if(MESHRET_SANITIZE)
  # -O1: at -O0 the paper-preset training-step test alone would take hours under the sanitizers.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MESHRET_TSAN)
  # GCC's libgomp is not instrumented, so TSan reports its barriers and thread reuse as races in
  # every parallel region; clang's libomp is annotated for TSan through its Archer tool.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MESHRET_TSAN needs clang and libomp: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-O1 -g -fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(MESHRET_FUZZ)
  # Every library is instrumented for coverage and the sanitizers; only the fuzz targets link
  # libFuzzer's main (-fsanitize=fuzzer in tests/fuzz). docs/DEVELOPING.md, "Sanitizers and fuzzing".
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MESHRET_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # -O2 rather than libFuzzer's usual -O1: 1.5 times the executions per second on the glTF
  # target (its Eigen loops), the same on the others; the sanitizer checks are the same.
  add_compile_options(-g -O2 -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

foreach(dir files autograd nn geometry formats synth meshret train cli bench tools examples)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(MESHRET_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MESHRET_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(MESHRET_TSAN)
  enable_testing()
  add_subdirectory(tests/tsan)
endif()
