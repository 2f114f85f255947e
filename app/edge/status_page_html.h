#pragma once
// The status page itself: one HTML document with its style and script, which polls
// /status.json twice a second and reloads /frame.jpg when a new frame is there. It only reads.
#include <string_view>

namespace dfgap::edge {

std::string_view status_page_html();

}  // namespace dfgap::edge
