// Descriptor matching and geometric verification: Hamming distance, PCG32 reference values,
// ratio / mutual tests, and RANSAC rejecting wrong matches that the descriptors accepted.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <utility>

#include "memory_fixture.hpp"
#include "vmnav/core/memory/matching.hpp"

using namespace vmnav;
using namespace vmnav::memory;
using namespace vmnav::memtest;

namespace {

int wrong_matches(const KeypointList& a, const KeypointList& b, const MatchSet& m) {
  int wrong = 0;
  for (Count i = 0; i < m.count; ++i)
    wrong += a.points[m.matches[i].a].debug_id != b.points[m.matches[i].b].debug_id ? 1 : 0;
  return wrong;
}

int true_pairs(const KeypointList& a, const KeypointList& b) {
  int n = 0;
  for (Count i = 0; i < a.count; ++i)
    for (Count j = 0; j < b.count; ++j) n += a.points[i].debug_id == b.points[j].debug_id ? 1 : 0;
  return n;
}

/// Swaps the descriptors of `pairs` random pairs of keypoints of `list`: each becomes a wrong
/// match with a small Hamming distance (a repetitive-texture confusion).
void swap_descriptors(KeypointList& list, int pairs, std::uint64_t seed) {
  Pcg32 rng(seed);
  for (int k = 0; k < pairs; ++k) {
    const std::uint32_t i = rng.below(static_cast<std::uint32_t>(list.count));
    const std::uint32_t j = rng.below(static_cast<std::uint32_t>(list.count));
    std::swap(list.points[i].descriptor, list.points[j].descriptor);
  }
}

}  // namespace

TEST(MemoryMatching, PopcountAndHamming) {
  EXPECT_EQ(popcount32(0u), 0);
  EXPECT_EQ(popcount32(0xFFFFFFFFu), 32);
  EXPECT_EQ(popcount32(0x80000001u), 2);
  EXPECT_EQ(popcount32(0x12345678u), 13);
  Descriptor a, b;
  EXPECT_EQ(hamming_distance(a, b), 0);
  for (auto& w : b.words) w = 0xFFFFFFFFu;
  EXPECT_EQ(hamming_distance(a, b), 256);
  b = a;
  b.words[3] = 0x00F00000u;
  b.words[7] = 1u;
  EXPECT_EQ(hamming_distance(a, b), 5);
  static_assert(hamming_distance(Descriptor{}, Descriptor{}) == 0, "constexpr");
}

TEST(MemoryMatching, Pcg32MatchesTheReferenceStream) {
  // pcg32-demo (O'Neill's reference C code) with initstate 42, initseq 54.
  Pcg32 rng(42, 54);
  const std::uint32_t expected[6] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u, 0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
  for (std::uint32_t e : expected) EXPECT_EQ(rng.next(), e);
  Pcg32 r2(7);
  for (int i = 0; i < 1000; ++i) EXPECT_LT(r2.below(13), 13u);
}

TEST(MemoryMatching, CleanDescriptorsMatchTheRightKeypoints) {
  const World w = make_world(1);
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  render_view(w, camera_at(0), 1, ViewOptions{}, *a);
  render_view(w, camera_at(0.4), 2, ViewOptions{}, *b);
  ASSERT_GE(a->count, 40);
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  ASSERT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::Ok);
  EXPECT_EQ(wrong_matches(*a, *b, m), 0);
  EXPECT_EQ(m.count, true_pairs(*a, *b));  // 8 flips per view: every shared point found
  for (Count i = 1; i < m.count; ++i) EXPECT_LT(m.matches[i - 1].a, m.matches[i].a);
}

TEST(MemoryMatching, RatioTestRejectsAmbiguousAndMaxDistanceRejectsFar) {
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  a->count = 1;
  b->count = 2;
  a->points[0].descriptor.words[0] = 0xFF;
  b->points[0].descriptor.words[0] = 0xFE;  // distance 1
  b->points[1].descriptor.words[0] = 0x7F;  // distance 1: ambiguous
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  ASSERT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::Ok);
  EXPECT_EQ(m.count, 0);
  b->points[1].descriptor.words[1] = 0xFFFF;  // now 17 away: 1 < 0.8 x 17
  ASSERT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::Ok);
  ASSERT_EQ(m.count, 1);
  EXPECT_EQ(m.matches[0].b, 0);
  EXPECT_EQ(m.matches[0].distance, 1);
  MatchParams strict;
  strict.max_distance = 0;
  ASSERT_EQ(match_descriptors(*a, *b, strict, *ws, m), MemoryStatus::Ok);
  EXPECT_EQ(m.count, 0);
}

TEST(MemoryMatching, MutualCheckAndOneToOne) {
  // Two a close to one b: mutual keeps the nearest only; without it the nearest still wins.
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  a->count = 2;
  b->count = 2;
  a->points[0].descriptor.words[0] = 0x1;     // b0 at distance 1
  a->points[1].descriptor.words[0] = 0x3;     // b0 at distance 2
  b->points[0].descriptor.words[0] = 0x0;
  for (auto& w : b->points[1].descriptor.words) w = 0xFFFFFFFFu;  // far from everything
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  for (bool mutual : {true, false}) {
    MatchParams p;
    p.mutual = mutual;
    ASSERT_EQ(match_descriptors(*a, *b, p, *ws, m), MemoryStatus::Ok);
    ASSERT_EQ(m.count, 1) << mutual;
    EXPECT_EQ(m.matches[0].a, 0);
    EXPECT_EQ(m.matches[0].b, 0);
  }
}

TEST(MemoryMatching, ParameterAndCountErrors) {
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  m.count = 5;
  MatchParams p;
  p.ratio = 0;
  EXPECT_EQ(match_descriptors(*a, *b, p, *ws, m), MemoryStatus::InvalidArgument);
  EXPECT_EQ(m.count, 0);
  p = MatchParams{};
  p.max_distance = 257;
  EXPECT_EQ(match_descriptors(*a, *b, p, *ws, m), MemoryStatus::InvalidArgument);
  a->count = kMaxKeypointsPerImage + 1;
  EXPECT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::BadKeypoints);
  VerifyParams v;
  v.max_iterations = 0;
  EXPECT_EQ(check_params(v), MemoryStatus::InvalidArgument);
  v = VerifyParams{};
  v.model = GeometryModel::Fundamental;
  v.min_inliers = 7;
  EXPECT_EQ(check_params(v), MemoryStatus::InvalidArgument);
  v = VerifyParams{};
  v.confidence = 1;
  EXPECT_EQ(check_params(v), MemoryStatus::InvalidArgument);
}

TEST(MemoryMatching, VerificationRejectsWrongMatchesTheDescriptorsAccepted) {
  // Descriptors swapped between keypoints of b: plausible wrong matches.
  const World w = make_world(2);
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  render_view(w, camera_at(0), 11, ViewOptions{}, *a);
  render_view(w, camera_at(0.5, 0.05), 12, ViewOptions{}, *b);
  swap_descriptors(*b, 6, 99);
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  ASSERT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::Ok);
  const int wrong_before = wrong_matches(*a, *b, m);
  const int right_before = m.count - wrong_before;
  ASSERT_GE(wrong_before, 3) << "the test needs wrong matches to reject";
  for (GeometryModel model : {GeometryModel::Fundamental, GeometryModel::Best}) {
    SCOPED_TRACE(static_cast<int>(model));
    MatchSet v = m;
    VerifyParams vp;
    vp.model = model;
    VerifyResult r;
    ASSERT_EQ(verify_matches(*a, *b, 1, vp, *ws, v, r), MemoryStatus::Ok);
    EXPECT_EQ(r.input_matches, m.count);
    EXPECT_EQ(r.inliers, v.count);
    const int wrong_after = wrong_matches(*a, *b, v);
    std::printf("model %d: %d matches (%d wrong) -> %d verified (%d wrong)\n", static_cast<int>(r.model),
                m.count, wrong_before, v.count, wrong_after);
    // >= 80% of the wrong matches rejected; a wrong match lying on its epipolar line (here the
    // motion is sideways: lines are image rows) satisfies F and survives.
    EXPECT_LE(5 * wrong_after, wrong_before);
    EXPECT_GE(v.count - wrong_matches(*a, *b, v), right_before * 9 / 10);
    EXPECT_LE(r.iterations, 2 * vp.max_iterations);
  }
}

TEST(MemoryMatching, HomographyVerificationOnAPlane) {
  // Only the back wall: a homography explains every right match exactly.
  World w = make_world(3);
  w.X.resize(120);
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  render_view(w, camera_at(0), 21, ViewOptions{}, *a);
  render_view(w, camera_at(0.6, -0.1), 22, ViewOptions{}, *b);
  swap_descriptors(*b, 5, 98);
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  ASSERT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::Ok);
  ASSERT_GE(wrong_matches(*a, *b, m), 2);
  VerifyParams vp;
  vp.model = GeometryModel::Homography;
  VerifyResult r;
  const int right = m.count - wrong_matches(*a, *b, m);
  ASSERT_EQ(verify_matches(*a, *b, 2, vp, *ws, m, r), MemoryStatus::Ok);
  EXPECT_EQ(r.model, GeometryModel::Homography);
  EXPECT_EQ(wrong_matches(*a, *b, m), 0);
  EXPECT_EQ(m.count, right);
}

TEST(MemoryMatching, BestStopsAtAHomographyThatTakesEveryMatch) {
  // A plane and right matches only: the first homography sample explains every match, RANSAC
  // stops there (below min_iterations), and F is not run (it would need more inliers to win).
  World w = make_world(3);
  w.X.resize(120);
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  render_view(w, camera_at(0), 21, ViewOptions{}, *a);
  render_view(w, camera_at(0.6, -0.1), 22, ViewOptions{}, *b);
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m;
  ASSERT_EQ(match_descriptors(*a, *b, MatchParams{}, *ws, m), MemoryStatus::Ok);
  ASSERT_EQ(wrong_matches(*a, *b, m), 0);
  const Count matched = m.count;
  VerifyParams vp;  // model Best
  ASSERT_EQ(vp.model, GeometryModel::Best);
  VerifyResult r;
  ASSERT_EQ(verify_matches(*a, *b, 2, vp, *ws, m, r), MemoryStatus::Ok);
  EXPECT_EQ(r.model, GeometryModel::Homography);
  EXPECT_EQ(m.count, matched);
  EXPECT_LT(r.iterations, vp.min_iterations);
}

TEST(MemoryMatching, VerificationIsDeterministicAndFailsOnRandomMatches) {
  const World w = make_world(4);
  auto a = std::make_unique<KeypointList>(), b = std::make_unique<KeypointList>();
  render_view(w, camera_at(0), 31, ViewOptions{}, *a);
  render_view(w, camera_at(0.3), 32, ViewOptions{}, *b);
  auto ws = std::make_unique<MatchWorkspace>();
  MatchSet m1, m2;
  VerifyResult r1, r2;
  ASSERT_EQ(match_and_verify(*a, *b, 9, MatchParams{}, VerifyParams{}, *ws, m1, r1), MemoryStatus::Ok);
  ASSERT_EQ(match_and_verify(*a, *b, 9, MatchParams{}, VerifyParams{}, *ws, m2, r2), MemoryStatus::Ok);
  ASSERT_EQ(m1.count, m2.count);
  for (Count i = 0; i < m1.count; ++i) EXPECT_EQ(m1.matches[i].b, m2.matches[i].b);
  EXPECT_EQ(r1.bXa, r2.bXa);
  EXPECT_EQ(r1.iterations, r2.iterations);

  // Matches pairing random keypoints: no geometry explains 12 of them.
  MatchSet junk;
  junk.count = 40;
  Pcg32 rng(5);
  for (Count i = 0; i < junk.count; ++i) {
    junk.matches[i].a = static_cast<std::uint16_t>(i % a->count);
    junk.matches[i].b = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(b->count)));
  }
  VerifyResult r;
  EXPECT_EQ(verify_matches(*a, *b, 1, VerifyParams{}, *ws, junk, r), MemoryStatus::VerificationFailed);
  EXPECT_EQ(junk.count, 0);
  EXPECT_EQ(r.bXa, Mat3::Zero());
  EXPECT_EQ(r.iterations, 2 * VerifyParams{}.max_iterations);  // the whole budget, no more

  MatchSet few = m1;
  few.count = 11;
  EXPECT_EQ(verify_matches(*a, *b, 1, VerifyParams{}, *ws, few, r), MemoryStatus::TooFewMatches);
  MatchSet bad_index = m1;
  bad_index.matches[0].a = static_cast<std::uint16_t>(a->count);
  EXPECT_EQ(verify_matches(*a, *b, 1, VerifyParams{}, *ws, bad_index, r), MemoryStatus::BadKeypoints);
}
