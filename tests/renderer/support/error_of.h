#pragma once
// The InputError a call throws, or a test failure when it throws none.
#include <gtest/gtest.h>

#include "common/error.h"

namespace sonar::test {

template <class F>
InputError error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError thrown";
  return InputError("", "", "");
}

}  // namespace sonar::test
