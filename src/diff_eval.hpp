// What both modes of `rotclean diff` share (private to diff.cpp and diff_files.cpp): a candidate
// rotation per channel, a comparison of references and candidates, its evaluation on the dense
// grid (diff.cpp), and the labels, totals and vertex path the result carries.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "rotclean/diff.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/sample.hpp"
#include "rotclean/skeleton.hpp"
#include "rotclean/squad.hpp"

namespace rotclean::detail::diff_eval {

// A candidate rotation: a track (its keys join the grid) played with `blend` when LINEAR, or a
// squad curve through the same keys. as_decoded: the keys are a file's as decoded, played as
// three.js plays them (never renormalized, see playback.hpp).
struct Candidate {
  RotationTrack track;
  Blend blend = Blend::Slerp;
  std::optional<SquadCurve> squad;
  bool as_decoded = false;
  glm::quat at(float t) const {
    if (squad) return sample(*squad, t);
    return as_decoded ? glm::quat(sample_as_decoded(track, t, blend)) : sample(track, t, blend);
  }
};

struct Comparison {
  const Animation* anim = nullptr;  // hierarchy motion (translations, scales) and time range
  std::vector<const RotationTrack*> ref;
  std::vector<const Candidate*> cand;
  bool as_decoded = false;  // candidates are a file's decoded keys, applied as they are
};

// A constant track (a channel missing in B: its node stays at rest).
Candidate constant_candidate(const glm::quat& q, float time);

std::string node_label(const Document& doc, int node);
std::string animation_label(const Animation& anim, int index);

// Evaluates one comparison on the dense grid. `channels` arrives with its identity fields set.
ModeDiff evaluate(const Document& doc, const Skeleton& skeleton, const Comparison& cmp,
                  std::string mode, std::vector<ChannelDiff> channels, const DiffOptions& options);

// The path is drawn, not measured: a finer grid than the metric's makes smooth curves.
inline constexpr int kPathSubdivisions = 16;

// A long animation's path would be a scribble of loops: keep the 4 seconds around the worst
// error (the picture says which).
std::vector<float> path_window(std::vector<float> times, float worst);

VertexPath vertex_path(const Skeleton& skeleton, const Animation& anim,
                       const std::vector<const RotationTrack*>& ref,
                       const std::vector<std::vector<const Candidate*>>& cands, int node,
                       const std::vector<float>& times, double shell_mm);

void fill_totals(DiffResult& r);
ChannelDiff channel_identity(const Document& doc, const Animation& anim, std::size_t i);
void validate(const DiffOptions& options);

}  // namespace rotclean::detail::diff_eval
