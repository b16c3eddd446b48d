#include "model_file/model_file.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "models/cconv.h"
#include "models/dmcf.h"
#include "models/gns.h"
#include "models/pointnet.h"
#include "models/scripted_model.h"
#include "output/output.h"
#include "runtime/error_line.h"

namespace fs = std::filesystem;

namespace dmcf {

ModelPtr build_model(const config::Config& config) {
  const config::ModelConfig& m = config.model;
  try {
    if (m.name == "cconv") return std::make_shared<CconvImpl>(m.cconv);
    if (m.name == "pointnet") return std::make_shared<PointnetImpl>(m.pointnet);
    if (m.name == "gns") return std::make_shared<GnsImpl>(m.gns);
    if (m.name == "dmcf") return std::make_shared<DmcfImpl>(m.dmcf);
    throw std::invalid_argument("model.name: expected one of dmcf, cconv, pointnet, gns, got '" + m.name + "'");
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(config.file + ": " + e.what());
  }
}

void save_model(const std::string& path, const config::Config& config, StepModel& model) {
  torch::serialize::OutputArchive archive;
  archive.write("dmcf_config", c10::IValue(config.text));
  model.save(archive);
  output::write_file(path, [&](const std::filesystem::path& tmp) {
    try {
      archive.save_to(tmp.string());
    } catch (const c10::Error& e) {
      throw std::runtime_error(path + ": cannot write the model file (" + error_line(e) + ")");
    }
  });
}

LoadedModel load_model(const std::string& path, c10::Device device) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path, c10::Device(c10::kCPU));
  } catch (const c10::Error& e) {
    throw std::runtime_error(path + ": not a dmcf model file (" + error_line(e) + ")");
  }
  c10::IValue text;
  if (!archive.try_read("dmcf_config", text) || !text.isString())
    throw std::runtime_error(path + ": not a dmcf model file (no config inside)");
  LoadedModel m;
  m.config = config::parse_config(text.toStringRef(), path + " (its config)");
  m.model = build_model(m.config);
  try {
    m.model->load(archive);
  } catch (const c10::Error& e) {
    throw std::runtime_error(path + ": the parameters do not match its config (" +
                             error_line(e) + ")");
  }
  m.model->to(device);
  return m;
}

NamedModel load_any_model(const std::string& path, c10::Device device) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw std::runtime_error("model '" + path + "': no such file");
  NamedModel out{path, fs::path(path).filename().string(), nullptr, {}};
  try {
    LoadedModel loaded = load_model(path, device);
    out.model = loaded.model;
    out.gravity = loaded.config.data.gravity;
    return out;
  } catch (const std::exception& model_error) {
    // Not a model file: an exported TorchScript module has a forward method (a model file's archive has none).
    torch::jit::Module m;
    try {
      m = torch::jit::load(path, device);
    } catch (const c10::Error& e) {
      throw std::runtime_error(std::string(model_error.what()) + "; nor a TorchScript module (" + error_line(e) +
                               ")");
    }
    if (!m.find_method("forward")) throw;
    if (m.hasattr("model_config")) {
      try {
        out.gravity = config::parse_config(m.attr("model_config").toStringRef(), path).data.gravity;
      } catch (const std::exception&) {  // a config of another version: the default gravity
      }
    }
    out.model = make_scripted_model(std::move(m), path);
    return out;
  }
}

std::string default_label(const std::string& path) {
  const fs::path p(path);
  if (p.filename() == "model") {
    const fs::path dir = fs::absolute(p).parent_path().filename();
    if (!dir.empty()) return dir.string();
  }
  return p.stem().string();
}

}  // namespace dmcf
