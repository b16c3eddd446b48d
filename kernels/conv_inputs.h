// The contiguous input bundles of cconv (and conv_corners) and ascc, shared by the CPU and CUDA adapters: each
// backend turns them into its kernels' raw pointers, which the bundle's tensors keep alive.
#pragma once

#include <ATen/core/Tensor.h>

namespace dmcf {

// Contiguous inputs of dmcf::cconv, its backward and dmcf::conv_corners (which passes empty filters and
// features: it reads neither).
struct CConvInputs {
  at::Tensor filters, out_positions, extents, inp_positions, inp_features, inp_importance, index, importance, splits;
  CConvInputs(const at::Tensor& f, const at::Tensor& op, const at::Tensor& ex, const at::Tensor& ip,
              const at::Tensor& feat, const at::Tensor& iimp, const at::Tensor& idx, const at::Tensor& nimp,
              const at::Tensor& sp)
      : filters(f.contiguous()), out_positions(op.contiguous()), extents(ex.contiguous()),
        inp_positions(ip.contiguous()), inp_features(feat.contiguous()), inp_importance(iimp.contiguous()),
        index(idx.contiguous()), importance(nimp.contiguous()), splits(sp.contiguous()) {}
};

// Contiguous inputs of dmcf::ascc and its backward: one point set is both the rows and the sources.
struct AsccInputs {
  at::Tensor filters, positions, extents, features, index, importance, splits;
  AsccInputs(const at::Tensor& f, const at::Tensor& p, const at::Tensor& ex, const at::Tensor& feat,
             const at::Tensor& idx, const at::Tensor& imp, const at::Tensor& sp)
      : filters(f.contiguous()), positions(p.contiguous()), extents(ex.contiguous()), features(feat.contiguous()),
        index(idx.contiguous()), importance(imp.contiguous()), splits(sp.contiguous()) {}
};

}  // namespace dmcf
