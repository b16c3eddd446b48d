// Writes the export test cases (export_cases.h) for tests/export/test_export.py: DIR/<case>/ with the model
// file, its TorchScript export, the inputs and the native step's result.
//
//   export_case DIR
#include <cstdio>
#include <exception>

#include "export_cases.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: export_case DIR\n");
    return 2;
  }
  try {
    uint64_t seed = 200;
    for (const auto& c : dmcf::test::export_cases()) dmcf::test::write_case(c, std::string(argv[1]) + "/" + c.name, seed++);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "export_case: %s\n", e.what());
    return 1;
  }
}
