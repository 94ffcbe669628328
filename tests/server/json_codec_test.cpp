// The telemetry frame's members that mirror recording columns come from the recording schema:
// each column with a telemetry place is in the frame at its JSON pointer with the row's value,
// and the frame's eps object holds nothing the schema does not name.
#include "server/json_codec.hpp"

#include <gtest/gtest.h>

#include <set>

#include "engine/loop/recording_schema.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::server {
namespace {

using nlohmann::json;
using namespace graspd::engine;

struct Lift {
  std::shared_ptr<const Model> model = load_model(test::default_config());
  std::unique_ptr<SessionData> session;
  Snapshot snapshot = make_snapshot(*model);
  Lift() {
    session = make_session(*model, make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 3.0, true));
    for (int i = 0; i < 1800; ++i) step_session(*model, *session);  // closing: pads touch, forces are live
    fill_snapshot(*model, *session, snapshot);
  }
};

TEST(TelemetryFrame, ColumnsWithATelemetryPlaceAreInTheFrameAtTheirPointerWithTheRowsValue) {
  const Lift lift;
  const json frame = json::parse(telemetry_frame(*lift.model, lift.snapshot, 7));
  const std::vector<ColumnSpec> schema = recording_schema(*lift.model);
  ASSERT_EQ(lift.snapshot.columns.size(), schema.size());
  int placed = 0;
  bool some_force = false;
  for (std::size_t c = 0; c < schema.size(); ++c) {
    if (schema[c].telemetry.empty()) continue;
    ++placed;
    const json::json_pointer at(schema[c].telemetry);
    ASSERT_TRUE(frame.contains(at)) << schema[c].name << " at " << schema[c].telemetry;
    const json& v = frame.at(at);
    const double row = lift.snapshot.columns[c];
    if (std::string(schema[c].unit) == "bool") EXPECT_EQ(v.get<bool>(), row != 0.0) << schema[c].name;
    else EXPECT_NEAR(v.get<double>(), row, 1e-8 * std::max(1.0, std::abs(row))) << schema[c].name;  // 9 digits
    if (schema[c].telemetry.rfind("/pads/force_N/", 0) == 0 && row > 0.0) some_force = true;
  }
  const auto pads = static_cast<std::size_t>(lift.model->pad_count());
  EXPECT_GE(placed, 3 + 8 + 6 + 1 + 3 * static_cast<int>(pads)) << "eps terms, distances, approach, pad forces";
  EXPECT_TRUE(some_force) << "the session is closing: a pad presses";
  EXPECT_EQ(frame["contact_distance_m"].size(), pads);

  // Every member of eps is a column's: no second list of names.
  std::set<std::string> pointers;
  for (const ColumnSpec& c : schema) pointers.insert(c.telemetry);
  for (const auto& [key, value] : frame["eps"].items())
    EXPECT_TRUE(pointers.count("/eps/" + key)) << "eps." << key << " is not a recording column's";
}

TEST(TelemetryFrame, TheSceneServesTheSchemaWithTelemetryPointers) {
  const Lift lift;
  const json scene = scene_json(*lift.model, lift.session->setup.object);
  const std::vector<ColumnSpec> schema = recording_schema(*lift.model);
  ASSERT_EQ(scene["recording_columns"].size(), schema.size());
  for (std::size_t c = 0; c < schema.size(); ++c) {
    const json& col = scene["recording_columns"][c];
    EXPECT_EQ(col["name"], schema[c].name);
    EXPECT_EQ(col["unit"], schema[c].unit);
    EXPECT_EQ(col.value("telemetry", std::string()), schema[c].telemetry);
  }
  EXPECT_EQ(scene["recording_columns"][1]["telemetry"], "/eps/grasp");
}

}  // namespace
}  // namespace graspd::server
