// libFuzzer's entry point: every input goes through the target; the
// project's located errors are normal outcomes.
#include <cstddef>
#include <cstdint>

#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sonar::fuzz::fuzz_input({reinterpret_cast<const char*>(data), size});
  return 0;
}
