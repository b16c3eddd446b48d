#include "cli/arguments.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <utility>

namespace dmcf::cli {

namespace {

// strto* skip leading white space; a value with it is a typing error.
bool starts_like_number(const std::string& text) { return !text.empty() && !std::isspace((unsigned char)text[0]); }

template <class T>
std::string text_of(T v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// A bad argument: the message after "dmcf CMD: ".
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "a", "a and b", "a, b and c" (or "or").
std::string joined(const std::vector<std::string>& words, const char* last) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) s += (i == 0 ? "" : i + 1 == words.size() ? last : ", ") + words[i];
  return s;
}

}  // namespace

long long to_integer(const std::string& text, long long min, long long max, bool bounded) {
  const std::string expected = bounded ? "an integer >= " + text_of(min) : "an integer";
  char* end = nullptr;
  errno = 0;
  const long long v = starts_like_number(text) ? std::strtoll(text.c_str(), &end, 10) : 0;
  if (!end || *end) throw BadValue(expected);
  if (bounded && v < min) throw BadValue(expected);
  if (errno == ERANGE || v < min || v > max) throw BadValue("an integer from " + text_of(min) + " to " + text_of(max));
  return v;
}

unsigned long long to_unsigned(const std::string& text, unsigned long long min, unsigned long long max) {
  const std::string expected = "an integer >= " + text_of(min);
  char* end = nullptr;
  errno = 0;
  // strtoull takes "-3" as 2^64 - 3.
  const bool ok = starts_like_number(text) && text[0] != '-';
  const unsigned long long v = ok ? std::strtoull(text.c_str(), &end, 10) : 0;
  if (!end || *end || v < min) throw BadValue(expected);
  if (errno == ERANGE || v > max) throw BadValue("an integer from " + text_of(min) + " to " + text_of(max));
  return v;
}

double to_real(const std::string& text, double min, bool above) {
  const std::string expected =
      std::isinf(min) ? "a number" : std::string("a number ") + (above ? "> " : ">= ") + text_of(min);
  char* end = nullptr;
  const double v = starts_like_number(text) ? std::strtod(text.c_str(), &end) : 0;
  if (!end || *end || !std::isfinite(v) || v < min || (above && v == min)) throw BadValue(expected);
  return v;
}

std::vector<std::string> split_list(const std::string& text, char separator) {
  std::vector<std::string> parts;
  if (text.empty()) return parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = text.find(separator, start);
    parts.push_back(text.substr(start, at - start));
    if (at == std::string::npos) return parts;
    start = at + 1;
  }
}

ArgParser::ArgParser(std::string command, std::string usage) : command_(std::move(command)), usage_(std::move(usage)) {}

ArgParser& ArgParser::value(const std::string& name, std::string* out) {
  return custom(name, [out](const std::string& v) { *out = v; });
}

ArgParser& ArgParser::real(const std::string& name, double* out, double min, bool above) {
  return custom(name, [out, min, above](const std::string& v) { *out = to_real(v, min, above); });
}

ArgParser& ArgParser::choice(const std::string& name, std::string* out, std::vector<std::string> choices) {
  return custom(name, [out, choices = std::move(choices)](const std::string& v) {
    for (const auto& c : choices)
      if (v == c) {
        *out = v;
        return;
      }
    throw BadValue(joined(choices, " or "));
  });
}

ArgParser& ArgParser::repeated(const std::string& name, std::vector<std::string>* out) {
  return custom(name, [out](const std::string& v) { out->push_back(v); });
}

ArgParser& ArgParser::flag(const std::string& name, bool* out) {
  options_.push_back({name, false, [out](const std::string&) { *out = true; }, false});
  return *this;
}

ArgParser& ArgParser::custom(const std::string& name, std::function<void(const std::string&)> convert) {
  options_.push_back({name, true, std::move(convert), false});
  return *this;
}

ArgParser& ArgParser::required() {
  if (options_.empty()) throw std::logic_error(command_ + ": required() before any option");
  options_.back().required = true;
  return *this;
}

ArgParser& ArgParser::positional(const std::string& name, std::string* out) {
  positionals_.push_back({name, out});
  return *this;
}

const ArgParser::Option* ArgParser::find(const std::string& name) const {
  for (const auto& o : options_)
    if (o.name == name) return &o;
  return nullptr;
}

std::optional<int> ArgParser::parse(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) const {
  try {
    std::vector<const Option*> given;
    std::size_t positionals = 0;
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--help" || a == "-h") {
        out << usage_;
        return 0;
      }
      if (a.size() < 2 || a[0] != '-') {
        if (positionals == positionals_.size()) throw UsageError("unexpected argument '" + a + "'");
        *positionals_[positionals++].out = a;
        continue;
      }
      const std::size_t eq = a.rfind("--", 0) == 0 ? a.find('=') : std::string::npos;
      const std::string name = a.substr(0, eq);
      const Option* o = find(name);
      if (!o || (eq != std::string::npos && !o->takes_value)) throw UsageError("unexpected argument '" + a + "'");
      std::string v;
      if (eq != std::string::npos) {
        v = a.substr(eq + 1);
      } else if (o->takes_value) {
        if (i + 1 == args.size()) throw UsageError(name + " needs a value");
        v = args[++i];
      }
      try {
        o->set(v);
      } catch (const BadValue& e) {
        throw UsageError(name + ": expected " + e.what() + ", got '" + v + "'");
      }
      given.push_back(o);
    }
    std::vector<std::string> missing;
    for (std::size_t k = positionals; k < positionals_.size(); ++k) missing.push_back(positionals_[k].name);
    for (const auto& o : options_) {
      bool seen = false;
      for (const Option* g : given) seen = seen || g == &o;
      if (o.required && !seen) missing.push_back(o.name);
    }
    if (!missing.empty())
      throw UsageError(joined(missing, " and ") + (missing.size() == 1 ? " is required" : " are required"));
  } catch (const UsageError& e) {
    return fail(e.what(), err);
  }
  return std::nullopt;
}

int ArgParser::fail(const std::string& message, std::ostream& err) const {
  err << command_ << ": " << message << "\n" << usage_;
  return 2;
}

const char* const kOverwriteHelp =
    "  --overwrite         replace an existing output whole (without it an existing output is refused)\n";

void add_overwrite_flag(ArgParser& p, bool& overwrite) { p.flag("--overwrite", &overwrite); }

}  // namespace dmcf::cli
