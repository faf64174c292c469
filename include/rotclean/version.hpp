#pragma once
namespace rotclean {
inline constexpr const char* kVersion = "0.1.0";
}
