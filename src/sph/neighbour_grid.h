// The solver's neighbour search (internal to src/sph): the cell grid with its counting sort of the particles,
// the candidates around a particle, and the neighbour lists of a substep.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sph/geometry.h"
#include "sph/kernel.h"
#include "sph/particles.h"
#include "sph/solver.h"

namespace dmcf::sph {

// Cells of half the kernel support over the walls' extent (5^d cells around a particle cover its support with
// 30% fewer candidates in 2D than 3^d cells of the full support). The fluid is put into cell order by a
// counting sort every substep, so that a cell's particles are contiguous and neighbours are close in memory;
// the static walls are sorted once.
template <int D>
class NeighbourGrid {
 public:
  NeighbourGrid(const Scene& scene, const SolverParams& prm, double support) {
    cell_ = 0.5 * support;
    ncells_ = 1;
    for (int k = 0; k < D; ++k) {
      const double margin = (prm.wall_layers + 1) * prm.dx;
      lo_[k] = scene.domain[k][0] - margin;
      dims_[k] = std::max(1L, long(std::ceil((scene.domain[k][1] + margin - lo_[k]) / cell_)));
      stride_[k] = ncells_;
      ncells_ *= dims_[k];
    }
  }

  long cell_coord(double x, int k) const {
    // Particles beyond the grid (escaping ones) share its edge cells: still correct, only slower.
    const double c = std::floor((x - lo_[k]) / cell_);
    return c < 0 ? 0 : c >= double(dims_[k]) ? dims_[k] - 1 : long(c);
  }

  void sort_walls(Particles<D>& ps) {
    sort_cells(ps.x, ps.nf, ps.nw, wall_start_);
    permute(ps.x, ps.nf, D);
  }

  void sort_fluid(Particles<D>& ps) {
    sort_cells(ps.x, 0, ps.nf, fluid_start_);
    permute(ps.x, 0, D);
    permute(ps.v, 0, D);
    permute(ps.rho, 0, 1);
    permute(ps.vol, 0, 1);
    permute(ps.a, 0, D);
    permute(ps.id, 0, 1);
  }

  // Calls f(j) for every particle j in the cells around particle i (i itself included), fluid then walls per
  // row of cells, in a fixed order.
  template <class F>
  void for_candidates(const Particles<D>& ps, std::size_t i, bool walls, F&& f) const {
    long c[3] = {0, 0, 0};
    for (int k = 0; k < D; ++k) c[k] = cell_coord(ps.x[i * D + k], k);
    const long x0 = std::max(0L, c[0] - 2), x1 = std::min(dims_[0] - 1, c[0] + 2);
    const int rows = D == 1 ? 1 : D == 2 ? 5 : 25;
    for (int r = 0; r < rows; ++r) {
      long base = 0;
      bool inside = true;
      if (D >= 2) {
        const long cy = c[1] + r % 5 - 2;
        inside = cy >= 0 && cy < dims_[1];
        base += cy * stride_[1];
      }
      if (D == 3) {
        const long cz = c[2] + r / 5 - 2;
        inside = inside && cz >= 0 && cz < dims_[2];
        base += cz * stride_[2];
      }
      if (!inside) continue;
      const std::size_t lo = std::size_t(base + x0), hi = std::size_t(base + x1 + 1);
      for (long s = fluid_start_[lo]; s < fluid_start_[hi]; ++s) f(std::size_t(s));
      if (walls)
        for (long s = wall_start_[lo]; s < wall_start_[hi]; ++s) f(ps.nf + std::size_t(s));
    }
  }

 private:
  // Counting sort of particles [first, first + count) by cell (histogram, prefix sum, scatter): `start` gets
  // the cell offsets relative to `first`, perm_ the old index of each new slot.
  void sort_cells(const std::vector<double>& x, std::size_t first, std::size_t count, std::vector<long>& start) {
    start.assign(std::size_t(ncells_) + 1, 0);
    cell_of_.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      long c = 0;
      for (int k = 0; k < D; ++k) c += cell_coord(x[(first + i) * D + k], k) * stride_[k];
      cell_of_[i] = c;
      ++start[std::size_t(c) + 1];
    }
    for (long c = 0; c < ncells_; ++c) start[std::size_t(c) + 1] += start[std::size_t(c)];
    fill_.assign(start.begin(), start.end() - 1);
    perm_.resize(count);
    for (std::size_t i = 0; i < count; ++i) perm_[std::size_t(fill_[std::size_t(cell_of_[i])]++)] = i;
  }

  // Applies perm_ to w values per particle of `a` from particle `first` on.
  template <class T>
  void permute(std::vector<T>& a, std::size_t first, std::size_t w) {
    std::vector<T> b(perm_.size() * w);
    for (std::size_t i = 0; i < perm_.size(); ++i)
      for (std::size_t k = 0; k < w; ++k) b[i * w + k] = a[(first + perm_[i]) * w + k];
    std::copy(b.begin(), b.end(), a.begin() + long(first * w));
  }

  double cell_ = 0;
  std::array<double, D> lo_{};
  std::array<long, D> dims_{}, stride_{};
  long ncells_ = 0;
  std::vector<long> fluid_start_, wall_start_, fill_, cell_of_;  // cell offsets into the fluid and the walls
  std::vector<std::size_t> perm_;
};

// The neighbour lists of one substep: for every fluid particle its fluid and wall neighbours j within the
// support and fw = (dW/dr)/r (grad_i W_ij = fw r_ij), in grid order, for the continuity and momentum passes;
// cap entries per fluid particle.
template <int D>
struct NeighbourLists {
  // Lists for about 1.5 times the neighbours of a particle in the lattice; they grow when needed.
  NeighbourLists(double support, double dx) : cap(std::size_t(1.5 * std::pow(2 * support / dx, D)) + 8) {}

  void build(const NeighbourGrid<D>& grid, const Particles<D>& ps, const Kernel& kernel, double support2) {
    for (;;) {
      nb_j.resize(ps.nf * cap);
      nb_fw.resize(ps.nf * cap);
      nb_count.resize(ps.nf);
      const long nf = long(ps.nf);
#pragma omp parallel for schedule(static) if (ps.parallel)
      for (long i = 0; i < nf; ++i) list_neighbours(grid, ps, kernel, std::size_t(i), support2);
      // A list that outgrew its capacity was only counted: grow to the largest and redo.
      std::size_t most = 0;
      for (std::size_t i = 0; i < ps.nf; ++i) most = std::max(most, nb_count[i]);
      if (most <= cap) return;
      cap = most + most / 4;
    }
  }

  std::size_t cap = 0;
  std::vector<std::uint32_t> nb_j;
  std::vector<double> nb_fw;
  std::vector<std::size_t> nb_count;

 private:
  void list_neighbours(const NeighbourGrid<D>& grid, const Particles<D>& ps, const Kernel& kernel, std::size_t i,
                       double support2) {
    const double* xi = &ps.x[i * D];
    std::uint32_t* js = &nb_j[i * cap];
    double* fws = &nb_fw[i * cap];
    std::size_t count = 0;
    grid.for_candidates(ps, i, true, [&](std::size_t j) {
      double r2 = 0;
      for (int k = 0; k < D; ++k) {
        const double r = xi[k] - ps.x[j * D + k];
        r2 += r * r;
      }
      if (r2 >= support2 || r2 == 0) return;
      if (count < cap) {
        const double rr = std::sqrt(r2);
        js[count] = std::uint32_t(j);
        fws[count] = kernel.dw(rr) / rr;
      }
      ++count;
    });
    nb_count[i] = count;
  }
};

}  // namespace dmcf::sph
