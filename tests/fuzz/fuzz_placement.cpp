// libFuzzer target: the placement model reader, parse_placement_model()
// (src/live/placement.cpp).
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..." or an unsupported (newer version) error; an
// accepted model passes PlacementModel::validate(), has at least one sensor,
// unit "up" directions, tolerances and inclinations in [0, pi], unique names
// and joints between two distinct known sensors.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "imucal/placement.hpp"

using namespace imucal;
using imucal_fuzz::fail;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz_model.json";
  auto model = parse_placement_model(text, source);
  if (!model) {
    const Error& e = model.error();
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse || e.code == ErrorCode::unsupported,
                      std::string("unexpected error code ") + to_string(e.code) + ": " + e.message);
    IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                      "error without file:line:column: " + e.message);
    return 0;
  }
  const PlacementModel& m = *model;
  if (Status st = m.validate(); !st) fail("accepted model fails validate(): " + st.error().message);
  IMUCAL_FUZZ_CHECK(!m.sensors.empty(), "accepted a model without sensors");
  constexpr double kPi = 3.14159265358979323846;
  std::set<std::string> names;
  for (const PlacementSensor& s : m.sensors) {
    IMUCAL_FUZZ_CHECK(!s.name.empty() && names.insert(s.name).second, "sensor name " + s.name);
    IMUCAL_FUZZ_CHECK(
        std::isfinite(s.required_up.norm()) && std::abs(s.required_up.norm() - 1.0) < 1e-12,
        "sensor " + s.name + ": up is not a unit vector");
    IMUCAL_FUZZ_CHECK(s.tolerance_rad >= 0 && s.tolerance_rad <= kPi + 1e-12,
                      "sensor " + s.name + ": tolerance out of [0, pi]");
    IMUCAL_FUZZ_CHECK(m.find_sensor(s.name) == &s, "find_sensor(" + s.name + ")");
  }
  std::set<std::string> joints;
  for (const PlacementJoint& j : m.joints) {
    IMUCAL_FUZZ_CHECK(!j.name.empty() && joints.insert(j.name).second, "joint name " + j.name);
    IMUCAL_FUZZ_CHECK(
        m.find_sensor(j.sensor_a) && m.find_sensor(j.sensor_b) && j.sensor_a != j.sensor_b,
        "joint " + j.name + ": sensors");
    IMUCAL_FUZZ_CHECK(j.inclination_rad >= 0 && j.inclination_rad <= kPi + 1e-12,
                      "joint " + j.name + ": inclination out of [0, pi]");
    IMUCAL_FUZZ_CHECK(j.tolerance_rad >= 0 && j.tolerance_rad <= kPi + 1e-12,
                      "joint " + j.name + ": tolerance out of [0, pi]");
    IMUCAL_FUZZ_CHECK(m.find_joint(j.name) == &j, "find_joint(" + j.name + ")");
  }
  return 0;
}
