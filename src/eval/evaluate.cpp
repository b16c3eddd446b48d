#include "eval/evaluate.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>

#include "data/dataset.h"
#include "metrics/metrics.h"
#include "models/advection.h"
#include "output/output.h"
#include "output/text.h"
#include "render/render.h"

namespace fs = std::filesystem;

namespace dmcf::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
enum Metric { kMeanDistance, kMse, kEmd, kSinkhorn, kChamfer, kVelKl, kMaxDensity, kMomentum, kEkin, kMetrics };

bool evaluated_frame(int64_t f, int64_t every, int64_t frames) { return f % every == 0 || f == frames - 1; }

// Gathers rows `index` of an [n, dim] frame.
std::vector<float> gather(metrics::Points p, const std::vector<int64_t>& index) {
  std::vector<float> out;
  out.reserve(index.size() * std::size_t(p.dim));
  for (int64_t i : index) out.insert(out.end(), p.data + i * p.dim, p.data + (i + 1) * p.dim);
  return out;
}

double mean_of(const std::vector<double>& v, std::size_t from) {
  double sum = 0;
  int64_t n = 0;
  for (std::size_t f = from; f < v.size(); ++f)
    if (!std::isnan(v[f])) sum += v[f], ++n;
  return n ? sum / double(n) : kNaN;
}

std::string format_value(double v) {
  if (std::isnan(v)) return "n/a";
  char s[32];
  std::snprintf(s, sizeof s, "%.4g", v);
  return s;
}

std::string csv_value(double v) {
  if (std::isnan(v)) return "";
  char s[32];
  std::snprintf(s, sizeof s, "%.9g", v);
  return s;
}

// Values at evaluated frames joined by straight lines (for the plots of the subsampled metrics).
std::vector<double> interpolate_gaps(std::vector<double> v) {
  int64_t last = -1;
  for (int64_t f = 0; f < int64_t(v.size()); ++f) {
    if (std::isnan(v[std::size_t(f)])) continue;
    for (int64_t g = last + 1; last >= 0 && g < f; ++g)
      v[std::size_t(g)] = v[std::size_t(last)] + (v[std::size_t(f)] - v[std::size_t(last)]) * double(g - last) / double(f - last);
    last = f;
  }
  return v;
}

struct ModelRun {
  std::string label, file;
  ModelPtr model;
  std::vector<std::string> groups;
  std::vector<FrameMetrics> frames;
  double rollout_s = 0, metrics_s = 0;
  int64_t predicted_frames = 0;
};

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

void write_csv(const fs::path& p, const std::vector<ModelRun>& runs) {
  std::string s = "model,trajectory,frame";
  for (const auto& m : metric_names()) s += "," + m;
  s += "\n";
  for (const auto& run : runs)
    for (std::size_t k = 0; k < run.frames.size(); ++k) {
      const auto& v = run.frames[k].values;
      for (std::size_t f = 0; f < v[0].size(); ++f) {
        s += run.label + "," + run.groups[k] + "," + std::to_string(f);
        for (int m = 0; m < kMetrics; ++m) s += "," + csv_value(v[std::size_t(m)][f]);
        s += "\n";
      }
    }
  output::write_text(p, s);
}

void write_plots(const fs::path& p, const std::vector<ModelRun>& runs) {
  std::vector<render::MetricPlot> plots;
  for (int m = 0; m < kMetrics; ++m) {
    render::MetricPlot plot{metric_names()[std::size_t(m)], {}};
    for (const auto& run : runs) {
      std::size_t frames = 0;
      for (const auto& fm : run.frames) frames = std::max(frames, fm.values[0].size());
      std::vector<double> sum(frames, 0), count(frames, 0), mean(frames, kNaN);
      for (const auto& fm : run.frames)
        for (std::size_t f = 0; f < fm.values[std::size_t(m)].size(); ++f)
          if (!std::isnan(fm.values[std::size_t(m)][f])) sum[f] += fm.values[std::size_t(m)][f], ++count[f];
      for (std::size_t f = 0; f < frames; ++f)
        if (count[f]) mean[f] = sum[f] / count[f];
      plot.curves.push_back({run.label, m == kEmd || m == kSinkhorn ? interpolate_gaps(mean) : mean});
    }
    plots.push_back(std::move(plot));
  }
  render::write_metric_plots(plots, p.string());
}

}  // namespace

const std::vector<std::string>& metric_names() {
  static const std::vector<std::string> names = {"mean_distance", "mse",     "emd",
                                                 "sinkhorn",      "chamfer", "vel_kl",
                                                 "max_density_error", "momentum_drift", "ekin_error"};
  return names;
}

FrameMetrics frame_metrics(const Rollout& r, double dt, const MetricOptions& o) {
  if (!r.ground_truth.defined())
    throw std::invalid_argument("trajectory " + r.group + ": no ground truth for the rollout's frames (the data ends sooner)");
  const at::Tensor rows = at::nonzero(r.fluid).flatten();
  const at::Tensor P = r.position.index_select(1, rows).to(at::kFloat).contiguous();
  const at::Tensor G = r.ground_truth.index_select(1, rows).to(at::kFloat).contiguous();
  const at::Tensor B = r.boundary.to(at::kFloat).contiguous();
  const int64_t T = P.size(0), n = P.size(1);
  const int dim = int(P.size(2));
  const metrics::Trajectory pred{P.data_ptr<float>(), T, n, dim}, gt{G.data_ptr<float>(), T, n, dim};
  const metrics::Points boundary{B.data_ptr<float>(), B.size(0), dim};

  FrameMetrics m;
  m.values.assign(kMetrics, std::vector<double>(std::size_t(T), kNaN));
  const at::Tensor finite = at::isfinite(P).flatten(1).all(1);
  int64_t frames = T;  // the finite prefix
  for (int64_t f = 0; f < T; ++f)
    if (!finite[f].item<bool>()) {
      frames = f;
      m.first_non_finite = f;
      break;
    }

  // Sinkhorn on at most sinkhorn_particles fluid particles, the same ones in every frame of both sets.
  std::vector<int64_t> subset(static_cast<std::size_t>(n));
  std::iota(subset.begin(), subset.end(), int64_t(0));
  if (n > o.sinkhorn_particles) {
    std::mt19937_64 rng(o.seed + 0x5851F42D4C957F2Dull);
    std::shuffle(subset.begin(), subset.end(), rng);
    subset.resize(std::size_t(o.sinkhorn_particles));
    std::sort(subset.begin(), subset.end());
  }
  const at::Tensor VP = (P.slice(0, 1) - P.slice(0, 0, T - 1)).div(dt).contiguous();
  const at::Tensor VG = (G.slice(0, 1) - G.slice(0, 0, T - 1)).div(dt).contiguous();
  const metrics::Trajectory vpred{VP.data_ptr<float>(), T - 1, n, dim}, vgt{VG.data_ptr<float>(), T - 1, n, dim};

  // Frame after frame, each metric parallel inside. (Frames in parallel, the metrics then serial inside, took
  // 5.7 against 5.4 s of metrics on 2 cores for two test drops of 445 and 946 particles, 120 frames.)
  auto& v = m.values;
  for (int64_t f = 0; f < frames; ++f) {
    const std::size_t i = std::size_t(f);
    const metrics::Points p = pred.frame(f), g = gt.frame(f);
    v[kMeanDistance][i] = metrics::mean_distance(p, g);
    v[kMse][i] = metrics::mse(p, g);
    if (evaluated_frame(f, o.emd_every, T)) {
      const auto e = metrics::emd(p, g);
      v[kEmd][i] = e.value;
      m.emd_exact = m.emd_exact && e.exact;
    }
    if (evaluated_frame(f, o.sinkhorn_every, T)) {
      const auto ps = gather(p, subset), gs = gather(g, subset);
      const int64_t k = int64_t(subset.size());
      v[kSinkhorn][i] = metrics::sinkhorn({ps.data(), k, dim}, {gs.data(), k, dim});
    }
    v[kChamfer][i] = metrics::chamfer(p, g).value;
    if (f >= 1) v[kVelKl][i] = metrics::vel_kl(vpred.frame(f - 1), vgt.frame(f - 1));
    v[kMaxDensity][i] = metrics::max_density_error(p, g, boundary, o.r0);
  }
  if (frames >= 3) {
    const at::Tensor gd = r.gravity.to(at::kDouble).contiguous();
    const std::vector<double> gravity(gd.data_ptr<double>(), gd.data_ptr<double>() + gd.numel());
    const auto drift = metrics::momentum_drift({pred.data, frames, n, dim}, dt, gravity);
    for (std::size_t k = 0; k < drift.size(); ++k) v[kMomentum][k + 2] = drift[k];
  }
  if (frames >= 2) {
    const auto e = metrics::ekin_error({pred.data, frames, n, dim}, {gt.data, frames, n, dim}, dt);
    for (std::size_t k = 0; k < e.size(); ++k) v[kEkin][k + 1] = e[k];
  }
  return m;
}

std::vector<double> trajectory_means(const FrameMetrics& m) {
  std::vector<double> out;
  for (const auto& v : m.values) out.push_back(m.first_non_finite >= 0 ? kNaN : mean_of(v, 1));
  return out;
}

namespace {

void check_evaluate_options(const EvaluateOptions& o) {
  if (o.models.empty() && !o.advection) throw std::invalid_argument("--model: at least one model (or --baseline advection)");
  if (!o.labels.empty() && o.labels.size() != o.models.size())
    throw std::invalid_argument("--label: expected one per --model (" + std::to_string(o.models.size()) + "), got " +
                                std::to_string(o.labels.size()));
  if (o.metrics.emd_every < 1 || o.metrics.sinkhorn_every < 1 || o.metrics.sinkhorn_particles < 1)
    throw std::invalid_argument("--emd-every, --sinkhorn-every and --sinkhorn-particles must be >= 1");
}

// The models of --model (loaded into `named`), each with its label, checked to name distinct directories.
std::vector<ModelRun> model_runs(const EvaluateOptions& o, std::vector<NamedModel>& named) {
  std::vector<ModelRun> runs;
  for (std::size_t k = 0; k < o.models.size(); ++k) {
    named.push_back(load_any_model(o.models[k], o.rollout.device));
    const NamedModel& nm = named.back();
    runs.push_back({o.labels.empty() ? default_label(nm.path) : o.labels[k], nm.file, nm.model, {}, {}, 0, 0, 0});
  }
  std::set<std::string> seen;
  for (const auto& run : runs) {
    if (run.label.empty() || run.label.find('/') != std::string::npos || run.label[0] == '.')
      throw std::invalid_argument("--label: '" + run.label + "' cannot name a directory (OUT/<label>/rollout.h5)");
    if (!seen.insert(run.label).second || (o.advection && run.label == "advection"))
      throw std::invalid_argument("--label: two models are labelled '" + run.label + "' (give distinct --label names)");
  }
  return runs;
}

// Scenes as each model's dimension reads them, read once per dimension; the first model of that dimension stands
// in for a time step and gravity the data lacks.
class ScenesByDim {
 public:
  ScenesByDim(const EvaluateOptions& o, const std::vector<NamedModel>& named) : o_(o), named_(named) {}
  const std::vector<scene::Scene>& get(int dim) {
    auto it = scenes_.find(dim);
    if (it == scenes_.end()) {
      const auto first =
          std::find_if(named_.begin(), named_.end(), [&](const auto& m) { return m.model->dim() == dim; });
      scene::SceneOptions so;
      if (first != named_.end()) so = scene_options(*first, o_.rollout);
      so.dim = dim;
      so.replace_dt = o_.rollout.dt;
      it = scenes_.emplace(dim, load_scenes(o_.data, o_.split, so)).first;
    }
    return it->second;
  }

 private:
  const EvaluateOptions& o_;
  const std::vector<NamedModel>& named_;
  std::map<int, std::vector<scene::Scene>> scenes_;
};

// The rollout options checked against the scenes, and ground truth for every frame the metrics compare.
void check_ground_truth(const ModelRun& run, const std::vector<scene::Scene>& ss, const RolloutOptions& ro) {
  check_options(ro, ss);
  check_scenes(*run.model, run.file, ss);
  for (std::size_t k = 0; k < ss.size(); ++k) {
    const auto& s = ss[k];
    const int64_t t0 = start_frame(s, run.model->input_frames());
    if (ro.steps > 0 && t0 + ro.steps > s.frames() - 1 &&
        (ro.trajectories.empty() || std::count(ro.trajectories.begin(), ro.trajectories.end(), int64_t(k))))
      throw std::invalid_argument("--steps " + std::to_string(ro.steps) + ": " + s.name + " has ground truth for " +
                                  std::to_string(s.frames() - 1 - t0) + " steps from frame " + std::to_string(t0) +
                                  " (evaluation needs ground truth for every frame)");
  }
}

// Rolls one model out into DIR/<label>/rollout.h5 and scores every trajectory.
void roll_out_and_score(ModelRun& run, const std::vector<scene::Scene>& ss, const RolloutOptions& ro,
                        const MetricOptions& mo, const fs::path& dir) {
  auto start = std::chrono::steady_clock::now();
  const auto rolls = rollout(*run.model, ss, ro, run.label);
  run.rollout_s = seconds_since(start);
  fs::create_directories(dir / run.label);
  write_rollout_file((dir / run.label / "rollout.h5").string(), rolls, ss[0].dt, ss[0].dim, run.file);
  start = std::chrono::steady_clock::now();
  for (const auto& r : rolls) {
    run.groups.push_back(r.group);
    run.frames.push_back(frame_metrics(r, ss[0].dt, mo));
    run.predicted_frames += r.position.size(0) - 1;
  }
  run.metrics_s = seconds_since(start);
  std::fprintf(stderr, "%s: %lld frames rolled out in %.2f s, metrics in %.2f s\n", run.label.c_str(),
               static_cast<long long>(run.predicted_frames), run.rollout_s, run.metrics_s);
}

// Per model: the mean of each metric per trajectory and overall, as JSON and as a markdown table row.
struct Summary {
  nlohmann::json models = nlohmann::json::object(), timing = nlohmann::json::object();
  std::string markdown;
  bool emd_exact = true;
};

Summary summarize(const std::vector<ModelRun>& runs) {
  Summary out;
  out.markdown = "| model |";
  for (const auto& name : metric_names()) out.markdown += " " + name + " |";
  out.markdown += "\n|---|";
  for (std::size_t k = 0; k < metric_names().size(); ++k) out.markdown += "---|";
  out.markdown += "\n";
  for (const auto& run : runs) {
    nlohmann::json entry = nlohmann::json::object(), per = nlohmann::json::object();
    std::vector<std::vector<double>> means;
    for (std::size_t k = 0; k < run.frames.size(); ++k) {
      means.push_back(trajectory_means(run.frames[k]));
      nlohmann::json t = nlohmann::json::object();
      for (int m = 0; m < kMetrics; ++m) t[metric_names()[std::size_t(m)]] = means.back()[std::size_t(m)];
      if (run.frames[k].first_non_finite >= 0) t["diverged_at_frame"] = run.frames[k].first_non_finite;
      per[run.groups[k]] = t;
      out.emd_exact = out.emd_exact && run.frames[k].emd_exact;
    }
    out.markdown += "| " + run.label + " |";
    for (int m = 0; m < kMetrics; ++m) {
      // Overall: the mean over trajectories (NaN when any diverged).
      double sum = 0;
      for (const auto& t : means) sum += t[std::size_t(m)];
      const double overall = means.empty() ? kNaN : sum / double(means.size());
      entry[metric_names()[std::size_t(m)]] = overall;
      out.markdown += " " + format_value(overall) + " |";
    }
    out.markdown += "\n";
    entry["trajectories"] = per;
    out.models[run.label] = entry;
    out.timing[run.label] = {
        {"rollout_s", run.rollout_s},
        {"metrics_s", run.metrics_s},
        {"frames", run.predicted_frames},
        {"rollout_ms_per_frame", run.predicted_frames ? 1e3 * run.rollout_s / double(run.predicted_frames) : kNaN}};
  }
  return out;
}

// results.json's "evaluation": what was compared and how.
nlohmann::json method_json(const EvaluateOptions& o, const MetricOptions& mo, const RolloutOptions& ro,
                           const std::string& split, std::size_t trajectories, bool emd_exact, double dt) {
  return {{"data", o.data},
          {"split", split},
          {"trajectories", trajectories},
          {"averages", "per trajectory: mean over the predicted frames 1..T-1 (frame 0 is the ground truth); overall: "
                       "mean over trajectories; null where a prediction became non-finite"},
          {"emd", {{"exact", emd_exact},
                   {"method", emd_exact ? "exact assignment on every evaluated frame"
                                        : "block approximation for frames with more than 2500 fluid particles "
                                          "(src/metrics/metrics.h states its error), exact below"},
                   {"every", mo.emd_every}}},
          {"sinkhorn", {{"every", mo.sinkhorn_every},
                        {"frames", "every K-th frame and the last"},
                        {"max_particles", mo.sinkhorn_particles},
                        {"particles", "all fluid particles, or that many chosen at random (the same in prediction and "
                                      "ground truth)"}}},
          {"max_density_r0", mo.r0},
          {"momentum_drift", "|sum_i dv_i - n g dt| / n per step of the prediction, unit masses, from frame 2"},
          {"noise_percent", ro.noise_percent},
          {"noise_std", ro.noise_percent / 100 * ro.particle_radius},
          {"subsample", ro.subsample},
          {"dt", dt}};
}

}  // namespace

void evaluate(const EvaluateOptions& o) {
  check_evaluate_options(o);
  output::check_target(o.out, o.overwrite);
  std::vector<NamedModel> named;
  std::vector<ModelRun> runs = model_runs(o, named);
  ScenesByDim scenes(o, named);
  MetricOptions mo = o.metrics;
  if (!(mo.r0 > 0)) mo.r0 = runs.empty() ? data::open_dataset(o.data).metadata.connectivity_radius : runs[0].model->radius();
  if (!(mo.r0 > 0))
    throw std::invalid_argument(o.data + ": no connectivity radius in the metadata for the density metric (give a --model)");
  if (o.advection) {
    const auto& s = scenes.get(runs.empty() ? 0 : runs[0].model->dim());
    runs.push_back({"advection", "advection", make_advection_model(s[0].dim, s[0].dt, mo.r0), {}, {}, 0, 0, 0});
  }
  RolloutOptions ro = o.rollout;
  if (!(ro.particle_radius > 0)) ro.particle_radius = mo.r0 / 2;  // the same noise for every model
  for (const auto& run : runs) check_ground_truth(run, scenes.get(run.model->dim()), ro);

  output::write_directory(o.out, [&](const fs::path& tmp) {
    for (auto& run : runs) roll_out_and_score(run, scenes.get(run.model->dim()), ro, mo, tmp);
    const Summary summary = summarize(runs);
    const auto& s0 = scenes.get(runs[0].model->dim());
    const std::string split = s0[0].name.substr(0, s0[0].name.rfind('/'));  // scenes are named "split/00003"
    const nlohmann::json results = {{"models", summary.models},
                                    {"evaluation", method_json(o, mo, ro, split, runs[0].frames.size(),
                                                               summary.emd_exact, s0[0].dt)},
                                    {"timing", summary.timing}};
    output::write_text(tmp / "results.json", results.dump(2) + "\n");
    char note[512];
    std::snprintf(note, sizeof note,
                  "\n%s, split %s, %zu trajectories. Per trajectory the mean over the predicted frames, then over "
                  "trajectories. EMD %s; Sinkhorn every %lld-th frame (and the last) on at most %lld particles; "
                  "max density with r0 = %g.\n",
                  o.data.c_str(), split.c_str(), runs[0].frames.size(), summary.emd_exact ? "exact" : "partly approximate",
                  static_cast<long long>(mo.sinkhorn_every), static_cast<long long>(mo.sinkhorn_particles), mo.r0);
    output::write_text(tmp / "results.md", summary.markdown + note);
    write_csv(tmp / "metrics.csv", runs);
    write_plots(tmp / "metrics.png", runs);
  });
}

}  // namespace dmcf::eval
