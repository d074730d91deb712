// The knob tables: one name per field, the run.json values are the fields' own defaults,
// bad values and out-of-range fields are refused naming the flag.
#include "pipeline/options.h"

#include <gtest/gtest.h>

#include <set>

#include "core/util/error.h"

namespace hair4d {
namespace {

const OptionTable::Entry& Find(const OptionTable& table, const std::string& name) {
  for (const OptionTable::Entry& e : table.entries()) {
    if (e.name == name) return e;
  }
  throw std::runtime_error("no knob " + name);
}

TEST(OptionTable, EveryKnobHasOneNameAndHelp) {
  PipelineOptions options;
  const OptionTable table = MakeOptionTable(&options, PipelineKnobs::kRun);
  std::set<std::string> names, flags;
  for (const OptionTable::Entry& e : table.entries()) {
    EXPECT_TRUE(names.insert(e.name).second) << "twice: " << e.name;
    EXPECT_TRUE(flags.insert(e.FlagName()).second) << "twice: " << e.FlagName();
    EXPECT_FALSE(e.help.empty()) << e.name;
    EXPECT_EQ(e.name.find('-'), std::string::npos) << e.name;
  }
  EXPECT_EQ(Find(table, "ncc_window_radius_px").FlagName(), "--ncc-window-radius-px");
  EXPECT_EQ(Find(table, "refine").FlagName(), "--no-refine");
}

TEST(OptionTable, RunJsonHoldsTheStructDefaults) {
  const PipelineOptions d;
  const nlohmann::json json = OptionsJson(d, PipelineKnobs::kRun);
  EXPECT_EQ(json["ncc_window_radius_px"], d.reconstruct.stereo.ncc_cost.window_radius_px);
  EXPECT_EQ(json["mrf_lambda"], d.reconstruct.stereo.mrf.lambda);
  EXPECT_EQ(json["free_space_min_gap_m"], d.reconstruct.free_space.min_gap_m);
  EXPECT_EQ(json["node_spacing_m"], d.track.tracker.fit.graph.node_spacing_m);
  EXPECT_EQ(json["data_term"], "blend");
  EXPECT_EQ(json["aggregation_method"], "none");
  EXPECT_EQ(json["refine"], true);
  EXPECT_TRUE(json["depth_range_m"].is_null());
  EXPECT_EQ(json["threads"], 2);
  // reconstruct has no tracking knobs, track no stereo knobs.
  EXPECT_FALSE(OptionsJson(d, PipelineKnobs::kReconstruct).contains("node_spacing_m"));
  EXPECT_FALSE(OptionsJson(d, PipelineKnobs::kTrack).contains("mrf_lambda"));
}

TEST(OptionTable, ValuesParseIntoTheFields) {
  PipelineOptions options;
  OptionTable table = MakeOptionTable(&options, PipelineKnobs::kRun);
  Find(table, "ncc_window_radius_px").set("3");
  Find(table, "data_term").set("ncc");
  Find(table, "depth_range_m").set("0.5:1.25");
  Find(table, "orientation_levels").set("2");
  Find(table, "refine").set_flag();
  Find(table, "view_support_mask_only").set_flag();
  EXPECT_EQ(options.reconstruct.stereo.ncc_cost.window_radius_px, 3);
  EXPECT_EQ(options.reconstruct.stereo.data_term, DataTerm::kColorNcc);
  ASSERT_TRUE(options.reconstruct.stereo.depth_range.has_value());
  EXPECT_EQ(options.reconstruct.stereo.depth_range->depth_max_m, 1.25);
  EXPECT_EQ(options.reconstruct.stereo.orientation_cost.level_weights.size(), 2u);
  EXPECT_FALSE(options.reconstruct.stereo.refine);
  EXPECT_FALSE(options.reconstruct.stereo.view_support.max_view_cost.has_value());
  const nlohmann::json json = table.ToJson();
  EXPECT_EQ(json["depth_range_m"], "0.5:1.25");
  EXPECT_TRUE(json["view_support_max_cost"].is_null());
  EXPECT_NO_THROW(ValidateOptions(options, PipelineKnobs::kRun));
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const OptionsError& e) {
    return e.what();
  }
  return "";
}

TEST(OptionTable, BadValuesAreRefusedNamingTheFlag) {
  PipelineOptions options;
  OptionTable table = MakeOptionTable(&options, PipelineKnobs::kRun);
  EXPECT_NE(Message([&] { Find(table, "mrf_lambda").set("abc"); }).find("--mrf-lambda: 'abc'"),
            std::string::npos);
  EXPECT_NE(Message([&] { Find(table, "max_labels").set("12.5"); }).find("--max-labels"),
            std::string::npos);
  EXPECT_NE(
      Message([&] { Find(table, "data_term").set("sad"); }).find("one of orientation|ncc|blend"),
      std::string::npos);
  EXPECT_NE(Message([&] { Find(table, "depth_range_m").set("0.5"); }).find("MIN:MAX"),
            std::string::npos);
}

TEST(OptionTable, OutOfRangeFieldsAreRefusedByValidateNamingTheFlag) {
  struct Case {
    std::string name, value, flag;
  };
  for (const Case& c :
       {Case{"ncc_window_radius_px", "0", "--ncc-window-radius-px"},
        Case{"support_level", "4", "--support-level"},
        Case{"support_interval", "0", "--support-interval"},
        Case{"free_space_min_gap_m", "0", "--free-space-min-gap-m"},
        Case{"surface_occlusion_min_gap_m", "0", "--surface-occlusion-min-gap-m"},
        Case{"surface_occlusion_own_gap_m", "-0.01", "--surface-occlusion-own-gap-m"},
        Case{"surface_occlusion_min_views", "0", "--surface-occlusion-min-views"},
        Case{"node_spacing_m", "-1", "--node-spacing-m"},
        Case{"anchor_refresh", "2", "--anchor-refresh"},
        Case{"tps_regularisation_m", "-1", "--tps-regularisation-m"},
        Case{"tps_radius_m", "0", "--tps-radius-m"},
        Case{"tps_max_control_points", "3", "--tps-max-control-points"},
        Case{"threads", "0", "--threads"},
        Case{"orientation_output_smoothing_sigma_px", "0.2",
             "--orientation-output-smoothing-sigma-px"},
        Case{"depth_range_m", "2:1", "--depth-range-m"}}) {
    PipelineOptions options;
    OptionTable table = MakeOptionTable(&options, PipelineKnobs::kRun);
    Find(table, c.name).set(c.value);
    const std::string message = Message([&] { ValidateOptions(options, PipelineKnobs::kRun); });
    EXPECT_EQ(message.rfind(c.flag + ": ", 0), 0u) << c.name << ": " << message;
  }
}

const OptionTable::Deprecated& FindOld(const OptionTable& table, const std::string& flag) {
  for (const OptionTable::Deprecated& d : table.deprecated()) {
    if (d.old_flag == flag) return d;
  }
  throw std::runtime_error("no deprecated flag " + flag);
}

TEST(OptionTable, FlagsOfTheLastReleaseStillWorkForOneRelease) {
  PipelineOptions options;
  const OptionTable table = MakeOptionTable(&options, PipelineKnobs::kRun);
  FindOld(table, "--lambda").set("0.3");
  FindOld(table, "--node-spacing").set("0.01");
  EXPECT_EQ(options.reconstruct.stereo.mrf.lambda, 0.3);
  EXPECT_EQ(options.track.tracker.fit.graph.node_spacing_m, 0.01);
  EXPECT_EQ(FindOld(table, "--lambda").replacement, "--mrf-lambda");
  // Millimetres, 0 = off.
  FindOld(table, "--free-space-check").set("40");
  EXPECT_TRUE(options.reconstruct.free_space_check);
  EXPECT_DOUBLE_EQ(options.reconstruct.free_space.min_gap_m, 0.04);
  FindOld(table, "--occlusion-research").set("0");
  EXPECT_FALSE(options.reconstruct.occlusion_widening);
  FindOld(table, "--free-space-check").set("0");
  EXPECT_FALSE(options.reconstruct.free_space_check);
  EXPECT_NE(Message([&] { FindOld(table, "--free-space-check").set("-3"); }).find("millimetres"),
            std::string::npos);
  // Not recorded under their old names.
  EXPECT_FALSE(table.ToJson().contains("lambda"));
}

}  // namespace
}  // namespace hair4d
