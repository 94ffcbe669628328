// A session's MCAP file: every channel, one state message per recorded row with the row's
// values, events, parameters, the URDF attachment, and the CSV export of the state channel.
#include "engine/recording/session_mcap.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/recording/mcap_reader.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(SessionMcap, RecordsEveryRowEventAndParameterOfARun) {
  auto model = load_model(test::default_config());
  const Params params = model->defaults;
  const SessionSetup setup = make_setup(*model, "fig12", params, model->object_index(model->default_object), 1, 0.5);
  auto session = make_session(*model, setup);
  run_to_end(*model, *session);
  ASSERT_GT(session->recording.size(), 400u);
  ASSERT_FALSE(session->events.empty());

  const std::string path = (fs::temp_directory_path() / ("graspd_session_" + std::to_string(::getpid()) + ".mcap")).string();
  {
    SessionMcapInfo info;
    info.scenario = "fig12";
    info.object = model->default_object;
    info.scene_json = "{\"robot\":\"test\"}";
    SessionMcap file(path, *model, session->recording.columns(), info);
    file.write_params(0, params, "initial");
    file.write_safety(0, SafetyRecord{});
    for (std::size_t r = 0; r < session->recording.size(); ++r) file.write_row(session->recording.row(r));
    for (std::size_t i = 0; i < session->events.size(); ++i) file.write_event(session->events[i], i + 1);
    file.close();
  }
  const McapContents c = read_mcap_file(path);
  ASSERT_TRUE(c.complete);
  for (const char* topic : {"/graspd/state", "/graspd/events", "/graspd/params", "/graspd/scene", "/graspd/safety"}) {
    const McapChannel* ch = find_channel(c, topic);
    ASSERT_NE(ch, nullptr) << topic;
    EXPECT_EQ(ch->message_encoding, "json");
    EXPECT_EQ(c.schemas.at(ch->schema_id).encoding, "jsonschema");
  }
  const std::uint16_t state = find_channel(c, "/graspd/state")->id;
  // The state schema carries the recording schema's units and descriptions.
  const json state_schema = json::parse(c.schemas.at(find_channel(c, "/graspd/state")->schema_id).data);
  EXPECT_EQ(state_schema.at("properties").at("t").at("unit"), "s");
  EXPECT_FALSE(state_schema.at("properties").at("eps_contact").at("description").get<std::string>().empty());
  std::vector<json> states;
  for (const McapMessage& m : c.messages)
    if (m.channel_id == state) states.push_back(json::parse(m.data));
  ASSERT_EQ(states.size(), session->recording.size());
  const auto& columns = session->recording.columns();
  for (std::size_t r = 0; r < states.size(); r += 97) {
    const auto row = session->recording.row(r);
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (std::isfinite(row[k])) EXPECT_NEAR(states[r].at(columns[k]).get<double>(), row[k], 1e-8 * (1 + std::abs(row[k])));
  }
  // Log times follow the session time (ns).
  std::size_t seen = 0;
  for (const McapMessage& m : c.messages)
    if (m.channel_id == state && seen++ == 100)
      EXPECT_EQ(m.log_time_ns, static_cast<std::uint64_t>(std::llround(session->recording.row(100)[0] * 1e9)));
  // Events, parameters, metadata and the robot's URDF.
  std::size_t events = 0;
  for (const McapMessage& m : c.messages)
    if (m.channel_id == find_channel(c, "/graspd/events")->id) ++events;
  EXPECT_EQ(events, session->events.size());
  for (const McapMessage& m : c.messages)
    if (m.channel_id == find_channel(c, "/graspd/params")->id)
      EXPECT_DOUBLE_EQ(json::parse(m.data).at("values").at("sim.dt_s").get<double>(), params.dt_s);
  EXPECT_EQ(c.metadata.at("graspd").at("scenario"), "fig12");
  bool urdf = false;
  for (const McapAttachment& a : c.attachments)
    urdf = urdf || (a.media_type == "application/xml" && a.data.find("<robot") != std::string::npos);
  EXPECT_TRUE(urdf);

  // graspd export: the columns in order, one line per row.
  std::ostringstream csv;
  EXPECT_EQ(export_state_csv(path, csv), session->recording.size());
  std::istringstream lines(csv.str());
  std::string header;
  std::getline(lines, header);
  std::string expected;
  for (std::size_t k = 0; k < columns.size(); ++k) expected += (k ? "," : "") + columns[k];
  EXPECT_EQ(header, expected);
  fs::remove(path);
}

TEST(SessionMcap, LogTimesKeepIncreasingAcrossAReset) {
  auto model = load_model(test::default_config());
  const std::string path = (fs::temp_directory_path() / ("graspd_reset_" + std::to_string(::getpid()) + ".mcap")).string();
  {
    SessionMcapInfo info;
    info.time_base_ns = 1000;
    SessionMcap file(path, *model, {"t", "x"}, info);
    for (double t : {0.001, 0.002, 0.003, 0.001, 0.002}) {
      const double row[2] = {t, 1.0};
      file.write_row(row);
    }
    file.close();
  }
  const McapContents c = read_mcap_file(path);
  std::vector<std::uint64_t> times;
  for (const McapMessage& m : c.messages)
    if (m.channel_id == find_channel(c, "/graspd/state")->id) times.push_back(m.log_time_ns);
  ASSERT_EQ(times.size(), 5u);
  EXPECT_EQ(times[0], 1000u + 1000000u);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
  fs::remove(path);
}

TEST(SessionMcap, ExportNamesAFileThatIsNotAGraspdRecording) {
  std::ostringstream out;
  EXPECT_THROW(export_state_csv("/nonexistent.mcap", out), std::runtime_error);
}

}  // namespace
}  // namespace graspd::engine
