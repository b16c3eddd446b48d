// The TorchScript source of a DMCF step: DmcfImpl::forward (src/models/dmcf.cpp) statement by statement,
// with the layer loops unrolled for the model's structure, so that an exported step reproduces the native one
// (the same operators on the same operands in the same order).
#include <torch/nn/modules/linear.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "export/export.h"
#include "models/dmcf.h"

namespace dmcf {
namespace {

// The shortest decimal that reads back as the same double, as a float literal ("0.02", "1e-05", "2.0").
std::string num(double v) {
  if (!std::isfinite(v)) throw std::invalid_argument("export: a hyperparameter is not finite (" + std::to_string(v) + ")");
  char buf[40];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string boolean(bool b) { return b ? "True" : "False"; }
std::string quoted(const std::string& s) { return "\"" + s + "\""; }

std::string floats(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

// The module attribute holding parameter `param` of layer `layer` (export.cpp registers "layer.param" so).
std::string attr(const std::string& layer, const std::string& param) { return "self." + layer + "_" + param; }

template <class Impl>
const Impl& layer(const DmcfImpl& model, const std::string& name) {
  for (const auto& child : model.named_children())
    if (child.key() == name)
      if (const auto* p = dynamic_cast<const Impl*>(child.value().get())) return *p;
  throw std::invalid_argument("export: the dmcf model has no layer '" + name + "' of the expected kind");
}

// The options every ContinuousConv of the model passes to dmcf.cconv; the source's cconv() has them as literals.
struct ConvCall {
  std::string coordinate_mapping, interpolation;
  bool align_corners, normalize;
  bool operator==(const ConvCall& o) const {
    return coordinate_mapping == o.coordinate_mapping && interpolation == o.interpolation &&
           align_corners == o.align_corners && normalize == o.normalize;
  }
};

ConvCall call_of(const ContinuousConvOptions& o) {
  return {o.coordinate_mapping(), o.interpolation(), o.align_corners(), o.normalize()};
}

// forward()'s body and the layers it reads.
class ForwardWriter {
 public:
  explicit ForwardWriter(const DmcfImpl& model) : model_(model) {}

  void line(const std::string& s) { body_ += "    " + s + "\n"; }
  void nested(const std::string& s) { body_ += "        " + s + "\n"; }
  const std::string& body() const { return body_; }
  const ConvCall& conv_call() const { return call_; }

  // ContinuousConvImpl::forward: the convolution plus its bias; corners: a variable made by corners() for a
  // list several layers share.
  std::string conv(const std::string& name, const std::string& features, const std::string& inp,
                   const std::string& out, const std::string& neighbors, const std::string& corners = "(None, None)",
                   bool with_bias = true) {
    const auto& c = layer<ContinuousConvImpl>(model_, name);
    const ConvCall call = call_of(c.options);
    if (!has_call_) call_ = call, has_call_ = true;
    if (!(call == call_))
      throw std::invalid_argument("export: layer '" + name +
                                  "' has convolution options (coordinate mapping, interpolation, align_corners, "
                                  "normalize) that differ from the model's other convolutions");
    const std::string term = "self.cconv(" + attr(name, "kernel") + ", " + num(2 * c.options.radius()) + ", " +
                             features + ", " + inp + ", " + out + ", " + neighbors + ", " + corners + ")";
    return with_bias && c.bias.defined() ? "(" + term + " + " + attr(name, "bias") + ")" : term;
  }

  // The bias of layer `name` (a ContinuousConv or a Linear), or "" when it has none.
  std::string bias(const std::string& name) {
    for (const auto& child : model_.named_children())
      if (child.key() == name) {
        const auto* linear = dynamic_cast<const torch::nn::LinearImpl*>(child.value().get());
        const bool defined = linear ? linear->bias.defined() : layer<ContinuousConvImpl>(model_, name).bias.defined();
        return defined ? attr(name, "bias") : "";
      }
    throw std::invalid_argument("export: the dmcf model has no layer '" + name + "'");
  }

  // ContinuousConvImpl::add_corners for layer `name`: the corners of its list, for every layer that reads it.
  std::string corners(const std::string& name, const std::string& inp, const std::string& out,
                      const std::string& neighbors) {
    const auto& c = layer<ContinuousConvImpl>(model_, name);
    return "self.corners(" + attr(name, "kernel") + ", " + num(2 * c.options.radius()) + ", " + inp + ", " + out +
           ", " + neighbors + ")";
  }

  // forward_parts (modules/continuous_conv.cpp) of layers a and b: one convolution with the kernels side by
  // side over features of both parts, plus both biases.
  std::string conv_parts(const std::string& a, const std::string& b, const std::string& a_features,
                         const std::string& b_features, const std::string& inp, const std::string& out,
                         const std::string& neighbors, const std::string& corners) {
    const auto &ca = layer<ContinuousConvImpl>(model_, a), &cb = layer<ContinuousConvImpl>(model_, b);
    const std::string term = "self.cconv(self.parts_kernel(" + attr(a, "kernel") + ", " + attr(b, "kernel") + "), " +
                             num(2 * ca.options.radius()) + ", self.parts_features(" + a_features + ", " + b_features +
                             "), " + inp + ", " + out + ", " + neighbors + ", " + corners + ")";
    if (!ca.bias.defined() && !cb.bias.defined()) return term;
    const auto bias = [&](const std::string& name, const ContinuousConvImpl& c) {
      return c.bias.defined() ? attr(name, "bias")
                              : "torch.zeros([" + std::to_string(c.options.out_channels()) +
                                    "], dtype=pos.dtype, device=pos.device)";
    };
    return "(" + term + " + torch.cat([" + bias(a, ca) + ", " + bias(b, cb) + "]))";
  }

  // The neighbour list ContinuousConvImpl::neighbors would search for layer `name`.
  std::string conv_neighbors(const std::string& name, const std::string& inp, const std::string& out) {
    const auto& o = layer<ContinuousConvImpl>(model_, name).options;
    return "self.neighbors(" + inp + ", " + out + ", " + num(o.radius()) + ", " + quoted(o.window()) + ", " +
           boolean(o.ignore_query_points()) + ")";
  }

  std::string dense_weight(const std::string& name) {
    layer<torch::nn::LinearImpl>(model_, name);
    return attr(name, "weight");
  }

  std::string dense(const std::string& name, const std::string& x) {
    const auto& d = layer<torch::nn::LinearImpl>(model_, name);
    return "torch.linear(" + x + ", " + attr(name, "weight") + ", " + (d.bias.defined() ? attr(name, "bias") : "None") +
           ")";
  }

 private:
  const DmcfImpl& model_;
  std::string body_;
  ConvCall call_{};
  bool has_call_ = false;
};

std::string h(size_t l, size_t s) { return "h" + std::to_string(l) + "_" + std::to_string(s); }
std::string p(size_t s) { return "p" + std::to_string(s); }
std::string nb(size_t sp, size_t s) { return "nb_" + std::to_string(sp) + "to" + std::to_string(s); }
std::string nb_bnd(size_t s) { return "nb_bnd_to" + std::to_string(s); }
std::string cr(size_t sp, size_t s) { return "corners_" + std::to_string(sp) + "to" + std::to_string(s); }
std::string cr_bnd(size_t s) { return "corners_bnd_to" + std::to_string(s); }

// Steps 1.-5. of DmcfImpl::forward: frame, advection, crop, features, preprocessing into h0_0 over p0.
void write_inputs(ForwardWriter& w, const DmcfOptions& o) {
  const std::string d = std::to_string(o.dim), like = "dtype=pos.dtype, device=pos.device";
  w.line("# 0. The inputs: floating point, on the parameters' device, computed in the parameters' dtype and");
  w.line("# returned in the inputs'.");
  w.line("param = " + attr("fluid_convs", "kernel"));
  w.line("assert pos.is_floating_point() and vel.is_floating_point() and box.is_floating_point() and "
         "box_normals.is_floating_point() and gravity.is_floating_point(), \"dmcf step: pos, vel, box, "
         "box_normals and gravity: expected floating-point tensors\"");
  w.line("assert pos.device == param.device and vel.device == param.device and box.device == param.device and "
         "box_normals.device == param.device and gravity.device == param.device, \"dmcf step: pos, vel, box, "
         "box_normals and gravity: expected tensors on the model's device {}, got {}, {}, {}, {} and {} (move the "
         "module with .to(device))\".format(param.device, pos.device, vel.device, box.device, box_normals.device, "
         "gravity.device)");
  w.line("in_dtype = pos.dtype");
  w.line("pos = pos.to(param.dtype)");
  w.line("vel = vel.to(param.dtype)");
  w.line("box = box.to(param.dtype)");
  w.line("box_normals = box_normals.to(param.dtype)");
  w.line("gravity = gravity.to(param.dtype)");
  w.line("assert pos.dim() == 2 and pos.size(1) == " + d + ", \"pos: expected [N, " + d + "] positions\"");
  w.line("assert vel.size() == pos.size(), \"vel: expected the shape of pos\"");
  w.line("assert box.dim() == 2 and box.size(1) == " + d + ", \"box: expected [Nb, " + d + "] boundary samples\"");
  w.line("assert box_normals.size() == box.size(), \"box_normals: expected the shape of box\"");
  w.line("assert gravity.dim() == 1 and gravity.size(0) == " + d + ", \"gravity: expected [" + d + "]\"");
  w.line("n = pos.size(0)");
  w.line("# 1. Gravity-equivariant frame (gravity along -y), everything in 3D.");
  w.line("g = self.to3(gravity.view(1, -1)).view(3)");
  w.line(o.gravity_transform ? "R = self.gravity_rotation(g)" : "R = torch.eye(3, " + like + ")");
  w.line("x = torch.mm(self.to3(pos), R.t())");
  w.line("v = torch.mm(self.to3(vel), R.t())");
  w.line("box_all = torch.mm(self.to3(box), R.t())");
  w.line("normals_all = torch.mm(self.to3(box_normals), R.t())");
  w.line("g = torch.mv(R, g)");
  w.line("# 2. Advection (semi-implicit Euler).");
  w.line("v_star = v + " + num(o.dt) + " * g");
  w.line("x_star = x + " + num(o.dt) + " * v_star");
  w.line("# 3. Boundary crop: the fluid's bounding box grown by 2 * particle_radii[-1].");
  w.line("bnd = box_all");
  w.line("nrm = normals_all");
  w.line("if box_all.size(0) > 0 and n > 0:");
  const std::string margin = num(2 * o.particle_radii.back());
  w.nested("lo = torch.min(x_star, 0)[0] - " + margin);
  w.nested("hi = torch.max(x_star, 0)[0] + " + margin);
  w.nested("keep = torch.logical_and(box_all >= lo, box_all <= hi).all(1).nonzero().view(-1)");
  w.nested("bnd = box_all.index_select(0, keep)");
  w.nested("nrm = normals_all.index_select(0, keep)");
  w.line("# 4. Features: fluid [1, v*" + std::string(o.use_acc ? ", g" : "") + "], boundary [1, n].");
  w.line("fluid_feats = torch.cat([torch.ones([n, 1], " + like + "), v_star" +
         (o.use_acc ? ", g.view(1, 3).expand(n, 3)" : "") + "], 1)");
  w.line("bnd_feats = torch.cat([torch.ones([bnd.size(0), 1], " + like + "), nrm], 1)");
  w.line("# 5. Type-aware preprocessing onto all points p0 = [x*; b].");
  w.line("p0 = torch.cat([x_star, bnd], 0)");
  w.line("# The list p0 -> p0 within r0 serves the preprocessing (its fluid and boundary parts), the trunk's");
  w.line("# scale-0 layers and the ASCC.");
  w.line("index_0to0, splits_0to0, d2_0to0 = dmcf.radius_search(p0, p0, " + num(o.particle_radii[0]) +
         ", False, True)");
  w.line(nb(0, 0) + " = self.windowed(index_0to0, splits_0to0, d2_0to0, " + num(o.particle_radii[0]) +
         ", \"poly6\")");
  w.line(cr(0, 0) + " = " + w.corners("fluid_convs", "p0", "p0", nb(0, 0)));
  w.line(h(0, 0) + " = torch.cat([" +
         w.conv_parts("fluid_convs", "obs_convs", "fluid_feats", "bnd_feats", "p0", "p0", nb(0, 0), cr(0, 0)) + ",");
  w.line("                  torch.cat([" + w.dense("fluid_dense", "fluid_feats") + ", " +
         w.dense("obs_dense", "bnd_feats") + "], 0)], 1)");
}

// Step 6: the trunk, as DmcfImpl's constructor lays it out (conv<l>_<s'>to<s>, bnd_conv<l>_to<s> with
// boundary_all_layers, dense<l>_<s>, residual where the widths match); returns the name of the last layer's
// scale-0 output.
std::string write_trunk(ForwardWriter& w, const DmcfOptions& o) {
  const size_t scales = o.strides.size(), layers = o.layer_channels.size();
  w.line("# 6. Trunk: query points per scale; one neighbour search per pair (input scale, output scale).");
  const std::string query = o.query_points == DmcfOptions::QueryPoints::Voxel ? "dmcf.query_points"
                                                                               : "self.particle_query_points";
  for (size_t s = 1; s < scales; ++s)
    w.line(p(s) + " = " + query + "(p0, " + floats(o.voxel_size) + ", " + std::to_string(o.strides[s]) + ")");
  if (o.boundary_all_layers)
    for (size_t s = 0; s < scales; ++s) {
      w.line(nb_bnd(s) + " = self.neighbors(bnd, " + p(s) + ", " + num(o.particle_radii[s]) + ", \"poly6\", False)");
      w.line(cr_bnd(s) + " = " + w.corners("bnd_conv1_to" + std::to_string(s), "bnd", p(s), nb_bnd(s)));
    }
  std::vector<std::vector<bool>> searched(scales, std::vector<bool>(scales, false));
  searched[0][0] = true;  // by the preprocessing
  std::vector<int64_t> in_channels = {3 * o.layer_channels[0][0]};
  for (size_t l = 1; l < layers; ++l) {
    const auto& out_channels = o.layer_channels[l];
    w.line("# layer " + std::to_string(l));
    for (size_t s = 0; s < in_channels.size(); ++s)
      w.line("a" + std::to_string(l - 1) + "_" + std::to_string(s) + " = torch.relu(" + h(l - 1, s) + ")");
    for (size_t s = 0; s < out_channels.size(); ++s) {
      // As DmcfImpl::forward: the layers onto scale s summed in place, then the dense layer, the biases
      // summed in order and added once, the residual.
      std::string biases;
      const auto add_bias = [&](const std::string& layer_name) {
        const std::string b = w.bias(layer_name);
        if (!b.empty()) biases += (biases.empty() ? "" : " + ") + b;
      };
      for (size_t sp = 0; sp < in_channels.size(); ++sp) {
        const std::string name = "conv" + std::to_string(l) + "_" + std::to_string(sp) + "to" + std::to_string(s);
        if (!searched[sp][s]) {
          const std::string radius = num(o.particle_radii[std::max(s, sp)]);
          w.line(nb(sp, s) + " = " +
                 (searched[s][sp] ? "self.reversed_neighbors(" + nb(s, sp) + ", " + p(sp) + ", " + p(s) + ", " + radius
                                  : "self.neighbors(" + p(sp) + ", " + p(s) + ", " + radius + ", \"poly6\", False") +
                 ")");
          w.line(cr(sp, s) + " = " + w.corners(name, p(sp), p(s), nb(sp, s)));
          searched[sp][s] = true;
        }
        const std::string y = w.conv(name, "a" + std::to_string(l - 1) + "_" + std::to_string(sp), p(sp), p(s),
                                     nb(sp, s), cr(sp, s), /*with_bias=*/false);
        w.line(sp ? h(l, s) + ".add_(" + y + ")" : h(l, s) + " = " + y);
        add_bias(name);
      }
      if (o.boundary_all_layers) {
        const std::string name = "bnd_conv" + std::to_string(l) + "_to" + std::to_string(s);
        w.line(h(l, s) + ".add_(" + w.conv(name, "bnd_feats", "bnd", p(s), nb_bnd(s), cr_bnd(s), false) + ")");
        add_bias(name);
      }
      if (s < in_channels.size()) {
        const std::string a = "a" + std::to_string(l - 1) + "_" + std::to_string(s);
        const std::string dense = "dense" + std::to_string(l) + "_" + std::to_string(s);
        w.line(h(l, s) + ".addmm_(" + a + ", " + w.dense_weight(dense) + ".t())");
        add_bias(dense);
      }
      if (!biases.empty()) w.line(h(l, s) + ".add_(" + biases + ")");
      if (s < in_channels.size() && in_channels[s] == out_channels[s])
        w.line(h(l, s) + ".add_(" + h(l - 1, s) + ")  # residual");
    }
    in_channels = out_channels;
  }
  return h(layers - 1, 0);
}

// Steps 7.-8. and the return: ASCC corrections over fluid and boundary (output: cconv: a CConv onto the fluid),
// back to the caller's frame.
void write_output(ForwardWriter& w, const DmcfImpl& model, const std::string& trunk_out) {
  const DmcfOptions& o = model.options;
  const std::string d = std::to_string(o.dim);
  if (o.output == DmcfOptions::Output::Ascc) {
    const auto& ascc = layer<AntisymmetricConvImpl>(model, "sym_convs").options;
    w.line("# 7.-8. ASCC over fluid and boundary particles; the boundary rows are dropped from the correction.");
    w.line("nb_ascc = self.without_coincident(index_0to0, splits_0to0, d2_0to0, " + num(ascc.radius()) + ", " +
           quoted(ascc.window()) + ")");
    w.line("out = self.ascc(" + attr("sym_convs", "half_kernel") + ", " + num(2 * ascc.radius()) + ", torch.relu(" +
           trunk_out + "), p0, nb_ascc)");
  } else {
    w.line("# 7.-8. A plain CConv from all points onto the fluid particles (output: cconv).");
    w.line("nb_out = " + w.conv_neighbors("out_conv", "p0", "x_star"));
    w.line("out = " + w.conv("out_conv", "torch.relu(" + trunk_out + ")", "p0", "x_star", "nb_out"));
  }
  w.line("corrections = self.to3(out) * torch.tensor(" + floats(o.out_scale) +
         ", dtype=pos.dtype, device=pos.device).view(1, 3)");
  w.line("x_new = x_star + corrections[:n]");
  w.line("# Back to the caller's frame (R is orthogonal) and dimension.");
  w.line("x_out = torch.mm(x_new, R)");
  w.line("return x_out[:, :" + d + "].to(in_dtype), ((x_out - self.to3(pos)) / " + num(o.dt) + ")[:, :" + d +
         "].to(in_dtype)");
}

// [..., dim] -> [..., 3]; the windows and the transposed lists of modules/neighbors.cpp; the rotation of
// models/dmcf.cpp.
const char* const kHelpers = R"(
def to3(self, t: Tensor) -> Tensor:
    # [..., dim] -> [..., 3] with zeros for the missing axes
    if t.size(-1) == 3:
        return t
    shape = t.size()
    shape[-1] = 3 - t.size(-1)
    return torch.cat([t, torch.zeros(shape, dtype=t.dtype, device=t.device)], -1)

def gravity_rotation(self, gravity3: Tensor) -> Tensor:
    # The rotation R that maps gravity's direction onto (0, -1, 0), applied as x R^T (Rodrigues; computed in
    # float64): -I when gravity points along +y, I for zero gravity.
    g = gravity3.to(torch.float64)
    norm = float(g.norm())
    if norm == 0.0:
        return torch.eye(3, dtype=gravity3.dtype, device=gravity3.device)
    a = g / norm
    b = torch.tensor([0.0, -1.0, 0.0], dtype=torch.float64, device=gravity3.device)
    c = float(torch.dot(a, b))
    if c < -1.0 + 1e-12:
        return -torch.eye(3, dtype=gravity3.dtype, device=gravity3.device)
    v = torch.cross(a, b, 0)
    vx = float(v[0])
    vy = float(v[1])
    vz = float(v[2])
    k = torch.tensor([[0.0, -vz, vy], [vz, 0.0, -vx], [-vy, vx, 0.0]], dtype=torch.float64, device=gravity3.device)
    eye = torch.eye(3, dtype=torch.float64, device=gravity3.device)
    return (eye + k + torch.mm(k, k) / (1.0 + c)).to(gravity3.dtype)

def neighbors(self, points: Tensor, queries: Tensor, radius: float, window: str,
              ignore_query_points: bool) -> Tuple[Tensor, Tensor, Tensor]:
    # (index, row_splits, importance): the neighbours of each query among points within radius, with the
    # window values of the squared distances ("none": no importances)
    index, row_splits, d2 = dmcf.radius_search(points, queries, radius, ignore_query_points, window != "none")
    return self.windowed(index, row_splits, d2, radius, window)

def windowed(self, index: Tensor, row_splits: Tensor, d2: Tensor, radius: float,
             window: str) -> Tuple[Tensor, Tensor, Tensor]:
    # a list with the window values of its squared distances
    if window == "none":
        return index, row_splits, torch.empty([0], dtype=d2.dtype, device=d2.device)
    q = d2 / (radius * radius)
    if window == "poly6":
        return index, row_splits, torch.clamp(torch.pow(1 - q, 3), 0, 1)
    return index, row_splits, 1 - 2 * torch.sqrt(q) + q

def without_coincident(self, index: Tensor, row_splits: Tensor, d2: Tensor, radius: float,
                       window: str) -> Tuple[Tensor, Tensor, Tensor]:
    # the list of points -> points without its edges of zero distance (ignore_query_points), from the list
    # with them (modules/neighbors.cpp)
    keep = d2 != 0
    kept_before = torch.cat([torch.zeros([1], dtype=row_splits.dtype, device=row_splits.device), torch.cumsum(keep, 0)])
    return self.windowed(index.masked_select(keep), kept_before.index_select(0, row_splits), d2.masked_select(keep),
                         radius, window)

def parts_kernel(self, a: Tensor, b: Tensor) -> Tensor:
    # forward_parts (modules/continuous_conv.cpp): a's kernel top left, b's bottom right
    za = torch.zeros([a.size(0), a.size(1), a.size(2), a.size(3), b.size(4)], dtype=a.dtype, device=a.device)
    zb = torch.zeros([b.size(0), b.size(1), b.size(2), b.size(3), a.size(4)], dtype=a.dtype, device=a.device)
    return torch.cat([torch.cat([a, za], 4), torch.cat([zb, b], 4)], 3)

def parts_features(self, fa: Tensor, fb: Tensor) -> Tensor:
    # a's features in the first channels of its rows, b's in the last of theirs
    za = torch.zeros([fa.size(0), fb.size(1)], dtype=fa.dtype, device=fa.device)
    zb = torch.zeros([fb.size(0), fa.size(1)], dtype=fb.dtype, device=fb.device)
    return torch.cat([torch.cat([fa, za], 1), torch.cat([zb, fb], 1)], 0)

def reversed_neighbors(self, nb: Tuple[Tensor, Tensor, Tensor], points: Tensor, queries: Tensor,
                       radius: float) -> Tuple[Tensor, Tensor, Tensor]:
    # self.neighbors(points, queries, radius, "poly6", False) from nb, the lists of the opposite direction:
    # on the CPU its edges regrouped (transpose_neighbors has no GPU kernel), elsewhere a second search
    if queries.device.type == "cpu":
        index, row_splits, edge_of = dmcf.transpose_neighbors(nb[0], nb[1], queries.size(0))
        return index, row_splits, nb[2].index_select(0, edge_of)
    return self.neighbors(points, queries, radius, "poly6", False)
)";

// query_points: particles, as models/dmcf.cpp particle_query_points computes them.
const char* const kParticleQueryPoints = R"(
def particle_query_points(self, points: Tensor, voxel_size: List[float], stride: int) -> Tensor:
    # the point of lowest index per occupied cell of the voxel lattice of `stride`, in index order
    if points.size(0) == 0:
        return points
    divisor: List[float] = []
    gridded: List[float] = []
    for v in voxel_size:
        divisor.append(v * float(stride) if v > 0 else 1.0)
        gridded.append(1.0 if v > 0 else 0.0)
    cell = torch.tensor(divisor, dtype=points.dtype, device=points.device)
    keys = (torch.floor((points - points.mean(0)) / cell) *
            torch.tensor(gridded, dtype=points.dtype, device=points.device)).long()
    cells, inverse, counts = torch.unique_dim(keys, 0, True, True, True)
    by_cell = torch.sort(inverse, stable=True, dim=0, descending=False)[1]
    first = by_cell.index_select(0, torch.cumsum(counts, 0) - counts)
    return points.index_select(0, torch.sort(first)[0])
)";

}  // namespace

std::string dmcf_torchscript_source(const DmcfImpl& model) {
  ForwardWriter w(model);
  write_inputs(w, model.options);
  write_output(w, model, write_trunk(w, model.options));
  const ConvCall& c = w.conv_call();

  std::string src = kHelpers;
  if (model.options.query_points == DmcfOptions::QueryPoints::Particles) src += kParticleQueryPoints;
  const std::string options = boolean(c.align_corners) + ", " + quoted(c.coordinate_mapping) + ", " +
                              boolean(c.normalize) + ", " + quoted(c.interpolation);
  src += R"(
def cconv(self, kernel: Tensor, extent: float, features: Tensor, inp_positions: Tensor, out_positions: Tensor,
          neighbors: Tuple[Tensor, Tensor, Tensor], corners: Tuple[Optional[Tensor], Optional[Tensor]]) -> Tensor:
    # one continuous convolution without its bias (modules/continuous_conv.cpp)
    index, row_splits, importance = neighbors
    extents = torch.full([1, 1], extent, dtype=kernel.dtype, device=kernel.device)
    offset = torch.zeros([3], dtype=kernel.dtype, device=kernel.device)
    no_importance = torch.empty([0], dtype=kernel.dtype, device=kernel.device)
    return dmcf.cconv(kernel, out_positions, extents, offset, inp_positions, features, no_importance, index,
                      importance, row_splits, )" +
         options + R"(, corners[0], corners[1])

def corners(self, kernel: Tensor, extent: float, inp_positions: Tensor, out_positions: Tensor,
            neighbors: Tuple[Tensor, Tensor, Tensor]) -> Tuple[Optional[Tensor], Optional[Tensor]]:
    # the interpolation corners of a list that several layers read, computed once (on the CPU; a GPU
    # convolution computes its own)
    if out_positions.device.type != "cpu":
        return None, None
    index, row_splits, importance = neighbors
    extents = torch.full([1, 1], extent, dtype=kernel.dtype, device=kernel.device)
    offset = torch.zeros([3], dtype=kernel.dtype, device=kernel.device)
    no_importance = torch.empty([0], dtype=kernel.dtype, device=kernel.device)
    cells, weights = dmcf.conv_corners([kernel.size(0), kernel.size(1), kernel.size(2)], out_positions, extents,
                                       offset, inp_positions, no_importance, index, importance, row_splits, )" +
         options + R"()
    return cells, weights
)";
  if (model.options.output == DmcfOptions::Output::Ascc) {
    const auto& ascc = layer<AntisymmetricConvImpl>(model, "sym_convs").options;
    src += R"(
def ascc(self, half_kernel: Tensor, extent: float, features: Tensor, positions: Tensor,
         neighbors: Tuple[Tensor, Tensor, Tensor]) -> Tensor:
    # the antisymmetric convolution with the full kernel concat(-flip_zyx(half), half) along y
    index, row_splits, importance = neighbors
    kernel = torch.cat([-torch.flip(half_kernel, [0, 1, 2]), half_kernel], 1)
    extents = torch.full([1, 1], extent, dtype=kernel.dtype, device=kernel.device)
    return dmcf.ascc(kernel, positions, extents, features, index, importance, row_splits, )" +
           boolean(ascc.align_corners()) + ", " + quoted(ascc.coordinate_mapping()) + ", " +
           quoted(ascc.interpolation()) + ")\n";
  }
  src += R"(
def forward(self, pos: Tensor, vel: Tensor, box: Tensor, box_normals: Tensor,
            gravity: Tensor) -> Tuple[Tensor, Tensor]:
    # One DMCF step (models/dmcf.cpp DmcfImpl::forward): positions and velocities of the next frame.
)";
  return src + w.body();
}

}  // namespace dmcf
