// Atomic output: write to a temp file beside the target, rename on commit, remove it otherwise.
#pragma once

#include <string>

namespace dmcf::render {

class OutputFile {
 public:
  explicit OutputFile(std::string path);
  ~OutputFile();  // removes the temp file unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return temp_; }
  void commit();

 private:
  std::string path_, temp_;
  bool committed_ = false;
};

// The lower-case extension with its dot ("" when none).
std::string extension_of(const std::string& path);

}  // namespace dmcf::render
