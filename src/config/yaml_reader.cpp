#include "config/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace dmcf::config {
namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  if (n.IsMap()) return "a map";
  return "nothing";
}

}  // namespace

std::string read_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the config file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

YAML::Node parse_yaml(const std::string& text, const std::string& file) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
}

void YamlReader::fail(const YAML::Node& n, const std::string& path, const std::string& msg) const {
  const int line = n.IsDefined() && n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
  throw std::runtime_error(file_ + (line ? ":" + std::to_string(line) : "") + ": key '" + path + "': " + msg);
}

void YamlReader::expected(const YAML::Node& n, const std::string& path, const std::string& what) const {
  fail(n, path, "expected " + what + ", found " + describe(n));
}

void YamlReader::keys(const YAML::Node& n, const std::string& path, const std::vector<std::string>& allowed) const {
  if (!n.IsMap()) expected(n, path.empty() ? "(top level)" : path, "a map");
  for (const auto& kv : n) {
    const std::string key = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    const auto nearest = std::min_element(allowed.begin(), allowed.end(), [&](const auto& a, const auto& b) {
      return edit_distance(key, a) < edit_distance(key, b);
    });
    const int line = kv.first.Mark().line + 1;
    throw std::runtime_error(file_ + ":" + std::to_string(line) + ": unknown key '" + join(path, key) +
                             "'; the nearest valid key is '" + *nearest + "'");
  }
}

double YamlReader::number(const YAML::Node& n, const std::string& path) const {
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) expected(n, path, "a number");
  return v;
}

double YamlReader::positive(const YAML::Node& n, const std::string& path) const {
  const double v = number(n, path);
  if (!(v > 0)) expected(n, path, "a number > 0");
  return v;
}

double YamlReader::non_negative(const YAML::Node& n, const std::string& path) const {
  const double v = number(n, path);
  if (v < 0) expected(n, path, "a number >= 0");
  return v;
}

long YamlReader::integer(const YAML::Node& n, const std::string& path, long min) const {
  long v = 0;
  if (!n.IsScalar() || !YAML::convert<long>::decode(n, v) || v < min)
    expected(n, path, "an integer >= " + std::to_string(min));
  return v;
}

bool YamlReader::boolean(const YAML::Node& n, const std::string& path) const {
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) expected(n, path, "true or false");
  return v;
}

std::string YamlReader::text(const YAML::Node& n, const std::string& path) const {
  if (!n.IsScalar()) expected(n, path, "a string");
  return n.Scalar();
}

std::vector<double> YamlReader::numbers(const YAML::Node& n, const std::string& path) const {
  if (!n.IsSequence()) expected(n, path, "a list of numbers");
  std::vector<double> v;
  for (std::size_t k = 0; k < n.size(); ++k) v.push_back(number(n[k], path + "[" + std::to_string(k) + "]"));
  return v;
}

std::vector<int64_t> YamlReader::integers(const YAML::Node& n, const std::string& path, long min) const {
  if (!n.IsSequence()) expected(n, path, "a list of integers");
  std::vector<int64_t> v;
  for (std::size_t k = 0; k < n.size(); ++k) v.push_back(integer(n[k], path + "[" + std::to_string(k) + "]", min));
  return v;
}

}  // namespace dmcf::config
