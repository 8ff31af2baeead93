# meshret: sensors, the DMI field, the model, losses and metrics. Depends on autograd, nn, geometry, formats.
add_library(meshret STATIC
  sensors.cpp
  posing.cpp
  dmi.cpp
  model_config.cpp
  model.cpp
  losses.cpp
  metrics.cpp
  feet.cpp
  foot_term.cpp
  evaluate.cpp
  penetration.cpp
  refine.cpp
  prepared_character.cpp
  retarget.cpp
)
target_include_directories(meshret PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(meshret PUBLIC autograd nn geometry formats)
# Empty unless the top-level compiler check turned GCC's SLP vectorizer off (CMakeLists.txt).
target_compile_options(meshret PRIVATE ${MESHRET_SLP_SAFE_FLAGS})
