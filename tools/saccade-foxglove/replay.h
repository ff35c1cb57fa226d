// saccade-foxglove --replay: a recorded search (a ROS 1 bag saccaded wrote, docs/recording.md)
// as messages of the live channels (channels.h). Pure but for the JPEG encoding.
#pragma once

#include <cstdint>
#include <vector>

#include "channels.h"
#include "recording/bag_io.h"

namespace saccade::foxglove {

// The messages one bag message gives (stamp_ns: the time to give them): the wide left and
// telephoto images as JPEG, the PTU's joint states, the events and the search's state.
std::vector<Message> replayMessages(const bag::Message& m, std::int64_t stamp_ns);

// True for the topics replayMessages() uses.
bool replayWants(const std::string& topic);

}  // namespace saccade::foxglove
