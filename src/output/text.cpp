#include "output/text.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "output/output.h"

namespace dmcf::output {

void write_text(const std::filesystem::path& path, const std::string& text) {
  write_file(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw std::runtime_error(path.string() + ": cannot write");
  });
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::stringstream s;
  s << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path.string() + ": cannot read");
  return s.str();
}

}  // namespace dmcf::output
