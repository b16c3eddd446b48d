// Pictures of rollouts and metrics: `dmcf render` draws a rollout.h5 trajectory (prediction beside ground
// truth, particles coloured by speed) as an animated GIF or MP4 or one PNG frame; the evaluation draws its metric
// curves with write_metric_plots. Both write atomically (a temp file renamed into place). No torch here.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace dmcf::render {

// ---- Rollouts ----------------------------------------------------------------------------------------------

struct RenderOptions {
  std::string rollout_path;    // rollout.h5 as `dmcf rollout` writes it
  std::size_t trajectory = 0;  // group "%05d"
  std::string out_path;        // *.gif (animation, loops), *.mp4 (H.264 video) or *.png (one frame)
  int width = 640, height = 320;
  double fps = 0;        // animation frame rate; 0 = real time (1 / (dt * stride)), clamped to [1, 50]
  int every = 1;         // draw every K-th frame
  int max_frames = 200;  // animation cap: the stride grows so that at most this many frames are drawn
  long frame = -1;       // PNG: the frame to draw; -1 = the last
  double speed_max = 0;  // top of the colour scale; 0 = the largest fluid speed (see render_rollout)
  double radius = 0;     // particle radius in world units; 0 = half the median nearest-neighbour spacing
  bool progress = false; // a progress line on stderr (only drawn when stderr is a terminal)
};

// Where a world point lands: panel p (0 = prediction, 1 = ground truth) maps (x, y) to pixel coordinates
// (pixel centres at +0.5; y up in the world, down in the image).
struct Layout {
  int panels = 1;
  std::array<std::array<double, 4>, 2> plot{};  // per panel: x0, y0, x1, y1 of the drawing area in pixels
  double world_x = 0, world_y = 0;               // the world point at the centre of each drawing area
  double scale = 1;                               // pixels per world unit (equal aspect)
  std::array<double, 2> to_pixel(int panel, double x, double y) const;
};

struct RenderResult {
  std::vector<std::size_t> frames;  // the rollout frames drawn, in order
  double speed_max = 0;             // the colour scale used: speed / speed_max -> speed_colour
  double radius_px = 0;             // particle radius in pixels
  Layout layout;
};

// Draws trajectory `trajectory` of the rollout. Speed of particle i at frame t: |x_t - x_{t-1}| / dt (frame 0
// uses frame 1's displacement), computed from consecutive frames even when frames are skipped. The colour scale
// runs from 0 to the largest fluid speed of the drawn ground-truth frames (of the prediction when there is no
// ground truth), so a diverging prediction saturates instead of washing out the reference. Bounds: the boundary
// and all frames of the ground truth (of the prediction when there is none), plus a 4% margin, fixed for the
// animation: predicted particles outside them are clipped, so a model that throws fluid out of the scene does
// not shrink the scene to a corner. 3D: orthographic
// projection onto x-y (y up), particles drawn back to front by z (the viewer on the +z side), boundary samples
// as small dots behind all particles so that walls never hide the fluid. Non-finite points are skipped.
// Throws std::runtime_error naming the file/option, what was expected and what was found; leaves no output.
RenderResult render_rollout(const RenderOptions& options);

// The frames an animation shows for T frames: 0, s, 2s, ... and the last, s = max(every, ceil((T-1)/(max_frames-1))),
// so at most max_frames (>= 1; 1 gives the last frame only).
std::vector<std::size_t> select_frames(std::size_t frames, int every, int max_frames);

// ---- Colours -----------------------------------------------------------------------------------------------

struct Rgb {
  double r, g, b;  // 0..1
};

// A viridis-like perceptual map (dark violet -> blue -> green -> yellow); `fraction` is clamped to [0, 1].
Rgb speed_colour(double fraction);
// Boundary samples and non-fluid (kinematic/static) particles.
inline constexpr Rgb kBoundaryGrey{0.6, 0.6, 0.6};
inline constexpr Rgb kKinematicGrey{0.4, 0.4, 0.4};

// ---- Metric plots ------------------------------------------------------------------------------------------

struct Curve {
  std::string label;           // the model; one colour per distinct label across all plots
  std::vector<double> values;  // one value per frame; non-finite values leave a gap
};
struct MetricPlot {
  std::string metric;
  std::vector<Curve> curves;
};

// A PNG with a grid of line plots, one per metric (title = metric, x = frame, y with tick labels, log scale
// when all values are positive and span more than 3 decades) under one legend. Size: metric_plot_size.
// Throws std::runtime_error on an empty list or an unwritable path; leaves no partial output.
void write_metric_plots(const std::vector<MetricPlot>& plots, const std::string& png_path);

// The PNG's size for n plots: min(n, 3) columns x ceil(n / 3) rows of 360 x 240 cells under a 28 px legend.
std::array<int, 2> metric_plot_size(std::size_t n_plots);

}  // namespace dmcf::render
