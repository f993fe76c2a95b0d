// Round trips of the fusion value types through the cache serialiser, and their bounds checks.
#include <gtest/gtest.h>

#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/segments.h"

namespace iif {
namespace {

template <class T>
std::shared_ptr<const T> round_trip(const T& v) {
  Writer w;
  v.serialize(w);
  Reader r(w.buffer());
  auto out = T::deserialize(r);
  EXPECT_TRUE(r.at_end());
  return out;
}

TEST(FusionValues, AlignmentIdentity) {
  auto a = Alignment::identity(2, 3);
  ASSERT_EQ(a.albedo.size(), 2u * 3 * 12);
  const float* A = a.albedo_at(1, 2);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(A[r * 4 + c], (r == c) ? 1.0f : 0.0f);
  EXPECT_EQ(a.roughness_at(1, 1)[0], 1.0f);
  EXPECT_EQ(a.roughness_at(1, 1)[1], 0.0f);
  EXPECT_EQ(a.metallic_at(0, 2)[0], 1.0f);
  for (float z : a.logits) EXPECT_EQ(z, 0.0f);
}

TEST(FusionValues, AlignmentMeanAlbedoGainIsTheMeanDiagonal) {
  auto a = Alignment::identity(2, 3);
  EXPECT_DOUBLE_EQ(a.mean_albedo_gain(), 1.0);
  // Segment 1, candidate 2: A = diag(0.4, 0.7, 1.0) plus off-diagonal and offset terms that do not count.
  float* A = &a.albedo[(1 * 3 + 2) * 12];
  A[0] = 0.4f, A[5] = 0.7f, A[1] = 0.3f, A[3] = 0.2f;
  EXPECT_NEAR(a.mean_albedo_gain(), (5.0 + (0.4 + 0.7 + 1.0) / 3.0) / 6.0, 1e-7);
}

TEST(FusionValues, AlignmentRoundTrip) {
  auto a = Alignment::identity(3, 2);
  a.albedo_at(2, 1)[3] = 0.25f;
  a.logits_at(1, 0)[2] = -1.5f;
  auto b = round_trip(a);
  EXPECT_EQ(b->S, 3);
  EXPECT_EQ(b->K, 2);
  EXPECT_EQ(b->albedo, a.albedo);
  EXPECT_EQ(b->logits, a.logits);
  EXPECT_EQ(b->content_hash(), Alignment(a).content_hash());
}

TEST(FusionValues, AlignmentRejectsWrongSizes) {
  auto a = Alignment::identity(2, 2);
  a.logits.pop_back();
  Writer w;
  a.serialize(w);
  Reader r(w.buffer());
  EXPECT_THROW(Alignment::deserialize(r), FormatError);
}

TEST(FusionValues, CandidatesRoundTrip) {
  Candidates c;
  c.K = 2;
  c.views.resize(1);
  c.views[0].width = 3;
  c.views[0].height = 2;
  c.views[0].data.resize(2 * 3 * 2 * 5);
  for (size_t i = 0; i < c.views[0].data.size(); ++i) c.views[0].data[i] = uint8_t(i * 7);
  auto d = round_trip(c);
  EXPECT_EQ(d->K, 2);
  EXPECT_EQ(d->views[0].data, c.views[0].data);
  EXPECT_EQ(d->pixel(0, 1, 2, 1)[4], c.views[0].data[((1 * 2 + 1) * 3 + 2) * 5 + 4]);
}

TEST(FusionValues, CandidatesTruncatedThrows) {
  Candidates c;
  c.K = 1;
  c.views.resize(1);
  c.views[0].width = 2;
  c.views[0].height = 2;
  c.views[0].data.resize(20);
  Writer w;
  c.serialize(w);
  auto bytes = w.take();
  bytes.resize(bytes.size() - 3);
  Reader r(bytes);
  EXPECT_THROW(Candidates::deserialize(r), FormatError);
}

TEST(FusionValues, SegmentsRoundTripAndRange) {
  Segments s;
  s.segments = {{0, 4, 2}, {1, 4, 1}};
  s.pixel_segment = {{-1, 0, 0}, {1, -1, -1}};
  auto t = round_trip(s);
  ASSERT_EQ(t->size(), 2u);
  EXPECT_EQ(t->segments[1].object, 4);
  EXPECT_EQ(t->pixel_segment, s.pixel_segment);
  s.pixel_segment[0][0] = 5;  // out of range
  Writer w;
  s.serialize(w);
  Reader r(w.buffer());
  EXPECT_THROW(Segments::deserialize(r), FormatError);
}

}  // namespace
}  // namespace iif
