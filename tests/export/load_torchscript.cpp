// A minimal user of an exported model: links LibTorch and libdmcf_ops.so only (not the dmcf framework),
// loads the TorchScript file and runs one step on inputs from a raw tensor file (raw_tensors.h: pos, vel,
// box, box_normals, gravity), writing (pos_next, vel_next) the same way.
//
//   load_torchscript MODEL.pt INPUTS.bin OUTPUTS.bin
#include <torch/script.h>

#include <cstdio>
#include <exception>

#include "raw_tensors.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: load_torchscript MODEL.pt INPUTS.bin OUTPUTS.bin\n");
    return 2;
  }
  try {
    // The dmcf operators are registered by libdmcf_ops.so, linked with --no-as-needed (kernels/CMakeLists.txt).
    torch::jit::Module model = torch::jit::load(argv[1]);
    const std::vector<at::Tensor> inputs = dmcf::test::read_tensors(argv[2]);
    if (inputs.size() != 5) {
      std::fprintf(stderr, "%s: expected 5 tensors (pos, vel, box, box_normals, gravity), found %zu\n", argv[2],
                   inputs.size());
      return 1;
    }
    torch::NoGradGuard no_grad;
    const auto out = model.forward(std::vector<c10::IValue>(inputs.begin(), inputs.end())).toTuple();
    const at::Tensor pos = out->elements()[0].toTensor(), vel = out->elements()[1].toTensor();
    dmcf::test::write_tensors(argv[3], {pos, vel});
    std::printf("%lld particles, dim %lld, dt %g: max |vel_next| %g\n", static_cast<long long>(pos.size(0)),
                static_cast<long long>(pos.size(1)), model.attr("dt").toDouble(), vel.abs().max().item<double>());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "load_torchscript: %s\n", e.what());
    return 1;
  }
}
