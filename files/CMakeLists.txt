# files: reading and writing whole files safely (a folder refused like a missing file; writes
# through a temporary file and a rename), the one extension rule, and parsing an untrusted file
# in a child process (child_process.h). Depends on the C++ standard library (and POSIX) only, so
# that every other folder, nn/'s checkpoints included, writes and opens files the same way.
add_library(files STATIC
  input_file.cpp
  atomic_file.cpp
  extension.cpp
  child_process.cpp
)
target_include_directories(files PUBLIC ${PROJECT_SOURCE_DIR})
