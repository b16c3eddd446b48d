#include <cmath>
#include <cstring>
#include <stdexcept>

#include "data/model.h"

namespace dmcf::data {

const char* role_name(Role r) {
  switch (r) {
    case Role::fluid: return "fluid";
    case Role::static_boundary: return "static_boundary";
    case Role::kinematic: return "kinematic";
    case Role::rigid: return "rigid";
  }
  return "?";
}

Role role_from_name(const std::string& name) {
  for (Role r : {Role::fluid, Role::static_boundary, Role::kinematic, Role::rigid})
    if (name == role_name(r)) return r;
  throw std::invalid_argument("unknown particle role '" + name +
                              "' (expected fluid, static_boundary, kinematic or rigid)");
}

std::map<std::int64_t, Role> gns_roles() {
  // NUM_PARTICLE_TYPES = 9; only type 3 is driven from the data instead of simulated.
  std::map<std::int64_t, Role> r;
  for (std::int64_t t = 0; t < 9; ++t) r[t] = t == 3 ? Role::kinematic : Role::fluid;
  r[0] = Role::rigid;
  return r;
}

std::map<std::int64_t, Role> lagrangebench_roles() {
  return {{0, Role::fluid}, {1, Role::static_boundary}, {2, Role::kinematic}, {3, Role::rigid}};
}

void check_finite_positions(const Trajectory& t) {
  const float* p = t.position.data();
  const std::size_t n = t.position.size();
  // An all-ones exponent marks NaN and Inf; OR-ing a flag keeps the common (clean) pass branch-free.
  std::uint32_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, p + i, 4);
    bad |= std::uint32_t((bits & 0x7f800000u) == 0x7f800000u);
  }
  if (!bad) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(p[i])) continue;
    const std::size_t per_frame = std::size_t(t.particles) * std::size_t(t.dim);
    throw std::runtime_error("position[" + std::to_string(i / per_frame) + ", " +
                             std::to_string(i % per_frame / t.dim) + ", " + std::to_string(i % t.dim) + "] is " +
                             (std::isnan(p[i]) ? "NaN" : "Inf"));
  }
}

void check_shapes(const Trajectory& t) {
  const auto fail = [](const std::string& what, std::size_t expected, std::size_t found) {
    throw std::runtime_error(what + " has " + std::to_string(found) + " values, expected " +
                             std::to_string(expected));
  };
  const std::size_t tnd = std::size_t(t.frames) * std::size_t(t.particles) * std::size_t(t.dim);
  if (t.dim < 1 || t.dim > 3) throw std::runtime_error("dim is " + std::to_string(t.dim) + ", expected 1, 2 or 3");
  if (!t.position.empty() && t.position.size() != tnd) fail("position", tnd, t.position.size());
  if (t.particle_type.size() != std::size_t(t.particles)) fail("particle_type", t.particles, t.particle_type.size());
  if (!t.velocity.empty() && t.velocity.size() != tnd) fail("velocity", tnd, t.velocity.size());
  if (!t.gravity.empty() && t.gravity.size() != std::size_t(t.dim)) fail("gravity", t.dim, t.gravity.size());
  if (t.boundary_position.size() % t.dim) fail("boundary_position", t.boundary_position.size() / t.dim * t.dim,
                                               t.boundary_position.size());
  if (t.boundary_normal.size() != t.boundary_position.size())
    fail("boundary_normal", t.boundary_position.size(), t.boundary_normal.size());
  if (!t.mass.empty() && t.mass.size() != std::size_t(t.particles)) fail("mass", t.particles, t.mass.size());
  if (!t.viscosity.empty() && t.viscosity.size() != std::size_t(t.particles))
    fail("viscosity", t.particles, t.viscosity.size());
  if (!t.step_context.empty() && (t.frames == 0 || t.step_context.size() % std::size_t(t.frames)))
    throw std::runtime_error("step_context has " + std::to_string(t.step_context.size()) +
                             " values, not a whole number per frame (" + std::to_string(t.frames) + " frames)");
}

namespace json_field {

namespace {

[[noreturn]] void bad(const std::string& file, const char* key, const std::string& expected,
                      const nlohmann::json* found) {
  std::string f = found ? found->dump() : "nothing (key missing)";
  if (f.size() > 80) f = f.substr(0, 77) + "...";
  throw std::runtime_error(file + ": key '" + key + "': expected " + expected + ", found " + f);
}

const nlohmann::json* find(const nlohmann::json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

}  // namespace

bool has(const nlohmann::json& j, const char* key) { return find(j, key) != nullptr; }

double number(const nlohmann::json& j, const char* key, const std::string& file) {
  const auto* v = find(j, key);
  if (!v || !v->is_number()) bad(file, key, "a number", v);
  return v->get<double>();
}

std::int64_t integer(const nlohmann::json& j, const char* key, const std::string& file) {
  const auto* v = find(j, key);
  if (!v || !v->is_number_integer()) bad(file, key, "an integer", v);
  return v->get<std::int64_t>();
}

std::vector<double> numbers(const nlohmann::json& j, const char* key, std::size_t count, const std::string& file) {
  const auto* v = find(j, key);
  const std::string expected = "an array of " + std::to_string(count) + " numbers";
  if (!v || !v->is_array() || v->size() != count) bad(file, key, expected, v);
  std::vector<double> out;
  for (const auto& x : *v) {
    if (!x.is_number()) bad(file, key, expected, v);
    out.push_back(x.get<double>());
  }
  return out;
}

std::vector<std::array<double, 2>> bounds(const nlohmann::json& j, const char* key, std::size_t dim,
                                          const std::string& file) {
  const auto* v = find(j, key);
  const std::string expected = std::to_string(dim) + " pairs [min, max] with min < max";
  if (!v || !v->is_array() || v->size() != dim) bad(file, key, expected, v);
  std::vector<std::array<double, 2>> out;
  for (const auto& p : *v) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
        !(p[0].get<double>() < p[1].get<double>()))
      bad(file, key, expected, v);
    out.push_back({p[0].get<double>(), p[1].get<double>()});
  }
  return out;
}

}  // namespace json_field

nlohmann::json roles_to_json(const std::map<std::int64_t, Role>& roles) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, role] : roles) j[std::to_string(id)] = role_name(role);
  return j;
}

std::map<std::int64_t, Role> roles_from_json(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object())
    throw std::runtime_error(file + ": key 'particle_roles': expected an object {\"id\": \"role\"}, found " +
                             j.dump());
  std::map<std::int64_t, Role> out;
  for (const auto& [k, v] : j.items()) {
    std::size_t used = 0;
    std::int64_t id = 0;
    try {
      id = std::stoll(k, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != k.size() || !v.is_string())
      throw std::runtime_error(file + ": key 'particle_roles': expected integer ids mapped to role names, found \"" +
                               k + "\": " + v.dump());
    try {
      out[id] = role_from_name(v.get<std::string>());
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(file + ": key 'particle_roles': " + e.what());
    }
  }
  return out;
}

}  // namespace dmcf::data
