#include "core/strands/strand_set.h"

#include <gtest/gtest.h>

#include "core/util/error.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

Strand MakeStrand(int id, int n, float x0, bool active) {
  Strand strand;
  strand.id = id;
  strand.active = active;
  for (int k = 0; k < n; ++k) {
    strand.points.emplace_back(x0 + 0.001f * k, 0.002f * k * k, 0.5f);
    strand.confidence.push_back(0.1f * static_cast<float>(k % 10));
    strand.velocity.emplace_back(0.01f * k, -0.02f, 0.0f);
  }
  strand.directions = PolylineTangents(strand.points);
  return strand;
}

StrandSet SampleSet() {
  StrandSet set;
  set.frame = 7;
  set.time_s = 0.07;
  set.next_id = 12;
  set.strands = {MakeStrand(3, 5, 0.0f, true), MakeStrand(11, 2, 0.1f, false),
                 MakeStrand(0, 9, -0.1f, true)};
  set.strands[1].unsupported_frames = 6;
  set.strands[2].unsupported_frames = 2;
  return set;
}

TEST(StrandSet, RoundTripsThroughAVtpFile) {
  testing::TempDir dir;
  const StrandSet set = SampleSet();
  WritePolyData(dir / "strands.vtp", StrandSetToPolyData(set));
  const PolyData data = ReadPolyData(dir / "strands.vtp");
  ASSERT_EQ(data.lines.size(), 3u);
  const StrandSet back = StrandSetFromPolyData(data, "strands.vtp");
  EXPECT_EQ(back.frame, 7);
  EXPECT_DOUBLE_EQ(back.time_s, 0.07);
  EXPECT_EQ(back.next_id, 12);
  ASSERT_EQ(back.strands.size(), set.strands.size());
  for (size_t s = 0; s < set.strands.size(); ++s) {
    const Strand& a = set.strands[s];
    const Strand& b = back.strands[s];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.active, b.active);
    ASSERT_EQ(a.points.size(), b.points.size());
    for (size_t k = 0; k < a.points.size(); ++k) {
      EXPECT_EQ(a.points[k], b.points[k]);  // float32 in memory and in the file
      EXPECT_EQ(a.directions[k], b.directions[k]);
      EXPECT_EQ(a.confidence[k], b.confidence[k]);
      EXPECT_EQ(a.velocity[k], b.velocity[k]);
    }
  }
  EXPECT_EQ(back.NumActive(), 2);
}

TEST(StrandSet, TangentsPointFromFirstToLastPoint) {
  const std::vector<Eigen::Vector3f> points = {{0, 0, 0}, {1, 0, 0}, {2, 1, 0}};
  const auto tangents = PolylineTangents(points);
  EXPECT_TRUE(tangents[0].isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(tangents[1].isApprox(Eigen::Vector3f(2, 1, 0).normalized()));
  EXPECT_TRUE(tangents[2].isApprox(Eigen::Vector3f(1, 1, 0).normalized()));
}

TEST(StrandSet, BadSetsAndFilesGiveMessagesNamingTheSource) {
  StrandSet set = SampleSet();
  set.strands[1].points.pop_back();
  set.strands[1].directions.pop_back();
  set.strands[1].confidence.pop_back();
  set.strands[1].velocity.pop_back();
  EXPECT_EQ(testing::Thrown<FormatError>([&] { ValidateStrandSet(set, "x.vtp"); }),
            "x.vtp: strand 11 has fewer than 2 points");
  set = SampleSet();
  set.strands[2].id = 3;
  EXPECT_EQ(testing::Thrown<FormatError>([&] { ValidateStrandSet(set, "x.vtp"); }),
            "x.vtp: strand 3 appears twice");
  set = SampleSet();
  set.next_id = 11;
  EXPECT_NE(testing::Thrown<FormatError>([&] {
              ValidateStrandSet(set, "x.vtp");
            }).find("next_strand_id 11"),
            std::string::npos);

  PolyData data = StrandSetToPolyData(SampleSet());
  data.cell_arrays.erase(data.cell_arrays.begin() + 1);
  EXPECT_EQ(testing::Thrown<FormatError>([&] { StrandSetFromPolyData(data, "s.vtp"); }),
            "s.vtp: cell array 'active' is missing");
  data = StrandSetToPolyData(SampleSet());
  data.field_values.pop_back();
  EXPECT_EQ(testing::Thrown<FormatError>([&] { StrandSetFromPolyData(data, "s.vtp"); }),
            "s.vtp: field value 'next_strand_id' is missing");
  data = StrandSetToPolyData(SampleSet());
  data.point_arrays[0].values[0] = 5;
  EXPECT_NE(testing::Thrown<FormatError>([&] {
              StrandSetFromPolyData(data, "s.vtp");
            }).find("has strand_id 5"),
            std::string::npos);
}

TEST(StrandSet, EmptySetRoundTrips) {
  testing::TempDir dir;
  StrandSet set;
  set.frame = 3;
  set.time_s = 0.03;
  WritePolyData(dir / "empty.vtp", StrandSetToPolyData(set));
  const StrandSet back = StrandSetFromPolyData(ReadPolyData(dir / "empty.vtp"), "empty.vtp");
  EXPECT_TRUE(back.strands.empty());
  EXPECT_EQ(back.frame, 3);
}

}  // namespace
}  // namespace hair4d
