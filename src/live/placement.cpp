// Placement model (JSON) and the placement check of a set of still readings.
#include "imucal/placement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <utility>

#include "core/numeric.hpp"
#include "imucal/pose.hpp"
#include "imucal/tilt.hpp"
#include "io/file_util.hpp"
#include "io/json_util.hpp"

namespace imucal {
namespace {

using json = nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt2(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}
std::string deg(double rad) { return fmt2(rad * kDegPerRad) + " deg"; }

bool nonzero_finite(const Vec3& v) { return v.allFinite() && v.cwiseAbs().maxCoeff() > 0.0; }

Vec3 unit(const Vec3& v) {
  const Vec3 w = v / v.cwiseAbs().maxCoeff();
  return w / w.norm();
}

// ------------------------------------------------------------------ shared rules

// Why a name is not acceptable, or nothing.
std::optional<std::string> bad_name(const std::string& name) {
  if (name.empty()) return std::string("name is empty");
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return "name \"" + name + "\" may contain only letters, digits, '_' and '-'";
  }
  return std::nullopt;
}

bool angle_in_range(double rad) { return std::isfinite(rad) && rad >= 0.0 && rad <= kPi; }

// Why a joint's expected inclination cannot be met by sensors within their
// tolerances, or nothing. The sensors' required_up must be unit.
std::optional<std::string> unsatisfiable(const PlacementJoint& j, const PlacementSensor& a,
                                         const PlacementSensor& b) {
  const double nominal = detail::angle_between(a.required_up, b.required_up);
  const double slack = a.tolerance_rad + b.tolerance_rad + j.tolerance_rad;
  if (std::abs(j.inclination_rad - nominal) <= slack + 1e-12) return std::nullopt;
  return "expected inclination " + deg(j.inclination_rad) +
         " cannot be met: the required up "
         "directions of " +
         a.name + " and " + b.name + " are " + deg(nominal) + " apart, and the tolerances (" +
         deg(a.tolerance_rad) + " + " + deg(b.tolerance_rad) + " + " + deg(j.tolerance_rad) +
         ") allow only " + deg(slack) + " of difference";
}

// ------------------------------------------------------------------ JSON paths

using detail::JsonPath;

JsonPath join_key(const JsonPath& parent, const std::string& key) {
  return detail::json_path_key(parent, key);
}
JsonPath join_key(const char* top, const std::string& key) {
  return detail::json_path_key(JsonPath{{top}}, key);
}
JsonPath join_index(const JsonPath& parent, std::size_t i) {
  return detail::json_path_index(parent, i);
}

// What a key given twice is called in the error message.
std::string name_duplicate(const JsonPath& object, const std::string& key) {
  if (object.size() == 1 && object[0].index < 0) {
    if (object[0].key == "sensors") return "duplicate sensor name \"" + key + "\"";
    if (object[0].key == "joints") return "duplicate joint name \"" + key + "\"";
  }
  return "duplicate key \"" + key + "\"";
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// ------------------------------------------------------------------ model reader

class ModelReader {
 public:
  ModelReader(std::string_view text, const std::string& source)
      : text_(text), source_(source), locator_(text) {}

  Result<PlacementModel> read(const json& root) {
    if (!root.is_object())
      return fail("", "expected a JSON object at the top level, found " + type(root));
    const auto fmt = root.find("format");
    if (fmt == root.end())
      return fail("", "missing key \"format\" (expected \"" + std::string(kPlacementFormatName) +
                          "\"): not an imucal placement model");
    if (!fmt->is_string() || fmt->get_ref<const std::string&>() != kPlacementFormatName)
      return fail("format", "is " + dump(*fmt) + ", expected \"" + kPlacementFormatName +
                                "\": not an imucal placement model");
    const auto ver = root.find("version");
    if (ver == root.end()) return fail("", "missing key \"version\"");
    if (!ver->is_number_integer())
      return fail("version", "must be an integer, found " + dump(*ver));
    if (ver->is_number_unsigned() &&
        ver->get<std::uint64_t>() > static_cast<std::uint64_t>(kPlacementFormatVersion))
      return fail("version",
                  dump(*ver) + " is newer than this library supports (it reads versions up to " +
                      std::to_string(kPlacementFormatVersion) + ")",
                  ErrorCode::unsupported);
    if (ver->get<std::int64_t>() < 1)
      return fail("version", dump(*ver) + " is not a valid version (must be >= 1)");

    PlacementModel m;
    if (auto e = opt_string(root, JsonPath{}, "name", m.name)) return *e;
    if (auto e = opt_string(root, JsonPath{}, "posture", m.posture)) return *e;
    std::optional<double> default_tol;
    if (const auto d = root.find("default_tolerance_deg"); d != root.end()) {
      double v = 0.0;
      if (auto e = angle_deg(*d, JsonPath{{"default_tolerance_deg"}}, v)) return *e;
      default_tol = v;
    }

    const auto sensors = root.find("sensors");
    if (sensors == root.end())
      return fail("", "missing key \"sensors\" (an object of sensors by name)");
    if (!sensors->is_object())
      return fail("sensors", "expected an object of sensors by name, found " + type(*sensors));
    if (sensors->empty()) return fail("sensors", "no sensor: the model needs at least one");
    for (const auto& [name, js] : sensors->items()) {
      const JsonPath path = join_key("sensors", name);
      if (auto why = bad_name(name)) return fail(path, "sensor " + *why);
      if (!js.is_object()) return fail(path, "expected an object, found " + type(js));
      PlacementSensor s;
      s.name = name;
      const auto up = js.find("up");
      if (up == js.end())
        return fail(path,
                    "missing key \"up\" (the gravity-up direction in the sensor frame, "
                    "3 numbers)");
      if (up->is_string()) {
        // A canonical pose as written in text ("+x", "-Y", "z up"): pose.hpp's parser.
        auto pose = parse_pose(up->get<std::string>());
        if (!pose) return fail(join_key(path, "up"), pose.error().message);
        s.required_up = canonical_up(*pose);
      } else {
        double v[3];
        if (auto e = numbers3(*up, join_key(path, "up"), v)) return *e;
        s.required_up = Vec3(v[0], v[1], v[2]);
      }
      if (!nonzero_finite(s.required_up))
        return fail(join_key(path, "up"),
                    "direction " + dump(*up) + " is zero: it must be a non-zero vector");
      s.required_up = unit(s.required_up);
      if (auto e = tolerance(js, path, default_tol, s.tolerance_rad)) return *e;
      if (auto e = opt_string(js, path, "description", s.description)) return *e;
      m.sensors.push_back(std::move(s));
    }

    if (const auto joints = root.find("joints"); joints != root.end()) {
      if (!joints->is_object())
        return fail("joints", "expected an object of joints by name, found " + type(*joints));
      for (const auto& [name, jj] : joints->items()) {
        const JsonPath path = join_key("joints", name);
        if (auto why = bad_name(name)) return fail(path, "joint " + *why);
        if (!jj.is_object()) return fail(path, "expected an object, found " + type(jj));
        PlacementJoint j;
        j.name = name;
        const auto ss = jj.find("sensors");
        const JsonPath spath = join_key(path, "sensors");
        if (ss == jj.end())
          return fail(path, "missing key \"sensors\" (the names of its two sensors)");
        if (!ss->is_array() || ss->size() != 2)
          return fail(spath,
                      "expected an array of 2 sensor names, found " +
                          (ss->is_array() ? std::to_string(ss->size()) + " elements" : type(*ss)));
        std::string* ends[2] = {&j.sensor_a, &j.sensor_b};
        for (std::size_t k = 0; k < 2; ++k) {
          const json& e = (*ss)[k];
          const JsonPath epath = join_index(spath, k);
          if (!e.is_string()) return fail(epath, "expected a sensor name, found " + type(e));
          *ends[k] = e.get<std::string>();
          if (!m.find_sensor(*ends[k]))
            return fail(epath, "unknown sensor \"" + *ends[k] +
                                   "\" (the model's sensors: " + sensor_list(m) + ")");
        }
        if (j.sensor_a == j.sensor_b)
          return fail(join_index(spath, 1),
                      "a joint needs two different sensors, found \"" + j.sensor_a + "\" twice");
        if (auto e = tolerance(jj, path, default_tol, j.tolerance_rad)) return *e;
        const PlacementSensor& a = *m.find_sensor(j.sensor_a);
        const PlacementSensor& b = *m.find_sensor(j.sensor_b);
        const auto inc = jj.find("inclination_deg");
        if (inc != jj.end()) {
          if (auto e = angle_deg(*inc, join_key(path, "inclination_deg"), j.inclination_rad))
            return *e;
        } else {
          j.inclination_rad = detail::angle_between(a.required_up, b.required_up);
        }
        if (auto why = unsatisfiable(j, a, b))
          return fail(inc != jj.end() ? join_key(path, "inclination_deg") : path, *why);
        if (auto e = opt_string(jj, path, "description", j.description)) return *e;
        m.joints.push_back(std::move(j));
      }
    }
    return m;
  }

 private:
  Error fail(const JsonPath& path, const std::string& reason,
             ErrorCode code = ErrorCode::parse) const {
    std::string msg = detail::source_location(source_, text_, locator_.locate(path));
    if (!path.empty()) msg += detail::json_path_string(path) + ": ";
    return make_error(code, msg + reason);
  }
  // A top-level key, or the root for "".
  Error fail(const char* top_key, const std::string& reason,
             ErrorCode code = ErrorCode::parse) const {
    return fail(*top_key ? JsonPath{{top_key}} : JsonPath{}, reason, code);
  }

  static std::string type(const json& j) { return j.type_name(); }

  static std::string sensor_list(const PlacementModel& m) {
    std::string s;
    for (const auto& x : m.sensors) s += (s.empty() ? "" : ", ") + x.name;
    return s;
  }

  std::optional<Error> opt_string(const json& obj, const JsonPath& base, const char* key,
                                  std::string& out) const {
    const auto it = obj.find(key);
    if (it == obj.end()) return std::nullopt;
    if (!it->is_string()) return fail(join_key(base, key), "expected a string, found " + type(*it));
    out = it->get<std::string>();
    return std::nullopt;
  }

  std::optional<Error> numbers3(const json& j, const JsonPath& path, double* out) const {
    if (!j.is_array()) return fail(path, "expected an array of 3 numbers, found " + type(j));
    if (j.size() != 3)
      return fail(path, "expected 3 numbers, found " + std::to_string(j.size()) + " elements");
    for (std::size_t i = 0; i < 3; ++i) {
      const json& e = j[i];
      if (!e.is_number()) return fail(join_index(path, i), "expected a number, found " + type(e));
      out[i] = e.get<double>();
      if (!std::isfinite(out[i])) return fail(join_index(path, i), "value is not finite");
    }
    return std::nullopt;
  }

  // An angle in degrees in [0, 180], returned in radians.
  std::optional<Error> angle_deg(const json& j, const JsonPath& path, double& out_rad) const {
    if (!j.is_number()) return fail(path, "expected a number of degrees, found " + type(j));
    const double d = j.get<double>();
    if (!(std::isfinite(d) && d >= 0.0 && d <= 180.0))
      return fail(path, dump(j) + " is out of range: must be in [0, 180] degrees");
    out_rad = d * kRadPerDeg;
    return std::nullopt;
  }

  std::optional<Error> tolerance(const json& obj, const JsonPath& path,
                                 const std::optional<double>& default_rad, double& out) const {
    const auto it = obj.find("tolerance_deg");
    if (it == obj.end()) {
      if (default_rad) {
        out = *default_rad;
        return std::nullopt;
      }
      return fail(path,
                  "missing key \"tolerance_deg\" (or give \"default_tolerance_deg\" at "
                  "the top level)");
    }
    return angle_deg(*it, join_key(path, "tolerance_deg"), out);
  }

  std::string_view text_;
  const std::string& source_;
  detail::JsonLocator locator_;
};

}  // namespace

// ------------------------------------------------------------------ model

const PlacementSensor* PlacementModel::find_sensor(std::string_view sensor_name) const {
  for (const auto& s : sensors)
    if (s.name == sensor_name) return &s;
  return nullptr;
}

const PlacementJoint* PlacementModel::find_joint(std::string_view joint_name) const {
  for (const auto& j : joints)
    if (j.name == joint_name) return &j;
  return nullptr;
}

Status PlacementModel::validate() const {
  auto bad = [](const std::string& msg) {
    return Status(make_error(ErrorCode::invalid_argument, "placement model: " + msg));
  };
  if (sensors.empty()) return bad("no sensor: the model needs at least one");
  std::set<std::string> names;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const PlacementSensor& s = sensors[i];
    const std::string who = "sensor " + std::to_string(i) + " (\"" + s.name + "\")";
    if (auto why = bad_name(s.name)) return bad(who + ": " + *why);
    if (!names.insert(s.name).second) return bad(who + ": duplicate sensor name");
    if (!nonzero_finite(s.required_up))
      return bad(who + ": required_up " + detail::fmt_vec(s.required_up) +
                 " is zero or not finite");
    if (!angle_in_range(s.tolerance_rad))
      return bad(who + ": tolerance_rad = " + detail::fmt_num(s.tolerance_rad) +
                 " must be in [0, pi]");
  }
  names.clear();
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const PlacementJoint& j = joints[i];
    const std::string who = "joint " + std::to_string(i) + " (\"" + j.name + "\")";
    if (auto why = bad_name(j.name)) return bad(who + ": " + *why);
    if (!names.insert(j.name).second) return bad(who + ": duplicate joint name");
    const PlacementSensor* a = find_sensor(j.sensor_a);
    const PlacementSensor* b = find_sensor(j.sensor_b);
    if (!a) return bad(who + ": unknown sensor \"" + j.sensor_a + "\"");
    if (!b) return bad(who + ": unknown sensor \"" + j.sensor_b + "\"");
    if (a == b) return bad(who + ": a joint needs two different sensors");
    if (!angle_in_range(j.inclination_rad))
      return bad(who + ": inclination_rad = " + detail::fmt_num(j.inclination_rad) +
                 " must be in [0, pi]");
    if (!angle_in_range(j.tolerance_rad))
      return bad(who + ": tolerance_rad = " + detail::fmt_num(j.tolerance_rad) +
                 " must be in [0, pi]");
    PlacementSensor ua = *a, ub = *b;
    ua.required_up = unit(ua.required_up);
    ub.required_up = unit(ub.required_up);
    if (auto why = unsatisfiable(j, ua, ub)) return bad(who + ": " + *why);
  }
  return {};
}

Result<PlacementModel> parse_placement_model(std::string_view text,
                                             const std::string& source_name) {
  text.remove_prefix(detail::utf8_bom_size(text));
  auto root = detail::parse_json_document<json>(text, source_name, name_duplicate);
  if (!root) return root.error();
  ModelReader reader(text, source_name);
  return reader.read(*root);
}

Result<PlacementModel> load_placement_model(const std::string& path) {
  auto text = detail::read_file_text(path, detail::kMaxSmallFileBytes);
  if (!text) return text.error();
  return parse_placement_model(*text, path);
}

// ------------------------------------------------------------------ check

SensorReading SensorReading::from(const PoseFeedback& fb) {
  SensorReading r;
  r.accel_mean = fb.window_samples > 0 ? fb.accel_mean : Vec3::Zero();
  r.still = fb.still && !fb.abnormal();
  return r;
}

const char* to_string(SensorPlacementStatus s) noexcept {
  switch (s) {
    case SensorPlacementStatus::ok: return "ok";
    case SensorPlacementStatus::out_of_tolerance: return "out of tolerance";
    case SensorPlacementStatus::moving: return "moving";
    case SensorPlacementStatus::missing: return "missing";
    case SensorPlacementStatus::invalid_reading: return "invalid reading";
  }
  return "?";
}

const char* to_string(JointPlacementStatus s) noexcept {
  switch (s) {
    case JointPlacementStatus::ok: return "ok";
    case JointPlacementStatus::out_of_tolerance: return "out of tolerance";
    case JointPlacementStatus::not_checked: return "not checked";
  }
  return "?";
}

const SensorPlacement* PlacementReport::sensor(std::string_view name) const {
  for (const auto& s : sensors)
    if (s.name == name) return &s;
  return nullptr;
}

const JointPlacement* PlacementReport::joint(std::string_view name) const {
  for (const auto& j : joints)
    if (j.name == name) return &j;
  return nullptr;
}

std::string PlacementReport::summary() const {
  std::size_t sensors_ok = 0, joints_ok = 0;
  for (const auto& s : sensors) sensors_ok += s.pass ? 1 : 0;
  for (const auto& j : joints) joints_ok += j.pass ? 1 : 0;
  std::string out = std::string(pass ? "PASS" : "FAIL") + ": " + std::to_string(sensors_ok) +
                    " of " + std::to_string(sensors.size()) + " sensors ok, " +
                    std::to_string(joints_ok) + " of " + std::to_string(joints.size()) +
                    " joints ok\n";
  for (const auto& s : sensors) out += "  " + s.message + "\n";
  for (const auto& j : joints) out += "  " + j.message + "\n";
  auto list = [&](const char* what, const std::vector<std::string>& v) {
    if (v.empty()) return;
    out += std::string("  ") + what + ":";
    for (const auto& n : v) out += " " + n;
    out += "\n";
  };
  list("unknown sensors (not in the model)", unknown_sensors);
  list("missing sensors (no reading)", missing_sensors);
  list("moving sensors", moving_sensors);
  list("sensors with an invalid reading", invalid_sensors);
  return out;
}

Result<PlacementCheck> PlacementCheck::create(PlacementModel model, PlacementCheckOptions options) {
  if (auto st = model.validate(); !st) return st.error();
  for (auto& s : model.sensors) s.required_up = unit(s.required_up);
  return PlacementCheck(std::move(model), options);
}

PlacementReport PlacementCheck::check(const std::map<std::string, PoseFeedback>& feedback) const {
  std::map<std::string, SensorReading> readings;
  for (const auto& [name, fb] : feedback) readings.emplace(name, SensorReading::from(fb));
  return check(readings);
}

PlacementReport PlacementCheck::check(const std::map<std::string, SensorReading>& readings) const {
  PlacementReport rep;
  bool all_ok = true;
  for (const PlacementSensor& ms : model_.sensors) {
    SensorPlacement r;
    r.name = ms.name;
    r.required_up = ms.required_up;
    r.tolerance_rad = ms.tolerance_rad;
    r.correction.angle_rad = kNaN;
    r.correction.axis = Vec3::Constant(kNaN);
    r.correction.axis_words = r.correction.body_words = "undefined (no reading)";
    const auto it = readings.find(ms.name);
    if (it == readings.end()) {
      r.status = SensorPlacementStatus::missing;
      r.message = ms.name + ": missing (no reading)";
      rep.missing_sensors.push_back(ms.name);
    } else if (!nonzero_finite(it->second.accel_mean)) {
      r.status = SensorPlacementStatus::invalid_reading;
      r.message = ms.name + ": invalid reading " + detail::fmt_vec(it->second.accel_mean) +
                  " (zero or not finite)";
      rep.invalid_sensors.push_back(ms.name);
    } else {
      const Vec3& a = it->second.accel_mean;
      r.measured_up = unit(a);
      r.correction = pose_correction(a, ms.required_up).value();  // inputs checked above
      r.error_rad = r.correction.angle_rad;
      r.nearest_pose = nearest_canonical_pose(a);
      const std::string off =
          deg(r.error_rad) + " from the required up (tolerance " + deg(ms.tolerance_rad) + ")";
      if (!it->second.still) {
        r.status = SensorPlacementStatus::moving;
        r.message = ms.name + ": moving (" + off + "; wait until it is still)";
        rep.moving_sensors.push_back(ms.name);
      } else if (r.error_rad <= ms.tolerance_rad) {
        r.status = SensorPlacementStatus::ok;
        r.message = ms.name + ": ok, " + off;
      } else {
        r.status = SensorPlacementStatus::out_of_tolerance;
        r.message = ms.name + ": out of tolerance, " + off +
                    "; correction: " + r.correction.axis_words + " (" + r.correction.body_words +
                    "); it reads " + to_string(r.nearest_pose) + " nearest";
      }
    }
    r.pass = r.status == SensorPlacementStatus::ok;
    all_ok = all_ok && r.pass;
    rep.sensors.push_back(std::move(r));
  }

  for (const PlacementJoint& mj : model_.joints) {
    JointPlacement r;
    r.name = mj.name;
    r.sensor_a = mj.sensor_a;
    r.sensor_b = mj.sensor_b;
    r.expected_rad = mj.inclination_rad;
    r.tolerance_rad = mj.tolerance_rad;
    const SensorPlacement* sa = rep.sensor(mj.sensor_a);
    const SensorPlacement* sb = rep.sensor(mj.sensor_b);
    const std::string head = mj.name + " (" + mj.sensor_a + "-" + mj.sensor_b + "): ";
    auto measured = [](const SensorPlacement* s) {
      return s->status == SensorPlacementStatus::ok ||
             s->status == SensorPlacementStatus::out_of_tolerance ||
             s->status == SensorPlacementStatus::moving;
    };
    if (measured(sa) && measured(sb)) {
      const auto inc = inclination_between(readings.at(mj.sensor_a).accel_mean,
                                           readings.at(mj.sensor_b).accel_mean);
      r.inclination_rad = inc.value();  // readings checked above
      r.error_rad = r.inclination_rad - mj.inclination_rad;
    }
    const std::string values = std::isnan(r.inclination_rad)
                                   ? std::string()
                                   : deg(r.inclination_rad) + " (expected " +
                                         fmt2(mj.inclination_rad * kDegPerRad) + " +/- " +
                                         deg(mj.tolerance_rad) + ")";
    std::string why;
    for (const SensorPlacement* s : {sa, sb}) {
      if (s->status == SensorPlacementStatus::missing)
        why += (why.empty() ? "" : ", ") + s->name + " is missing";
      if (s->status == SensorPlacementStatus::invalid_reading)
        why += (why.empty() ? "" : ", ") + s->name + " has an invalid reading";
      if (s->status == SensorPlacementStatus::moving)
        why += (why.empty() ? "" : ", ") + s->name + " is moving";
    }
    if (!why.empty()) {
      r.status = JointPlacementStatus::not_checked;
      r.message = head + "not checked: " + why + (values.empty() ? "" : " (now " + values + ")");
    } else if (std::abs(r.error_rad) <= mj.tolerance_rad) {
      r.status = JointPlacementStatus::ok;
      r.message = head + "ok, " + values;
    } else {
      r.status = JointPlacementStatus::out_of_tolerance;
      r.message = head + "out of tolerance, " + values + ", off by " +
                  fmt2(r.error_rad * kDegPerRad) + " deg";
    }
    r.pass = r.status == JointPlacementStatus::ok;
    all_ok = all_ok && r.pass;
    rep.joints.push_back(std::move(r));
  }

  for (const auto& [name, reading] : readings) {
    (void)reading;
    if (!model_.find_sensor(name)) rep.unknown_sensors.push_back(name);
  }
  rep.pass = all_ok && (rep.unknown_sensors.empty() || options_.allow_unknown_sensors);
  return rep;
}

}  // namespace imucal
