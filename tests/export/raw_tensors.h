// A list of float32 tensors in a raw file that C++ and Python read without torch's pickle formats
// (tests/export/test_export.py): per tensor int64 ndim, int64 sizes[ndim], then the values, row-major, all
// little-endian as on the machines this runs on.
#pragma once

#include <ATen/ATen.h>

#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace dmcf::test {

inline void write_tensors(const std::string& path, const std::vector<at::Tensor>& tensors) {
  std::ofstream f(path, std::ios::binary);
  for (const at::Tensor& t : tensors) {
    const at::Tensor c = t.to(at::kFloat).contiguous();
    const int64_t ndim = c.dim();
    f.write(reinterpret_cast<const char*>(&ndim), sizeof ndim);
    f.write(reinterpret_cast<const char*>(c.sizes().data()), static_cast<std::streamsize>(ndim * sizeof(int64_t)));
    f.write(reinterpret_cast<const char*>(c.data_ptr<float>()), static_cast<std::streamsize>(c.numel() * sizeof(float)));
  }
  if (!f) throw std::runtime_error(path + ": cannot write");
}

inline std::vector<at::Tensor> read_tensors(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::vector<at::Tensor> tensors;
  int64_t ndim = 0;
  while (f.read(reinterpret_cast<char*>(&ndim), sizeof ndim)) {
    if (ndim < 0 || ndim > 8) throw std::runtime_error(path + ": bad tensor header (ndim " + std::to_string(ndim) + ")");
    std::vector<int64_t> sizes(static_cast<size_t>(ndim));
    f.read(reinterpret_cast<char*>(sizes.data()), static_cast<std::streamsize>(ndim * sizeof(int64_t)));
    at::Tensor t = at::empty(sizes, at::kFloat);
    f.read(reinterpret_cast<char*>(t.data_ptr<float>()), static_cast<std::streamsize>(t.numel() * sizeof(float)));
    if (!f) throw std::runtime_error(path + ": truncated tensor " + std::to_string(tensors.size()));
    tensors.push_back(t);
  }
  return tensors;
}

}  // namespace dmcf::test
