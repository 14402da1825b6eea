// The one kind of error the core reports. It is thrown at the API edge, before any work
// is done (a draw with bad parameters draws nothing), never from a hot loop. The message
// is one line: what is wrong and where ("draw_elements: index 57 at position 12 is out
// of range for 40 vertices").
#pragma once

#include <stdexcept>
#include <string>

namespace xh {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace xh
