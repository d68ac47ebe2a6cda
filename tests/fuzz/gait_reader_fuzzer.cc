// libFuzzer target: the gait-file reader (src/gait.cc) on arbitrary bytes.
// Whatever the input, ParseGait returns (true, or false with a message that
// names the line) without crashing, hanging or reading out of bounds; a gait
// it accepts can be interpolated and checked.  The seed corpus is
// tests/fuzz/corpus/gait (the committed gaits and malformed variants).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "biped/gait.h"
#include "biped/model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  biped::Gait gait;
  std::string error;
  if (!biped::ParseGait(text, "fuzz", &gait, &error)) {
    if (error.rfind("fuzz:", 0) != 0) std::abort();  // the message names the input
    return 0;
  }
  static const biped::BipedModel model;
  // What a reader does next with an accepted gait: finite, in-range values.
  const double periodicity = biped::GaitPeriodicityError(model, gait);
  const biped::LowestSwingFoot lowest = biped::FindLowestSwingFoot(model, gait);
  if (std::isnan(periodicity) || lowest.node < 1 || lowest.node >= gait.N) std::abort();
  for (const double s : {-1.0, 0.0, 0.37, 1.0, 2.0}) {
    const biped::GaitState state = biped::InterpolateGait(gait, s * gait.T);
    if (!state.q.allFinite() || !state.qd.allFinite()) std::abort();
  }
  return 0;
}
