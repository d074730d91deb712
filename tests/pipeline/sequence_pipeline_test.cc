// SequencePipeline on a small synthetic capture: a run resumed from its saved state
// releases the same frames as one that never stopped; states of older versions are
// refused by name; the template keeps its topology and ids through the sequence.
#include "pipeline/sequence_pipeline.h"

#include <gtest/gtest.h>

#include <cstring>

#include "core/util/error.h"
#include "pipeline/frame_pipeline.h"
#include "tests/pipeline/small_capture.h"

namespace hair4d {
namespace {

struct Reconstructed {
  std::vector<FrameResult> frames;
};

// Every frame of the small capture through the default frame pipeline.
const Reconstructed& Frames() {
  static const Reconstructed r = [] {
    CaptureReader capture = CaptureReader::Open(testing::SmallCapture());
    FramePipeline pipeline(capture.rig(), PipelineOptions().ReconstructWithThreads());
    Reconstructed out;
    FrameState state;
    for (int f = 0; f < capture.frame_count(); ++f) {
      out.frames.push_back(pipeline.Process(capture.Read(f), state));
      state = pipeline.NextState(out.frames.back());
    }
    return out;
  }();
  return r;
}

struct Fixture {
  CaptureReader capture = CaptureReader::Open(testing::SmallCapture());
  SequencePipeline Make() {
    return SequencePipeline(PipelineOptions().TrackWithThreads(), capture.rig(),
                            [this](int f) { return capture.Read(f); });
  }
};

std::vector<SequenceFrame> Track(SequencePipeline* sequence, int first, int last) {
  std::vector<SequenceFrame> released;
  for (int f = first; f < last; ++f) {
    const FrameResult& r = Frames().frames[f];
    SequencePipeline::Step step = sequence->Process(f, r.depth, r.mesh);
    released.insert(released.end(), step.released.begin(), step.released.end());
  }
  return released;
}

TEST(SequencePipeline, ResumedFromItsStateReleasesTheSameFrames) {
  Fixture fixture;
  SequencePipeline straight = fixture.Make();
  std::vector<SequenceFrame> expected = Track(&straight, 0, testing::kSmallCaptureFrames);
  for (SequenceFrame& f : straight.Finish()) expected.push_back(std::move(f));
  ASSERT_EQ(expected.size(), static_cast<size_t>(testing::kSmallCaptureFrames));

  SequencePipeline first = fixture.Make();
  std::vector<SequenceFrame> got = Track(&first, 0, 2);
  const std::string state = first.SaveState();
  // The state holds no timings or padding: the same frames give the same bytes.
  SequencePipeline again = fixture.Make();
  Track(&again, 0, 2);
  EXPECT_EQ(again.SaveState(), state);
  SequencePipeline resumed = fixture.Make();
  resumed.LoadState(state, "state.bin");
  EXPECT_EQ(resumed.last_frame(), std::optional<int>(1));
  for (SequenceFrame& f : Track(&resumed, 2, testing::kSmallCaptureFrames))
    got.push_back(std::move(f));
  for (SequenceFrame& f : resumed.Finish()) got.push_back(std::move(f));
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].frame, expected[i].frame);
    EXPECT_EQ(got[i].mesh.points, expected[i].mesh.points) << "frame " << got[i].frame;
    EXPECT_EQ(got[i].mesh.triangles, expected[i].mesh.triangles);
    ASSERT_EQ(got[i].mesh.point_arrays.size(), expected[i].mesh.point_arrays.size());
    for (size_t a = 0; a < got[i].mesh.point_arrays.size(); ++a) {
      EXPECT_EQ(got[i].mesh.point_arrays[a].values, expected[i].mesh.point_arrays[a].values)
          << got[i].mesh.point_arrays[a].name;
    }
  }
  EXPECT_EQ(resumed.released_frames(), straight.released_frames());
  // Constant topology and ids: the template is the same in every frame.
  for (const SequenceFrame& f : expected) {
    EXPECT_EQ(f.mesh.triangles, expected[0].mesh.triangles);
    EXPECT_EQ(f.mesh.FindArray("vertex_id")->values,
              expected[0].mesh.FindArray("vertex_id")->values);
  }
}

std::string LoadError(const std::string& bytes) {
  Fixture fixture;
  SequencePipeline sequence = fixture.Make();
  try {
    sequence.LoadState(bytes, "tracker_state.bin");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

TEST(SequencePipeline, StatesOfOtherVersionsAndCorruptStatesAreRefusedByName) {
  Fixture fixture;
  SequencePipeline sequence = fixture.Make();
  Track(&sequence, 0, 2);
  const std::string state = sequence.SaveState();
  for (const uint32_t older : {0x48345357u, 0x49345357u}) {  // "WS4H", "WS4I"
    std::string bytes = state;
    std::memcpy(bytes.data(), &older, sizeof(older));
    const std::string message = LoadError(bytes);
    EXPECT_NE(message.find("tracker_state.bin"), std::string::npos) << message;
    EXPECT_NE(message.find("older hair4d"), std::string::npos) << message;
  }
  std::string newer = state;
  newer[4] = static_cast<char>(newer[4] + 1);  // the version word follows the magic
  EXPECT_NE(LoadError(newer).find("format 4"), std::string::npos) << LoadError(newer);
  const std::string cut = LoadError(state.substr(0, state.size() / 2));
  EXPECT_EQ(cut.rfind("tracker_state.bin: tracking state is", 0), 0u) << cut;  // truncated, corrupt
  EXPECT_NE(LoadError("not a state at all").find("not a hair4d tracking state"), std::string::npos);
}

TEST(SequencePipeline, WithoutImagesTheFitUsesTheDepthOnly) {
  Fixture fixture;
  SequencePipeline sequence(PipelineOptions().TrackWithThreads(), fixture.capture.rig(), nullptr);
  const FrameResult& r0 = Frames().frames[0];
  const FrameResult& r1 = Frames().frames[1];
  sequence.Process(0, r0.depth, r0.mesh);
  const SequencePipeline::Step step = sequence.Process(1, r1.depth, r1.mesh);
  EXPECT_TRUE(step.figures["tracked"].get<bool>());
  EXPECT_FALSE(step.figures.contains("image_tracks"));
}

}  // namespace
}  // namespace hair4d
