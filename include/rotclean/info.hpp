// `rotclean info`: what is in a file — animations with duration and detected key rate, channels
// per path with key counts, interpolations and component types, sign flips and non-unit keys
// present, skins and joint counts.
#pragma once
#include <string>

#include "rotclean/document.hpp"

namespace rotclean {

std::string info_text(const Document& doc);
std::string info_json(const Document& doc);

}  // namespace rotclean
