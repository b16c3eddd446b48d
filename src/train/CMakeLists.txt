# The trainer behind `dmcf train`, and its data-parallel process group (c10d's Gloo backend: the symbols are in
# libtorch_cpu, the declarations need the gloo headers, Debian's libgloo-dev; without them WORLD_SIZE > 1 is
# refused with a message).
add_library(dmcf_train STATIC trainer.cpp distributed.cpp)
target_link_libraries(dmcf_train PUBLIC dmcf_scene dmcf_core dmcf_config dmcf_data PRIVATE dmcf_output dmcf_warnings)
find_path(DMCF_GLOO_INCLUDE_DIR gloo/rendezvous/store.h)
if(DMCF_GLOO_INCLUDE_DIR)
  target_include_directories(dmcf_train PRIVATE ${DMCF_GLOO_INCLUDE_DIR})
  target_compile_definitions(dmcf_train PRIVATE DMCF_HAVE_C10D=1)
else()
  message(WARNING "dmcf: gloo headers not found (Debian: libgloo-dev): dmcf train runs single-process only")
endif()
