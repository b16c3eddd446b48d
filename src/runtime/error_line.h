// The one line of a LibTorch error worth showing a user: c10::Error carries a backtrace after its message, and
// an error raised inside TorchScript carries a traceback whose last line is the error itself.
#pragma once

#include <c10/util/Exception.h>

#include <exception>
#include <string>

namespace dmcf {

inline std::string error_line(const std::exception& e) {
  const auto* te = dynamic_cast<const c10::Error*>(&e);
  std::string text = te ? te->msg() : e.what();
  const auto blank = [](char c) { return c == '\n' || c == ' '; };
  while (!text.empty() && blank(text.back())) text.pop_back();
  while (!text.empty() && blank(text.front())) text.erase(0, 1);
  const bool traceback = text.find("Traceback of TorchScript") != std::string::npos;
  const std::size_t cut = traceback ? text.rfind('\n') : text.find('\n');
  if (cut == std::string::npos) return text;
  return traceback ? text.substr(cut + 1) : text.substr(0, cut);
}

}  // namespace dmcf
