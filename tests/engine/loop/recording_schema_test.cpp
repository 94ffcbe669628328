// The recording schema: one table gives the header, the units and the row.
#include "engine/loop/recording_schema.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "engine/loop/snapshot.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

TEST(RecordingSchema, NamesAreUniqueEveryColumnHasAUnitAndTheRecordingUsesThem) {
  auto model = load_model(test::default_config());
  const auto schema = recording_schema(*model);
  std::set<std::string> names;
  for (const ColumnSpec& c : schema) {
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate column " << c.name;
    EXPECT_FALSE(std::string(c.unit).empty()) << c.name;
    EXPECT_FALSE(std::string(c.description).empty()) << c.name;
  }
  const int per_pad = 5, per_joint = 1, per_axis = 5 * 3;  // l_, f_, ltrue_, ltarget_, fcmd_; q_; 5 xyz groups
  EXPECT_GE(static_cast<int>(schema.size()),
            per_pad * model->pad_count() + per_joint * model->finger_dof_count() + per_axis + 8);
  auto d = make_session(*model, make_setup(*model, "fig12", model->defaults, 0, 1, 0.01));
  ASSERT_EQ(d->recording.columns(), recording_column_names(*model));
  EXPECT_EQ(d->recording.column(schema[0].name), 0);
}

TEST(RecordingSchema, ARowReadsTheSessionAfterItsTick) {
  auto model = load_model(test::default_config());
  auto d = make_session(*model, make_setup(*model, "fig12", model->defaults, 0, 1, 0.05));
  for (int i = 0; i < 20; ++i) step_session(*model, *d);
  const Recording& rec = d->recording;
  const auto row = rec.row(rec.size() - 1);
  auto col = [&](const char* name) { return row[static_cast<std::size_t>(rec.column(name))]; };
  EXPECT_DOUBLE_EQ(col("t"), d->t_s - d->params.dt_s);
  EXPECT_EQ(col("obj_y"), d->world_T_object_true.translation_m.y());
  EXPECT_EQ(col("eps_grasp"), d->planner.evaluation.grasp);
  EXPECT_EQ(col("approach"), d->virtual_object.active ? 1.0 : 0.0);
  const std::string first_pad = "l_" + model->hand.pads[0].name;
  EXPECT_EQ(col(first_pad.c_str()), d->planner.reported_distance_m[0]);
  const std::string first_joint = "q_" + model->robot.joints[model->robot.dof_joints[model->hand.finger_dofs[0]]].name;
  EXPECT_EQ(col(first_joint.c_str()), d->hand_reported.theta_rad[0]) << "the joint the planner evaluated";
}

// The runner fills the telemetry snapshot from the row the record stage wrote this tick instead of
// writing it a second time: the two are the same numbers, bit for bit.
TEST(RecordingSchema, ASnapshotFilledFromTheTicksRowEqualsOneThatWritesIt) {
  auto model = load_model(test::default_config());
  auto d = make_session(*model, make_setup(*model, "lift", model->defaults, model->object_index("sphere"), 1, 0.3, true));
  Snapshot written = make_snapshot(*model), copied = make_snapshot(*model);
  for (int i = 0; i < 300; ++i) {
    ASSERT_TRUE(step_session(*model, *d)) << "no fault, so the newest row is the state";
    const Recording& rec = d->recording;
    fill_snapshot(*model, *d, written);
    fill_snapshot(*model, *d, copied, rec.row(rec.size() - 1));
    ASSERT_EQ(written.columns.size(), copied.columns.size());
    for (std::size_t c = 0; c < written.columns.size(); ++c) {
      const bool both_nan = std::isnan(written.columns[c]) && std::isnan(copied.columns[c]);
      ASSERT_TRUE(both_nan || written.columns[c] == copied.columns[c]) << rec.columns()[c] << " at tick " << i;
    }
  }
}

}  // namespace
}  // namespace graspd::engine
