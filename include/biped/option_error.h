// An invalid option of a library options struct: `field` is the option's name
// (a tool maps it to its flag), `message` says what is wrong and what is
// valid.  Every options struct of the library validates itself once and
// returns the first problem it finds.
#ifndef BIPED_OPTION_ERROR_H_
#define BIPED_OPTION_ERROR_H_

#include <string>

namespace biped {

struct OptionError {
  std::string field;
  std::string message;
};

}  // namespace biped

#endif  // BIPED_OPTION_ERROR_H_
