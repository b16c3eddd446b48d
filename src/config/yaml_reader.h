// Typed values out of a YAML config file. Every error names the file, the line and the key path; an
// unknown key also names the nearest valid key.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

namespace dmcf::config {

// The text of a config file; throws "FILE: cannot open the config file".
std::string read_config_file(const std::string& path);
// Parses YAML text; throws "FILE:LINE: not valid YAML: ..." (`file` names the text in messages).
YAML::Node parse_yaml(const std::string& text, const std::string& file);

class YamlReader {
 public:
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& path, const std::string& msg) const;
  [[noreturn]] void expected(const YAML::Node& n, const std::string& path, const std::string& what) const;

  // n must be a map whose keys are all in `allowed`.
  void keys(const YAML::Node& n, const std::string& path, const std::vector<std::string>& allowed) const;
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  double number(const YAML::Node& n, const std::string& path) const;
  double positive(const YAML::Node& n, const std::string& path) const;
  double non_negative(const YAML::Node& n, const std::string& path) const;
  long integer(const YAML::Node& n, const std::string& path, long min) const;
  bool boolean(const YAML::Node& n, const std::string& path) const;
  std::string text(const YAML::Node& n, const std::string& path) const;
  std::vector<double> numbers(const YAML::Node& n, const std::string& path) const;
  std::vector<int64_t> integers(const YAML::Node& n, const std::string& path, long min) const;

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace dmcf::config
