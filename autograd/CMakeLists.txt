# autograd: tensors and reverse-mode differentiation. Depends on Eigen and OpenMP only.
add_library(autograd STATIC
  shape.cpp
  storage.cpp
  tensor.cpp
  index.cpp
  gemm.cpp
  elementwise.cpp
  reduce.cpp
  linalg.cpp
  shape_ops.cpp
  fused.cpp
  checkpoint.cpp
  pointnet_op.cpp
  kinematics.cpp
)
target_include_directories(autograd PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autograd PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
