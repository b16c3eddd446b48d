#include <catch2/catch.hpp>

#include <sstream>

#include "cli/arguments.h"

using dmcf::cli::ArgParser;
using dmcf::cli::BadValue;
using Args = std::vector<std::string>;

namespace {

const char* const kUsage = "usage: dmcf demo --in F [--every K]\n";

// What one parse() returned and printed.
struct Outcome {
  std::optional<int> code;
  std::string out, err;
};

Outcome run(const ArgParser& p, const Args& args) {
  std::ostringstream out, err;
  const auto code = p.parse(args, out, err);
  return {code, out.str(), err.str()};
}

// The message a bad command line gets: one line naming the command, then the usage; exit code 2.
void check_error(const ArgParser& p, const Args& args, const std::string& message) {
  const Outcome o = run(p, args);
  INFO(message);
  CHECK(o.code == std::optional<int>(2));
  CHECK(o.out.empty());
  CHECK(o.err == "dmcf demo: " + message + "\n" + kUsage);
}

}  // namespace

TEST_CASE("ArgParser stores values, integers, reals, flags, repeated options and positionals", "[cli]") {
  std::string in, out = "default";
  int every = 1;
  long offset = 0;
  std::uint64_t seed = 7;
  double fps = 0, radius = 0.5;
  bool resume = false, quiet = false;
  std::vector<std::string> sets;
  std::string src, dst;
  ArgParser p("dmcf demo", kUsage);
  p.value("--in", &in).required().value("--out", &out).integer("--every", &every, 1).integer("--offset", &offset);
  p.integer("--seed", &seed).real("--fps", &fps).real("--radius", &radius, 0.0, true);
  p.flag("--resume", &resume).flag("--quiet", &quiet).repeated("--set", &sets);
  p.positional("SRC", &src).positional("DST", &dst);

  const Outcome o = run(p, {"a", "--in", "x.h5", "--every=3", "--offset", "-4", "--seed", "18446744073709551615",
                            "--fps", "2.5e1", "--resume", "--set", "k=1", "b", "--set=k=2", "--in", "y.h5"});
  CHECK_FALSE(o.code);
  CHECK(o.out.empty());
  CHECK(o.err.empty());
  CHECK(in == "y.h5");  // the last one wins
  CHECK(out == "default");
  CHECK(every == 3);
  CHECK(offset == -4);
  CHECK(seed == 18446744073709551615ull);
  CHECK(fps == 25.0);
  CHECK(radius == 0.5);
  CHECK(resume);
  CHECK_FALSE(quiet);
  CHECK(sets == Args{"k=1", "k=2"});
  CHECK(src == "a");
  CHECK(dst == "b");
}

TEST_CASE("ArgParser: --help and -h print the usage on stdout and return 0", "[cli]") {
  std::string in;
  ArgParser p("dmcf demo", kUsage);
  p.value("--in", &in).required();
  for (const char* help : {"--help", "-h"}) {
    const Outcome o = run(p, {help});  // before the required check
    CHECK(o.code == std::optional<int>(0));
    CHECK(o.out == kUsage);
    CHECK(o.err.empty());
  }
  // After a bad argument the error comes first.
  check_error(p, {"--bogus", "--help"}, "unexpected argument '--bogus'");
}

TEST_CASE("ArgParser: every error has the one format and exit code 2", "[cli]") {
  std::string in, to, src;
  int every = 1;
  double fps = 0, noise = 0, speed = 1;
  bool resume = false;
  ArgParser p("dmcf demo", kUsage);
  p.value("--in", &in).integer("--every", &every, 1).real("--fps", &fps).real("--noise", &noise, 0.0);
  p.real("--speed", &speed, 0.0, true).flag("--resume", &resume).choice("--to", &to, {"gns", "dmcf", "hdf5"});
  p.positional("SRC", &src);

  check_error(p, {"a", "b"}, "unexpected argument 'b'");
  check_error(p, {"a", "--bogus", "1"}, "unexpected argument '--bogus'");
  check_error(p, {"a", "-x"}, "unexpected argument '-x'");
  check_error(p, {"a", "--resume=yes"}, "unexpected argument '--resume=yes'");
  check_error(p, {"a", "--in"}, "--in needs a value");
  check_error(p, {"--every", "0", "a"}, "--every: expected an integer >= 1, got '0'");
  check_error(p, {"--every", "2.5"}, "--every: expected an integer >= 1, got '2.5'");
  check_error(p, {"--every", " 2"}, "--every: expected an integer >= 1, got ' 2'");
  check_error(p, {"--every="}, "--every: expected an integer >= 1, got ''");
  check_error(p, {"--every", "99999999999"}, "--every: expected an integer from 1 to 2147483647, got '99999999999'");
  check_error(p, {"--fps", "fast"}, "--fps: expected a number, got 'fast'");
  check_error(p, {"--fps", "inf"}, "--fps: expected a number, got 'inf'");
  check_error(p, {"--noise", "-1"}, "--noise: expected a number >= 0, got '-1'");
  check_error(p, {"--speed", "0"}, "--speed: expected a number > 0, got '0'");
  check_error(p, {"--to", "csv"}, "--to: expected gns, dmcf or hdf5, got 'csv'");
  check_error(p, {}, "SRC is required");
}

TEST_CASE("ArgParser: required options and positionals are named together", "[cli]") {
  std::string a, b, c, src, dst;
  ArgParser p("dmcf demo", kUsage);
  p.value("--a", &a).required().value("--b", &b).required().value("--c", &c).required();
  check_error(p, {"--b", "x"}, "--a and --c are required");
  check_error(p, {}, "--a, --b and --c are required");
  check_error(p, {"--a", "x", "--b", "y"}, "--c is required");
  ArgParser q("dmcf demo", kUsage);
  q.positional("SRC", &src).positional("DST", &dst);
  check_error(q, {}, "SRC and DST are required");
  check_error(q, {"x"}, "DST is required");
  check_error(q, {"x", "y", "z"}, "unexpected argument 'z'");
}

TEST_CASE("ArgParser: custom conversions and the command's own checks use the same format", "[cli]") {
  std::vector<long> counts;
  ArgParser p("dmcf demo", kUsage);
  p.custom("--particles", [&](const std::string& v) {
    for (const auto& part : dmcf::cli::split_list(v)) counts.push_back(dmcf::cli::to_integer<long>(part, 1));
  });
  CHECK_FALSE(run(p, {"--particles", "10,20", "--particles=30"}).code);
  CHECK(counts == std::vector<long>{10, 20, 30});
  check_error(p, {"--particles", "10,,20"}, "--particles: expected an integer >= 1, got '10,,20'");

  std::ostringstream err;
  CHECK(p.fail("give one of --model and --config", err) == 2);
  CHECK(err.str() == std::string("dmcf demo: give one of --model and --config\n") + kUsage);
}

TEST_CASE("the conversions: integers, reals and lists", "[cli]") {
  using dmcf::cli::split_list;
  using dmcf::cli::to_integer;
  using dmcf::cli::to_real;
  CHECK(to_integer<int>("-2147483648") == -2147483648);
  CHECK_THROWS_WITH(to_integer<int>("2147483648"), "an integer from -2147483648 to 2147483647");
  CHECK_THROWS_WITH(to_integer<int>("x"), "an integer");
  CHECK(to_integer<std::size_t>("0", 0) == 0);
  CHECK_THROWS_WITH(to_integer<std::uint64_t>("-3", 0), "an integer >= 0");
  CHECK_THROWS_WITH(to_integer<std::uint64_t>("18446744073709551616", 0),
                    "an integer from 0 to 18446744073709551615");
  CHECK_THROWS_AS(to_integer<long>("12abc"), BadValue);
  CHECK(to_real("-0.25") == -0.25);
  CHECK(to_real("1e-3", 0, true) == 0.001);
  CHECK_THROWS_WITH(to_real("nan"), "a number");
  CHECK_THROWS_WITH(to_real("0.5x", 0), "a number >= 0");
  CHECK(split_list("") == Args{});
  CHECK(split_list("a") == Args{"a"});
  CHECK(split_list("a,,b,") == Args{"a", "", "b", ""});
  CHECK(split_list("640x320", 'x') == Args{"640", "320"});
}
