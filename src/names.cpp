// String names of the small enums, as they appear in reports and in glTF JSON.
#include "rotclean/document.hpp"
#include "rotclean/track.hpp"

namespace rotclean {

const char* to_string(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::Step:
      return "STEP";
    case Interpolation::Linear:
      return "LINEAR";
    case Interpolation::CubicSpline:
      return "CUBICSPLINE";
  }
  return "?";
}

const char* to_string(Blend blend) { return blend == Blend::Slerp ? "slerp" : "nlerp"; }

const char* to_string(Player player) {
  switch (player) {
    case Player::Slerp:
      return "slerp";
    case Player::Nlerp:
      return "nlerp";
    case Player::Both:
      return "both";
  }
  return "?";
}

const char* to_string(Encoding encoding) {
  switch (encoding) {
    case Encoding::Float:
      return "float";
    case Encoding::Int16:
      return "16";
    case Encoding::Int8:
      return "8";
  }
  return "?";
}

const char* to_string(Path path) {
  switch (path) {
    case Path::Translation:
      return "translation";
    case Path::Rotation:
      return "rotation";
    case Path::Scale:
      return "scale";
    case Path::Weights:
      return "weights";
  }
  return "?";
}

}  // namespace rotclean
