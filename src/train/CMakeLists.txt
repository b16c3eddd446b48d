# The trainer behind `dmcf train`, and its data-parallel process group: c10d's Gloo backend for CPUs (the
# symbols are in libtorch_cpu, the declarations need the gloo headers, Debian's libgloo-dev; without them
# WORLD_SIZE > 1 is refused with a message) and its NCCL backend for CUDA devices with a CUDA LibTorch (the
# symbols are in libtorch_cuda, the declarations need nccl.h: pip's nvidia-nccl package beside torch, or the
# CUDA toolkit's).
# trainer.cpp: the loop; run_dir.cpp: the run directory and checkpoints; sampling.cpp: samples, batches and the
# input noise; loss.cpp: the loss and the pre-rollout; dataset_statistics.cpp: GNS statistics from the data set.
add_library(dmcf_train STATIC trainer.cpp run_dir.cpp sampling.cpp loss.cpp dataset_statistics.cpp distributed.cpp)
target_link_libraries(dmcf_train PUBLIC dmcf_scene dmcf_model_file dmcf_core dmcf_config dmcf_data
                      PRIVATE dmcf_output dmcf_warnings)
find_path(DMCF_GLOO_INCLUDE_DIR gloo/rendezvous/store.h)
if(DMCF_GLOO_INCLUDE_DIR)
  target_include_directories(dmcf_train PRIVATE ${DMCF_GLOO_INCLUDE_DIR})
  target_compile_definitions(dmcf_train PRIVATE DMCF_HAVE_C10D=1)
  if(DMCF_TORCH_HAS_CUDA)
    find_path(DMCF_NCCL_INCLUDE_DIR nccl.h NO_DEFAULT_PATH
              PATHS "${Torch_DIR}/../../../../nvidia/nccl/include" ${CUDAToolkit_INCLUDE_DIRS} /usr/local/cuda/include)
    if(DMCF_NCCL_INCLUDE_DIR)
      target_include_directories(dmcf_train PRIVATE ${DMCF_NCCL_INCLUDE_DIR})
      target_compile_definitions(dmcf_train PRIVATE DMCF_HAVE_NCCL=1)
    else()
      message(WARNING "dmcf: nccl.h not found: dmcf train on several GPUs is refused")
    endif()
  endif()
else()
  message(WARNING "dmcf: gloo headers not found (Debian: libgloo-dev): dmcf train runs single-process only")
endif()
