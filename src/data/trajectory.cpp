#include <algorithm>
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

namespace {

// The first non-finite value of `v`, or v.size(). An all-ones exponent marks NaN and Inf; OR-ing a flag keeps the
// common (clean) pass branch-free.
std::size_t first_non_finite(const std::vector<float>& v) {
  std::uint32_t bad = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, v.data() + i, 4);
    bad |= std::uint32_t((bits & 0x7f800000u) == 0x7f800000u);
  }
  if (!bad) return v.size();
  std::size_t i = 0;
  while (std::isfinite(v[i])) ++i;
  return i;
}

std::string non_finite_name(float x) { return std::isnan(x) ? "NaN" : "Inf"; }

}  // namespace

void check_finite(const Trajectory& t, std::int64_t first_frame) {
  const std::size_t dim = std::size_t(std::max(t.dim, 1)), per_frame = std::size_t(t.particles) * dim;
  for (const auto& [name, v] : {std::pair<const char*, const std::vector<float>*>{"position", &t.position},
                                {"velocity", &t.velocity}}) {
    const std::size_t i = first_non_finite(*v);
    if (i == v->size()) continue;
    const std::size_t f = i / per_frame + std::size_t(first_frame), p = i % per_frame / dim;
    throw std::runtime_error("frame " + std::to_string(f) + ", particle " + std::to_string(p) + ": " + name + "[" +
                             std::to_string(f) + ", " + std::to_string(p) + ", " + std::to_string(i % dim) +
                             "] is " + non_finite_name((*v)[i]));
  }
  const std::pair<const char*, const std::vector<float>*> small[] = {
      {"boundary_position", &t.boundary_position}, {"boundary_normal", &t.boundary_normal}, {"gravity", &t.gravity},
      {"mass", &t.mass}, {"viscosity", &t.viscosity}, {"step_context", &t.step_context}};
  for (const auto& [name, v] : small) {
    const std::size_t i = first_non_finite(*v);
    if (i < v->size())
      throw std::runtime_error(std::string(name) + " value " + std::to_string(i) + " is " + non_finite_name((*v)[i]));
  }
}

std::vector<float> forward_difference_velocity(const std::vector<float>& position, std::size_t frames,
                                               std::size_t row, double dt) {
  if (frames < 2) return {};
  std::vector<float> v(frames * row);
  for (std::size_t f = 0; f + 1 < frames; ++f)
    for (std::size_t k = 0; k < row; ++k)
      v[f * row + k] = float((double(position[(f + 1) * row + k]) - position[f * row + k]) / dt);
  std::copy_n(v.begin() + std::ptrdiff_t((frames - 2) * row), row, v.begin() + std::ptrdiff_t((frames - 1) * row));
  return v;
}

void complete_from_metadata(Trajectory& t, const Metadata& md) {
  if (!(t.dt > 0)) t.dt = md.dt;
  if (t.gravity.empty()) t.gravity.assign(md.gravity.begin(), md.gravity.end());
  if (t.boundary_position.empty() && md.sampled_walls && md.bounds.size() == std::size_t(t.dim))
    sample_walls(md.bounds, *md.sampled_walls, t.boundary_position, t.boundary_normal);
  if (t.velocity.empty() && md.forward_difference_velocity && t.dt > 0 && !t.position.empty())
    t.velocity = forward_difference_velocity(t.position, std::size_t(t.frames),
                                             std::size_t(t.particles) * std::size_t(t.dim), t.dt);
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
