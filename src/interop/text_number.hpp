#pragma once
// Numbers as text for the exports: shortest round-trip form, independent of the C locale, so a
// reader that parses the text gets back exactly the payload's float64 values.
#include <string>

namespace demlab::interop {

/// Shortest decimal text that parses back to `v` ("0.1", "1e-07", "nan", "inf").
std::string number_text(double v);

/// `v` as an integer when it holds one (ids, counts, steps), else number_text(v).
std::string integer_text(double v);

}  // namespace demlab::interop
