#include "models/tf_checkpoint.h"

#include <torch/torch.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "data/crc32c.h"
#include "data/protobuf.h"

namespace dmcf {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the checkpoint file");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The LevelDB table of ckpt.index: a footer with the index block's handle; the index block maps to data
// blocks; a block is prefix-compressed entries, then restart offsets and their count.
class Table {
 public:
  Table(std::string bytes, std::string path) : b_(std::move(bytes)), path_(std::move(path)) {
    constexpr std::uint64_t kMagic = 0xdb4775248b80fb57ull;
    if (b_.size() < 48) fail("expected a table footer of 48 bytes, the file has " + std::to_string(b_.size()));
    std::uint64_t magic;
    std::memcpy(&magic, b_.data() + b_.size() - 8, 8);
    if (magic != kMagic) fail("not a TensorFlow checkpoint index (bad table magic)");
    data::pb::Reader footer(std::string_view(b_).substr(b_.size() - 48, 40), b_.size() - 48);
    footer.read_varint();  // the metaindex block is not needed
    footer.read_varint();
    index_offset_ = footer.read_varint();
    index_size_ = footer.read_varint();
  }

  // Calls fn(key, value) for every entry of every data block.
  template <class F>
  void for_each(F&& fn) const {
    block(index_offset_, index_size_, [&](const std::string&, std::string_view handle) {
      data::pb::Reader h(handle, 0);
      const std::uint64_t offset = h.read_varint(), size = h.read_varint();
      block(offset, size, fn);
    });
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(path_ + ": " + what); }

  template <class F>
  void block(std::uint64_t offset, std::uint64_t size, F&& fn) const {
    if (offset + size + 5 > b_.size() || size < 4) fail("block at " + std::to_string(offset) + " runs past the file");
    if (b_[offset + size] != 0) fail("compressed blocks are not supported (block at " + std::to_string(offset) + ")");
    std::uint32_t restarts;
    std::memcpy(&restarts, b_.data() + offset + size - 4, 4);
    if (4 + 4 * std::uint64_t(restarts) > size) fail("bad restart count in block at " + std::to_string(offset));
    data::pb::Reader r(std::string_view(b_).substr(offset, size - 4 - 4 * restarts), offset);
    std::string key;
    while (!r.done()) {
      const std::uint64_t shared = r.read_varint(), unshared = r.read_varint(), value_size = r.read_varint();
      if (shared > key.size()) fail("bad key prefix in block at " + std::to_string(offset));
      const std::string_view rest = r.rest();
      if (unshared + value_size > rest.size()) fail("entry runs past its block at " + std::to_string(offset));
      key.resize(shared);
      key.append(rest.substr(0, unshared));
      fn(key, rest.substr(unshared, value_size));
      r = data::pb::Reader(rest.substr(unshared + value_size), 0);
    }
  }

  std::string b_, path_;
  std::uint64_t index_offset_ = 0, index_size_ = 0;
};

// BundleEntryProto {1 dtype, 2 shape {2 dim {1 size}}, 3 shard_id, 4 offset, 5 size, 6 crc32c}.
struct BundleEntry {
  std::uint64_t dtype = 0, offset = 0, size = 0, shard = 0;
  std::uint32_t crc = 0;
  std::vector<int64_t> shape;
};

BundleEntry parse_entry(std::string_view value) {
  BundleEntry e;
  data::pb::Reader r(value, 0);
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field == 1) e.dtype = r.read_varint();
    else if (field == 3) e.shard = r.read_varint();
    else if (field == 4) e.offset = r.read_varint();
    else if (field == 5) e.size = r.read_varint();
    else if (field == 6 && wire == data::pb::fixed32) e.crc = r.read_fixed32();
    else if (field == 2 && wire == data::pb::len) {
      data::pb::Reader shape = r.read_len();
      while (!shape.done()) {
        int w;
        if (shape.read_tag(w) != 2 || w != data::pb::len) {
          shape.skip(w);
          continue;
        }
        data::pb::Reader dim = shape.read_len();
        int64_t size = 0;
        while (!dim.done()) {
          int dw;
          if (dim.read_tag(dw) == 1 && dw == data::pb::varint)
            size = static_cast<int64_t>(dim.read_varint());
          else
            dim.skip(dw);
        }
        e.shape.push_back(size);
      }
    } else
      r.skip(wire);
  }
  return e;
}

}  // namespace

std::map<std::string, TfVariable> read_tf_checkpoint(const std::string& prefix) {
  const std::string index_path = prefix + ".index", data_path = prefix + ".data-00000-of-00001";
  const Table table(read_file(index_path), index_path);
  const std::string data = read_file(data_path);
  const std::string suffix = "/.ATTRIBUTES/VARIABLE_VALUE";
  std::map<std::string, TfVariable> vars;
  table.for_each([&](const std::string& key, std::string_view value) {
    if (key.empty() || key.find("OPTIMIZER_SLOT") != std::string::npos) return;
    if (key.size() <= suffix.size() || key.compare(key.size() - suffix.size(), suffix.size(), suffix) != 0) return;
    const BundleEntry e = parse_entry(value);
    if (e.dtype != 1) return;  // float32 only: counters and step variables are not weights
    const std::string name = key.substr(0, key.size() - suffix.size());
    if (e.shard != 0) throw std::runtime_error(index_path + ": " + name + ": only single-shard checkpoints are supported");
    if (e.offset + e.size > data.size())
      throw std::runtime_error(data_path + ": " + name + ": bytes [" + std::to_string(e.offset) + ", " +
                               std::to_string(e.offset + e.size) + ") run past the file (" +
                               std::to_string(data.size()) + " bytes)");
    int64_t count = 1;
    for (int64_t d : e.shape) count *= d;
    if (e.size != std::uint64_t(count) * 4)
      throw std::runtime_error(index_path + ": " + name + ": " + std::to_string(e.size) + " bytes for " +
                               std::to_string(count) + " float32 values");
    const std::uint32_t crc = data::crc32c_mask(data::crc32c(data.data() + e.offset, e.size));
    if (crc != e.crc)
      throw std::runtime_error(data_path + ": " + name + ": CRC-32C mismatch (stored " + std::to_string(e.crc) +
                               ", computed " + std::to_string(crc) + ")");
    TfVariable v;
    v.shape = e.shape;
    v.values.resize(count);
    std::memcpy(v.values.data(), data.data() + e.offset, e.size);
    vars.emplace(name, std::move(v));
  });
  return vars;
}

int64_t import_tf_checkpoint(DmcfImpl& model, const std::map<std::string, TfVariable>& variables) {
  // Our parameter -> the reference's variable; the trunk convolutions are _all_convs/2, /3, ... in the order
  // the model creates them (layer, output scale, input scale), which is ours too.
  std::vector<std::pair<std::string, std::string>> names;  // (parameter, variable)
  int next_conv = 2;
  for (const auto& child : model.named_children()) {
    const std::string& m = child.key();
    std::string path;
    if (m == "fluid_convs" || m == "obs_convs" || m == "fluid_dense" || m == "obs_dense") {
      path = "model/" + m;
    } else if (m == "sym_convs") {
      names.emplace_back("sym_convs.half_kernel", "model/sym_convs/0/kernel");
      continue;
    } else if (m.rfind("conv", 0) == 0) {
      path = "model/_all_convs/" + std::to_string(next_conv++) + "/1";
    } else if (m.rfind("dense", 0) == 0) {  // dense{l}_{s}: denses/{l-1}/{s}/0/{s}
      const auto us = m.find('_');
      const int l = std::stoi(m.substr(5, us - 5)), s = std::stoi(m.substr(us + 1));
      path = "model/denses/" + std::to_string(l - 1) + "/" + std::to_string(s) + "/0/" + std::to_string(s);
    } else {
      throw std::logic_error("import_tf_checkpoint: no reference name for module " + m);
    }
    const bool dense = m.find("dense") != std::string::npos;
    names.emplace_back(m + (dense ? ".weight" : ".kernel"), path + "/kernel");
    names.emplace_back(m + ".bias", path + "/bias");
  }

  auto params = model.named_parameters();
  std::ostringstream problems;
  std::vector<std::pair<at::Tensor, at::Tensor>> assignments;
  for (const auto& [param, var] : names) {
    at::Tensor* p = params.find(param);
    if (!p) throw std::logic_error("import_tf_checkpoint: the model has no parameter " + param);
    const auto it = variables.find(var);
    if (it == variables.end()) {
      problems << "\n  missing " << var << " (for " << param << ", shape " << p->sizes() << ")";
      continue;
    }
    at::Tensor value = torch::from_blob(const_cast<float*>(it->second.values.data()), it->second.shape,
                                        torch::kFloat);
    if (param.find(".weight") != std::string::npos && value.dim() == 2) value = value.t();  // [in, out] -> [out, in]
    if (value.sizes() != p->sizes()) {
      problems << "\n  " << var << " has shape " << value.sizes() << ", " << param << " needs " << p->sizes();
      continue;
    }
    assignments.emplace_back(*p, value);
  }
  if (!problems.str().empty())
    throw std::runtime_error("the checkpoint does not match the model:" + problems.str());
  torch::NoGradGuard no_grad;
  int64_t assigned = 0;
  for (auto& [p, v] : assignments) {
    p.copy_(v);
    assigned += p.numel();
  }
  return assigned;
}

}  // namespace dmcf
