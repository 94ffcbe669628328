// A test driver plugin: its "robot" is a set of joints that take every position command at
// once (state = last command). Config: {"fail_init": true} makes init fail; {"fail_configure": true}
// makes configure fail. Used by the loader tests (load, life cycle, unload).
#include <nlohmann/json.hpp>

#include "engine/driver/plugin.hpp"

namespace {

using namespace graspd::engine;

class EchoDriver final : public Driver {
 public:
  DriverResult init(const DriverInfo& info, const std::string& config_json) override {
    const auto j = nlohmann::json::parse(config_json, nullptr, false);
    if (j.value("fail_init", false)) return fail("init refused by its configuration (fail_init)");
    fail_configure_ = j.value("fail_configure", false);
    n_ = info.joint_names.size();
    q_.assign(n_, 0.0);
    return DriverResult::Ok;
  }
  DriverResult configure() override { return fail_configure_ ? fail("no robot (fail_configure)") : DriverResult::Ok; }
  DriverResult activate() override { return DriverResult::Ok; }
  DriverResult deactivate() override { return DriverResult::Ok; }
  DriverResult cleanup() override { return DriverResult::Ok; }
  DriverResult on_error() override { return DriverResult::Ok; }
  DriverResult read(double now_s, DriverState& s) override {
    for (std::size_t i = 0; i < n_; ++i) s.joint_position_rad[static_cast<Eigen::Index>(i)] = q_[i];
    s.sequence = ++seq_;
    s.stamp_s = s.received_s = now_s;
    return DriverResult::Ok;
  }
  DriverResult write(double, const DriverCommand& c) override {
    for (std::size_t i = 0; i < n_; ++i) q_[i] = c.position_rad[static_cast<Eigen::Index>(i)];
    return DriverResult::Ok;
  }
  std::string last_error() const override { return error_; }

 private:
  DriverResult fail(const std::string& message) {
    error_ = message;
    return DriverResult::Error;
  }
  std::size_t n_ = 0;
  std::vector<double> q_;
  std::uint64_t seq_ = 0;
  bool fail_configure_ = false;
  std::string error_;
};

}  // namespace

GRASPD_DRIVER_PLUGIN(EchoDriver)
