// Text files in and out, the same for every command: written whole through write_file (a file is complete or
// absent), read whole; errors name the file. No torch here.
#pragma once

#include <filesystem>
#include <string>

namespace dmcf::output {

// Writes `text` (bytes as given) to `path` with write_file. Throws std::runtime_error naming the file.
void write_text(const std::filesystem::path& path, const std::string& text);

// The whole file. Throws std::runtime_error naming the file when it cannot be read.
std::string read_text(const std::filesystem::path& path);

}  // namespace dmcf::output
