// What compress_track learnt about one track at earlier tolerances, so that a call at another
// tolerance skips work whose result is provably the same: the budget refinement compresses
// every track a dozen times at different tolerances, and on dense noisy capture reduction keeps
// every key each time. Exact: a call with a memo returns what it returns without one.
//  - Reduction that keeps every key at tolerance T keeps every key at any T' <= T: a segment
//    admissible at T' is admissible at T, so the shortest path cannot get shorter, and the one
//    path through every key is unique; a track constant at T' would be constant at T.
//    For the same reason a reduction that needed K keys at T needs at least K at any T' <= T,
//    so a call that only wants fewer keys than that (a wider encoding must store fewer keys to
//    be smaller) is skipped.
//  - Quantizing a fixed set of keys picks the same codes at every tolerance (the search's
//    filters and score do not involve it); only whether the result is accepted does. A search
//    that failed at some key fails for every tolerance below that key's best angle. A search
//    over a reduced key set reuses the every-key search's code for a key whose choice did not
//    depend on its predecessor (no code was refused for it by the previous-key filter) and
//    whose code passes the filter against its new predecessor: no other code scores better.
// One memo belongs to one track and one set of reduction options (player, grid, duration,
// min_dot); it is not shared between threads.
#pragma once
#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rotclean/quantize.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {

namespace detail {
struct SourceCurve;  // source_curve.hpp (private)
}

struct CompressMemo {
  // The track's source curve (its dense grid), kept between calls when `keep_curve`: it does
  // not depend on the tolerance. The caller decides, as it costs about 200 bytes a key.
  bool keep_curve = false;
  std::shared_ptr<const detail::SourceCurve> curve;

  // The largest reduction tolerance seen to keep every key (negative: none yet). The result
  // itself is kept only when it holds half-turn midpoints; otherwise keep_every_key() rebuilds
  // it. Its measured error, when measured.
  double every_key_tol = -1.0;
  std::optional<ReduceResult> every_key_with_midpoints;
  std::size_t every_key_inserted = 0;
  double every_key_error = -1.0;

  // (tolerance, keys): reduction at that tolerance needed at least that many keys.
  std::vector<std::pair<double, std::size_t>> needs;
  // The most keys a reduction at `tol` is known to need (0: nothing known).
  std::size_t keys_needed(double tol) const {
    std::size_t k = 0;
    for (const auto& [t, keys] : needs)
      if (t >= tol) k = std::max(k, keys);
    return k;
  }

  // The quantizer's search over a fixed key set, per integer encoding: its codes (x, y, z, w per
  // key; the decoded values follow from them exactly), its largest key angle, and what playing
  // the decoded keys against the source measured.
  struct Search {
    double fails_below = 0.0;  // every tolerance below this fails at some key
    bool done = false;         // the fields below hold the whole search's result
    // Shared with the other search of the encoding when both searched the same keys (a track
    // that keeps every key: the every-key reduction's keys are the source's), `keys` saying which.
    // Packed, 2 bytes a key instead of 8 (quantize_search.hpp's pack_code, from the keys
    // searched): on a long clip they are held for every track.
    std::shared_ptr<const std::vector<std::uint16_t>> codes;
    std::string keys;  // a fingerprint of the times and keys searched
    // How the keys searched relate to the track's own: each one is the track's key as stored
    // (or made unit, as reduce makes it), negated where its code is marked so (kPackedFlip).
    // Then the codes alone give the decoded keys (packed_keys.hpp).
    enum class Keys { Other, AsStored, Unit } searched = Keys::Other;
    double max_angle_rad = 0.0;
    double played_error = 0.0;  // max_angle_error of the decoded keys against the source
    double length_error = 0.0;  // max_length_distortion of the decoded keys
  };
  Search int16, int8;      // over the every-key reduction's values
  Search plain16, plain8;  // over the source's every key (--no-reduce, or a shared time input)
  Search& search(Encoding e, bool plain) {
    if (plain) return e == Encoding::Int8 ? plain8 : plain16;
    return e == Encoding::Int8 ? int8 : int16;
  }
  // The source's every key played as Float against the source (measured when >= 0).
  double plain_float_error = -1.0;
};

}  // namespace rotclean
