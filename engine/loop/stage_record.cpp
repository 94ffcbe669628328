// Stage 7, record: this tick's row of the recording, from the recording schema, straight into the
// recording's preallocated ring (no allocation).
#include "engine/loop/recording_schema.hpp"
#include "engine/loop/stages.hpp"

namespace graspd::engine {

void record(const Model& model, SessionData& d) { write_recording_row(model, d, d.recording.append()); }

}  // namespace graspd::engine
