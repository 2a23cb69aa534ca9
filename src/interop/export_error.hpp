#pragma once
// The one exception type of demlab::interop: bad export requests (unknown format, a snapshot
// that does not exist, a payload without what the format needs). The message names the option
// and what is allowed, so the CLI can print it as is.
#include <stdexcept>

namespace demlab::interop {

class ExportError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

}  // namespace demlab::interop
