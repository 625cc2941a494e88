// libFuzzer target: the model reader and the expression parser on arbitrary bytes. The
// contract under test: bad input is refused with a model_error (or, for the parser alone, an
// expression_error), never a crash, a hang, another exception or a sanitizer report.
//   scripts/fuzz [SECONDS]   builds this with clang and runs it from the seed corpus
#include <ginac/ginac.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "expression.hpp"
#include "model.hpp"
#include "model_error.hpp"

namespace {

const GiNaC::symtab& symbols() {
  static const GiNaC::realsymbol x("x"), theta("theta"), theta_dot("theta_dot"), l("l");
  static const GiNaC::symtab table{{"x", x}, {"theta", theta}, {"theta_dot", theta_dot}, {"l", l}, {"Pi", GiNaC::Pi}};
  return table;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const elgen::model m = elgen::parse_model(text, elgen::standard_input_name);
    (void)m;
  } catch (const elgen::model_error&) {
  }
  try {
    (void)elgen::parse_expression(text, symbols());
  } catch (const elgen::expression_error&) {
  }
  return 0;
}
