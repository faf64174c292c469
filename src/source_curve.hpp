// One LINEAR rotation track as keyframe reduction samples it (private to the library): its keys
// in double (unit, with the half-turn midpoints of reduce.hpp inserted) and the dense grid of
// every key plus `subdivisions` points between consecutive keys on their short-arc slerp.
//
// Promise: the curve depends on the track, min_dot and subdivisions only, never on a tolerance,
// so one curve serves every reduction of the track and every max_angle_error against it;
// reduce() and max_angle_error() build the same curve when given none, so a caller that keeps
// one gets exactly what they return.
#pragma once
#include <cstddef>
#include <glm/ext/quaternion_double.hpp>
#include <glm/gtc/quaternion.hpp>
#include <span>
#include <vector>

#include "rotclean/reduce.hpp"

namespace rotclean::detail {

// The source curve sampled on the dense grid: every key plus `per_key - 1` points between keys.
struct Grid {
  int per_key = 1;            // grid points per source interval (subdivisions + 1)
  std::vector<double> t;      // grid times
  std::vector<glm::dquat> q;  // source curve (short-arc slerp), unit
  std::size_t key(std::size_t k) const { return k * static_cast<std::size_t>(per_key); }
};

// Source keys in double, made unit, with evenly spaced points of a source pair's own slerp
// inserted where its |dot| is below min_dot (in any track: the same times in every track).
struct Augmented {
  std::vector<double> times;
  std::vector<std::vector<glm::dquat>> keys;  // per track
  std::vector<std::size_t> source_index;      // per key (ReduceResult::npos: inserted)
  std::size_t inserted = 0;
};

Augmented augment(std::span<const float> times, std::span<const std::span<const glm::quat>> tracks,
                  double min_dot);
Grid make_grid(std::span<const double> times, std::span<const glm::dquat> keys, int subdivisions);

struct SourceCurve {
  double min_dot = 0.0;
  int subdivisions = 0;
  Augmented keys;  // one track
  Grid grid;
  std::size_t bytes() const {
    return keys.times.size() * (sizeof(double) + sizeof(glm::dquat) + sizeof(std::size_t)) +
           grid.t.size() * (sizeof(double) + sizeof(glm::dquat));
  }
};

SourceCurve source_curve(std::span<const float> times, std::span<const glm::quat> values,
                         double min_dot, int subdivisions);

// How many bytes source_curve() of a track with `keys` keys holds (midpoints aside).
std::size_t source_curve_bytes(std::size_t keys, int subdivisions);

// reduce() over a curve built from the same times, values, options.min_dot and
// options.subdivisions.
ReduceResult reduce(const SourceCurve& curve, std::span<const float> times,
                    std::span<const glm::quat> values, const ReduceOptions& options);

// max_angle_error() with the source's subdivisions taken from the curve (built from the same
// source times and values).
double max_angle_error(const SourceCurve& curve, std::span<const float> source_times,
                       std::span<const glm::quat> source_values,
                       std::span<const float> candidate_times,
                       std::span<const glm::quat> candidate_values, Player player);

}  // namespace rotclean::detail
