#include <catch2/catch.hpp>

#include <cmath>

#include "sph/geometry.h"
#include "sph/kernel.h"

using namespace dmcf::sph;

namespace {

// sum_j W(|x_j|) dx^d over a fine lattice: the kernel's integral.
double lattice_integral(const Kernel& k, int dim, double dx) {
  const int n = int(std::ceil(k.support() / dx)) + 1;
  double s = 0;
  for (int a = -n; a <= n; ++a)
    for (int b = dim > 1 ? -n : 0; b <= (dim > 1 ? n : 0); ++b)
      for (int c = dim > 2 ? -n : 0; c <= (dim > 2 ? n : 0); ++c)
        s += k.w(dx * std::sqrt(double(a * a + b * b + c * c)));
  return s * std::pow(dx, dim);
}

}  // namespace

TEST_CASE("kernels integrate to one and dW/dr is the derivative of W", "[sph]") {
  for (KernelType type : {KernelType::quintic, KernelType::wendland})
    for (int dim = 1; dim <= 3; ++dim) {
      const double h = 0.01;
      const Kernel k(type, dim, h);
      INFO(kernel_name(type) << " " << dim << "D");
      CHECK(lattice_integral(k, dim, h / (dim == 3 ? 8 : 32)) == Approx(1).epsilon(2e-3));
      CHECK(k.w(k.support()) == 0);
      CHECK(k.dw(k.support() * 1.01) == 0);
      for (double q : {0.3, 0.9, 1.4, 1.99, 2.5}) {
        const double r = q * h, e = 1e-7 * h;
        if (r >= k.support()) continue;
        CHECK(k.dw(r) == Approx((k.w(r + e) - k.w(r - e)) / (2 * e)).epsilon(1e-6));
        CHECK(k.dw(r) < 0);
      }
    }
}

TEST_CASE("box walls: three layers around the domain, surface samples with normals into the fluid", "[sph]") {
  Scene s;
  s.dim = 2;
  s.domain = {{{0, 1}, {0, 0.5}, {0, 0}}};
  s.fluids.push_back({Shape{Shape::Kind::box, {0.5, 0.1, 0}, {0.5, 0.1, 0}}, {}});
  const ParticleSetup p = sample_scene(s, 0.1, 3);
  CHECK(p.fluid.size() / 2 == 10 * 2);
  CHECK(p.wall.size() / 2 == 16 * 11 - 10 * 5);
  REQUIRE(p.boundary.size() / 2 == 12 * 7 - 10 * 5);
  for (std::size_t i = 0; i < p.boundary.size(); i += 2) {
    const double nx = p.boundary_normal[i], ny = p.boundary_normal[i + 1];
    CHECK(std::hypot(nx, ny) == Approx(1));
    // Towards the domain's centre.
    CHECK(nx * (0.5 - p.boundary[i]) + ny * (0.25 - p.boundary[i + 1]) > 0);
  }
  CHECK_THROWS_WITH(sample_scene(s, 0.3, 3), Catch::Contains("not a whole multiple of the spacing"));
}

TEST_CASE("obstacles: wall layers inside the surface, fluid carved out, normals out of the solid", "[sph]") {
  Scene s;
  s.dim = 2;
  s.domain = {{{0, 1}, {0, 1}, {0, 0}}};
  s.fluids.push_back({Shape{Shape::Kind::box, {0.5, 0.5, 0}, {0.5, 0.5, 0}}, {}});
  Shape disc{Shape::Kind::ball, {0.5, 0.5, 0}, {}, 0, 0.2};
  Shape box{Shape::Kind::box, {0.2, 0.8, 0}, {0.05, 0.1, 0}, 0.5, 0};
  s.obstacles = {disc, box};
  const double dx = 0.01;
  const ParticleSetup p = sample_scene(s, dx, 3);
  const SolidMap solids(s, dx, 3);
  for (std::size_t i = 0; i < p.fluid.size(); i += 2) REQUIRE(solids.depth(&p.fluid[i]) < 0);
  for (std::size_t i = 0; i < p.wall.size(); i += 2) {
    REQUIRE(solids.depth(&p.wall[i]) > 0);
    REQUIRE(solids.depth(&p.wall[i]) < 3 * dx + 1e-12);
  }
  long on_disc = 0;
  for (std::size_t i = 0; i < p.boundary.size(); i += 2) {
    const double dxc = p.boundary[i] - 0.5, dyc = p.boundary[i + 1] - 0.5, r = std::hypot(dxc, dyc);
    if (r > 0.25) continue;
    ++on_disc;
    CHECK(r > 0.2 - dx);
    CHECK((p.boundary_normal[i] * dxc + p.boundary_normal[i + 1] * dyc) / r == Approx(1).epsilon(1e-6));
  }
  // The disc's surface layer: every lattice point less than one spacing inside it.
  long expected = 0;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) {
      const double r = std::hypot((i + 0.5) * dx - 0.5, (j + 0.5) * dx - 0.5);
      expected += r <= 0.2 && r > 0.2 - dx;
    }
  CHECK(on_disc == expected);
}
