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
//    that failed at some key fails for every tolerance below that key's best angle.
// One memo belongs to one track and one set of reduction options (player, grid, duration,
// min_dot); it is not shared between threads.
#pragma once
#include <algorithm>
#include <utility>
#include <vector>

#include "rotclean/quantize.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {

struct CompressMemo {
  // The largest reduction tolerance seen to keep every key (negative: none yet), that result,
  // and whether its max_angle_rad was measured.
  double every_key_tol = -1.0;
  ReduceResult every_key;
  bool every_key_measured = false;

  // (tolerance, keys): reduction at that tolerance needed at least that many keys.
  std::vector<std::pair<double, std::size_t>> needs;
  // The most keys a reduction at `tol` is known to need (0: nothing known).
  std::size_t keys_needed(double tol) const {
    std::size_t k = 0;
    for (const auto& [t, keys] : needs)
      if (t >= tol) k = std::max(k, keys);
    return k;
  }

  // The quantizer's search over every_key's values, per integer encoding.
  struct Search {
    double fails_below = 0.0;  // every tolerance below this fails at some key
    bool done = false;         // `track` holds the whole search's result
    QuantizedTrack track;
    double played_error = 0.0;  // max_angle_error of track.decoded against the source
    double length_error = 0.0;  // max_length_distortion(track.decoded)
  };
  Search int16, int8;      // over every_key's values
  Search plain16, plain8;  // over the source's every key (--no-reduce, or a shared time input)
  Search& search(Encoding e, bool plain) {
    if (plain) return e == Encoding::Int8 ? plain8 : plain16;
    return e == Encoding::Int8 ? int8 : int16;
  }
  // The source's every key played as Float against the source (measured when >= 0).
  double plain_float_error = -1.0;
};

}  // namespace rotclean
