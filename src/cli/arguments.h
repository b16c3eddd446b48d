// The one command-line parser of the `dmcf` subcommands: each command declares its options and positionals,
// and every command reports bad arguments the same way on stderr, followed by its usage, with exit code 2:
//   dmcf CMD: OPTION: expected WHAT, got 'VALUE'
//   dmcf CMD: unexpected argument 'X'
//   dmcf CMD: OPTION needs a value
//   dmcf CMD: OPTION is required        (several: "A, B and C are required")
// --help or -h prints the usage on stdout (exit code 0). Values follow their option ("--out DIR") or are
// joined to it ("--out=DIR"). No torch here.
#pragma once

#include <cstdint>
#include <functional>
#include <iostream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace dmcf::cli {

// A value that does not convert; what() says what was expected ("an integer >= 1"). The parser adds the option
// and the value.
struct BadValue : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// The conversions behind ArgParser, for custom options (lists, WxH). They throw BadValue.
// An integer in [min, max]; `bounded`: the messages name min (else it is only the type's limit).
long long to_integer(const std::string& text, long long min, long long max, bool bounded);
unsigned long long to_unsigned(const std::string& text, unsigned long long min, unsigned long long max);
template <class T>
T to_integer(const std::string& text, T min = std::numeric_limits<T>::min()) {
  static_assert(std::is_integral_v<T>);
  constexpr T max = std::numeric_limits<T>::max();
  if constexpr (std::is_signed_v<T>)
    return T(to_integer(text, min, max, min != std::numeric_limits<T>::min()));
  else
    return T(to_unsigned(text, min, max));
}
// A finite number; `min` bounds it from below (`above`: strictly).
double to_real(const std::string& text, double min = -std::numeric_limits<double>::infinity(), bool above = false);
// "a,b,,c" -> {"a", "b", "", "c"}; "" -> {}.
std::vector<std::string> split_list(const std::string& text, char separator = ',');

class ArgParser {
 public:
  // `command` as messages name it ("dmcf render"); `usage` is printed with every error and for --help.
  ArgParser(std::string command, std::string usage);

  // Each declares an option that takes a value (a flag takes none) and stores it when given; the last one given
  // wins, except for repeated() (all, in order) and custom() (called for each).
  ArgParser& value(const std::string& name, std::string* out);
  template <class T>
  ArgParser& integer(const std::string& name, T* out, T min = std::numeric_limits<T>::min()) {
    return custom(name, [out, min](const std::string& v) { *out = to_integer<T>(v, min); });
  }
  ArgParser& real(const std::string& name, double* out, double min = -std::numeric_limits<double>::infinity(),
                  bool above = false);
  // One of `choices` ("expected gns, dmcf or hdf5").
  ArgParser& choice(const std::string& name, std::string* out, std::vector<std::string> choices);
  ArgParser& repeated(const std::string& name, std::vector<std::string>* out);
  ArgParser& flag(const std::string& name, bool* out);
  // `convert` reads the value; a BadValue it throws becomes "OPTION: expected ..., got '...'".
  ArgParser& custom(const std::string& name, std::function<void(const std::string&)> convert);
  // The option declared last must be given.
  ArgParser& required();
  // The arguments that do not start with '-', in order; each one declared must be given.
  ArgParser& positional(const std::string& name, std::string* out);

  // Parses `args`: nullopt to go on, or the exit code to return at once (0 after --help, 2 after a message).
  std::optional<int> parse(const std::vector<std::string>& args, std::ostream& out = std::cout,
                           std::ostream& err = std::cerr) const;

  // A check of the command's own after parse(): prints "dmcf CMD: MESSAGE" and the usage; returns 2.
  int fail(const std::string& message, std::ostream& err = std::cerr) const;

 private:
  struct Option {
    std::string name;
    bool takes_value;
    std::function<void(const std::string&)> set;
    bool required;
  };
  struct Positional {
    std::string name;
    std::string* out;
  };
  const Option* find(const std::string& name) const;

  std::string command_, usage_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
};

// --overwrite: every command that writes an output refuses an existing one without it (output::check_target).
void add_overwrite_flag(ArgParser& p, bool& overwrite);
extern const char* const kOverwriteHelp;  // its usage line

}  // namespace dmcf::cli
