#include "map/rasterizer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "core/error.h"

namespace dkvins::map {

std::string RasterOptions::Check() const {
  if (tile_size < 1) return "tile_size must be >= 1";
  if (!(near_plane > 0)) return "near_plane must be > 0";
  if (!(dilation >= 0)) return "dilation must be >= 0";
  if (!(min_alpha > 0 && min_alpha < max_alpha && max_alpha < 1)) return "need 0 < min_alpha < max_alpha < 1";
  if (!(min_transmittance > 0 && min_transmittance < 1)) return "min_transmittance must be in (0, 1)";
  if (threads < 1) return "threads must be >= 1";
  return "";
}

namespace {

struct TileGrid {
  int nx, ny, size;
  int count() const { return nx * ny; }
};

TileGrid Grid(const View& view, const RasterOptions& o) {
  return {(view.width() + o.tile_size - 1) / o.tile_size, (view.height() + o.tile_size - 1) / o.tile_size,
          o.tile_size};
}

// Runs job(tile) for every tile on o.threads threads (tiles handed out by an atomic counter).
template <typename Job>
void ForEachTile(int tiles, int threads, const Job& job) {
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int t = next++; t < tiles; t = next++) job(t);
  };
  const int n = std::min(threads, tiles);
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

// Runs job(begin, end) over [0, n) in `threads` contiguous chunks (each index written by one job).
template <typename Job>
void ParallelRange(size_t n, int threads, const Job& job) {
  const size_t chunks = std::max<size_t>(1, std::min<size_t>(threads, n / 256 + 1));
  std::vector<std::thread> pool;
  for (size_t c = 1; c < chunks; ++c) pool.emplace_back([&, c] { job(n * c / chunks, n * (c + 1) / chunks); });
  job(0, n / chunks);
  for (auto& th : pool) th.join();
}

// A tile's splats in blending order, with the fields the pixel loops read copied contiguously
// (the splat array itself is too large to stay in cache).
struct TileSplat {
  double u, v, ca, cb, cc, opacity;  // mean pixel, conic (a, b, c), opacity
  double colour[3];
  int entry;
  double x0, x1, y0, y1;
  double min_power;  // below this exponent alpha < min_alpha: skipped without evaluating exp
};

std::vector<TileSplat> TileSplats(const GaussianSet& set, const RenderResult& r, int b, int e, double min_alpha) {
  std::vector<TileSplat> out;
  out.reserve(e - b);
  for (int k = b; k < e; ++k) {
    const Splat2D& s = r.splats[r.list[k]];
    TileSplat t{s.uv.x(), s.uv.y(), s.conic[0], s.conic[1], s.conic[2], s.opacity, {0, 0, 0}, k,
                s.uv.x() - s.radius, s.uv.x() + s.radius, s.uv.y() - s.radius, s.uv.y() + s.radius,
                std::log(min_alpha / s.opacity) - 1e-9};
    for (int c = 0; c < set.channels; ++c) t.colour[c] = s.colour[c];  // this view's (SH)
    out.push_back(t);
  }
  return out;
}

// Gaussian falloff of splat s at pixel (x, y): the exponent -0.5 d^T conic d.
inline double Power(const TileSplat& s, double x, double y, double* dx, double* dy) {
  *dx = x - s.u;
  *dy = y - s.v;
  return -0.5 * (s.ca * *dx * *dx + s.cc * *dy * *dy) - s.cb * *dx * *dy;
}

// Pixel columns [*a, *b] of [xb, xe) inside s's support box (x0 <= x <= x1).
inline bool SpanInRow(const TileSplat& s, int xb, int xe, int* a, int* b) {
  *a = static_cast<int>(std::max<double>(xb, std::ceil(s.x0)));
  *b = static_cast<int>(std::min<double>(xe - 1, std::floor(s.x1)));
  return *a <= *b;
}

// Per row y0 + j of a tile (j < rows->size()): the indices into `splats` of those whose support
// box covers that row, in blending order; one pass over the tile's splats for all its rows.
void RowLists(const std::vector<TileSplat>& splats, int y0, int ye, std::vector<std::vector<int>>* rows) {
  for (auto& r : *rows) r.clear();
  for (int i = 0; i < static_cast<int>(splats.size()); ++i) {
    const int a = static_cast<int>(std::max<double>(y0, std::ceil(splats[i].y0)));
    const int b = static_cast<int>(std::min<double>(ye - 1, std::floor(splats[i].y1)));
    for (int y = a; y <= b; ++y) (*rows)[y - y0].push_back(i);
  }
}

void BuildTileLists(const std::vector<Splat2D>& splats, const TileGrid& grid, RenderResult* r) {
  std::vector<int> count(grid.count() + 1, 0);
  for (const Splat2D& s : splats) {
    if (!s.visible) continue;
    for (int ty = s.tile_y0; ty <= s.tile_y1; ++ty)
      for (int tx = s.tile_x0; tx <= s.tile_x1; ++tx) ++count[ty * grid.nx + tx + 1];
  }
  for (int t = 0; t < grid.count(); ++t) count[t + 1] += count[t];
  r->tile_start = count;
  r->list.assign(count.back(), 0);
  std::vector<int> fill(count.begin(), count.end() - 1);
  for (int i = 0; i < static_cast<int>(splats.size()); ++i) {
    const Splat2D& s = splats[i];
    if (!s.visible) continue;
    for (int ty = s.tile_y0; ty <= s.tile_y1; ++ty)
      for (int tx = s.tile_x0; tx <= s.tile_x1; ++tx) r->list[fill[ty * grid.nx + tx]++] = i;
  }
}

// One tile's pixel rectangle [x0, xe) x [y0, ye), its splats (in its list's order) and, per
// pixel row, the splats whose extent reaches that row.
struct TileRows {
  int x0 = 0, y0 = 0, xe = 0, ye = 0;
  int n = 0;  // xe - x0
  std::vector<TileSplat> splats;
  std::vector<std::vector<int>> rows;
};

TileRows MakeTileRows(const GaussianSet& set, const RenderResult& r, const TileGrid& grid, int t, int W, int H,
                      double min_alpha) {
  TileRows tr;
  tr.x0 = (t % grid.nx) * grid.size;
  tr.y0 = (t / grid.nx) * grid.size;
  tr.splats = TileSplats(set, r, r.tile_start[t], r.tile_start[t + 1], min_alpha);
  tr.xe = std::min(W, tr.x0 + grid.size);
  tr.n = tr.xe - tr.x0;
  tr.ye = std::min(H, tr.y0 + grid.size);
  tr.rows.resize(tr.ye - tr.y0);
  RowLists(tr.splats, tr.y0, tr.ye, &tr.rows);
  return tr;
}

// The (tile, Gaussian) entries' gradients summed per Gaussian in list order (deterministic).
std::vector<Splat2DGrad> SumPerGaussian(const RenderResult& r, const std::vector<Splat2DGrad>& entry_grad,
                                        size_t gaussians) {
  std::vector<Splat2DGrad> g2(gaussians);
  for (size_t k = 0; k < r.list.size(); ++k) {
    Splat2DGrad& d = g2[r.list[k]];
    const Splat2DGrad& e = entry_grad[k];
    d.uv += e.uv;
    d.opacity += e.opacity;
    for (int j = 0; j < 3; ++j) {
      d.conic[j] += e.conic[j];
      d.colour[j] += e.colour[j];
    }
  }
  return g2;
}

// One tile's share of the backward pass: each (tile, Gaussian) entry's gradient, summed over
// the tile's pixels in row-major order.
void BackwardTile(const GaussianSet& set, const RenderResult& r, const RasterOptions& o, const TileGrid& grid,
                  int t, const Image& dL_dimage, std::vector<Splat2DGrad>* entry_grad) {
  const int W = r.image.width, H = r.image.height, C = set.channels;
  const int b = r.tile_start[t];
  const TileRows tile = MakeTileRows(set, r, grid, t, W, H, o.min_alpha);
  const int x0 = tile.x0, y0 = tile.y0, xe = tile.xe, ye = tile.ye, n = tile.n;
  const std::vector<TileSplat>& ts = tile.splats;
  const std::vector<std::vector<int>>& rows = tile.rows;
  // Per pixel of the row: the backward state of a per-pixel loop, kept while the splats are
  // visited back to front (each entry's gradient still sums its pixels in row-major order).
  std::vector<int> last(n);
  std::vector<double> T_final(n), T(n), dC(3 * size_t(n)), bg_dot(n), accum(3 * size_t(n)), last_alpha(n),
      last_col(3 * size_t(n));
  for (int y = y0; y < ye; ++y) {
    const std::vector<int>& row = rows[y - y0];
    int max_last = b;
    for (int j = 0; j < n; ++j) {
      const size_t pix = size_t(y) * W + x0 + j;
      T_final[j] = T[j] = r.transmittance[pix];
      last[j] = r.last_entry[pix];
      max_last = std::max(max_last, last[j]);
      bg_dot[j] = 0;
      for (int c = 0; c < C; ++c) {
        dC[3 * j + c] = dL_dimage.at(c, y, x0 + j);
        bg_dot[j] += o.background[c] * dC[3 * j + c];
        accum[3 * j + c] = last_col[3 * j + c] = 0;
      }
      last_alpha[j] = 0;
    }
    // Start behind the last entry that contributed to any pixel of the row (the forward pass
    // stopped there): deep tiles hold far more entries than reach a pixel.
    const int first_after = static_cast<int>(
        std::lower_bound(row.begin(), row.end(), max_last, [&](int i, int v) { return ts[i].entry < v; }) -
        row.begin());
    for (int ri = first_after - 1; ri >= 0; --ri) {
      const TileSplat& sp = ts[row[ri]];
      int xa, xb;
      if (!SpanInRow(sp, x0, xe, &xa, &xb)) continue;
      const int k = sp.entry;
      Splat2DGrad& eg = (*entry_grad)[k];
      for (int x = xa; x <= xb; ++x) {
        const int j = x - x0;
        if (k >= last[j]) continue;
        double dx, dy;
        const double power = Power(sp, x, y, &dx, &dy);
        if (power > 0 || power < sp.min_power) continue;
        const double G = std::exp(power);
        const double raw_alpha = sp.opacity * G;
        const double alpha = std::min(o.max_alpha, raw_alpha);
        if (alpha < o.min_alpha) continue;
        T[j] /= (1.0 - alpha);  // transmittance in front of this splat
        double dL_dalpha = 0;
        for (int c = 0; c < C; ++c) {
          const int jc = 3 * j + c;
          eg.colour[c] += alpha * T[j] * dC[jc];
          // accum = colour blended behind this splat (normalized by its transmittance).
          accum[jc] = last_alpha[j] * last_col[jc] + (1.0 - last_alpha[j]) * accum[jc];
          last_col[jc] = sp.colour[c];
          dL_dalpha += (sp.colour[c] - accum[jc]) * T[j] * dC[jc];
        }
        dL_dalpha -= T_final[j] / (1.0 - alpha) * bg_dot[j];
        last_alpha[j] = alpha;
        if (raw_alpha >= o.max_alpha) continue;  // clamped: no gradient to opacity or shape
        eg.opacity += G * dL_dalpha;
        const double dL_dpower = sp.opacity * G * dL_dalpha;
        // power = -0.5 (a dx^2 + c dy^2) - b dx dy, d = pixel - uv.
        eg.uv.x() += dL_dpower * (sp.ca * dx + sp.cb * dy);
        eg.uv.y() += dL_dpower * (sp.cb * dx + sp.cc * dy);
        eg.conic[0] += -0.5 * dx * dx * dL_dpower;
        eg.conic[1] += -dx * dy * dL_dpower;
        eg.conic[2] += -0.5 * dy * dy * dL_dpower;
      }
    }
  }
}

// The SH layout of the set (gaussian_set.h): a clear error instead of reading past sh_rest.
void CheckColourModel(const GaussianSet& set) {
  if (set.channels != 1 && set.channels != 3)
    throw Error("map render: a set has 1 or 3 channels, not " + std::to_string(set.channels));
  if (set.sh_degree < 0 || set.sh_degree > kMaxShDegree)
    throw Error("map render: SH degree must be in [0, 3], not " + std::to_string(set.sh_degree));
  if (set.sh_degree == 0) return;
  const size_t stride = set.RestStride();
  for (size_t i = 0; i < set.size(); ++i)
    if (!set.gaussians[i].sh_rest.empty() && set.gaussians[i].sh_rest.size() != stride)
      throw Error("map render: Gaussian " + std::to_string(i) + " has " +
                  std::to_string(set.gaussians[i].sh_rest.size()) + " SH coefficients, the set's degree needs " +
                  std::to_string(stride));
}

}  // namespace

RenderResult Render(const GaussianSet& set, const View& view, const RasterOptions& o) {
  if (const std::string err = o.Check(); !err.empty()) throw ConfigError("map raster options: " + err);
  const int W = view.width(), H = view.height(), C = set.channels;
  RenderResult r;
  r.image = Image(W, H, C);
  r.transmittance.assign(size_t(W) * H, 1.0);
  r.last_entry.assign(size_t(W) * H, 0);
  CheckColourModel(set);
  r.splats.resize(set.size());
  const ColourModel cm = ColourModelOf(set);
  ParallelRange(set.size(), o.threads, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) r.splats[i] = ProjectGaussian(set.gaussians[i], view, o, cm);
  });
  const TileGrid grid = Grid(view, o);
  BuildTileLists(r.splats, grid, &r);

  ForEachTile(grid.count(), o.threads, [&](int t) {
    const int b = r.tile_start[t], e = r.tile_start[t + 1];
    std::sort(r.list.begin() + b, r.list.begin() + e, [&](int i, int j) {
      return r.splats[i].depth < r.splats[j].depth || (r.splats[i].depth == r.splats[j].depth && i < j);
    });
    const TileRows tile = MakeTileRows(set, r, grid, t, W, H, o.min_alpha);
    const int x0 = tile.x0, y0 = tile.y0, xe = tile.xe, ye = tile.ye, n = tile.n;
    const std::vector<TileSplat>& ts = tile.splats;
    const std::vector<std::vector<int>>& rows = tile.rows;
    std::vector<int> last(n);
    std::vector<double> T(n), col(3 * size_t(n));
    std::vector<char> done(n);
    for (int y = y0; y < ye; ++y) {
      const std::vector<int>& row = rows[y - y0];
      std::fill(T.begin(), T.end(), 1.0);
      std::fill(col.begin(), col.end(), 0.0);
      std::fill(last.begin(), last.end(), b);
      std::fill(done.begin(), done.end(), 0);
      int active = n;
      // Splat by splat over the row's pixels it covers: each pixel still blends its splats front
      // to back with the same arithmetic as a per-pixel loop, without testing every splat of the row.
      for (int i : row) {
        const TileSplat& sp = ts[i];
        int xa, xb;
        if (!SpanInRow(sp, x0, xe, &xa, &xb)) continue;
        for (int x = xa; x <= xb; ++x) {
          const int j = x - x0;
          if (done[j]) continue;
          double dx, dy;
          const double power = Power(sp, x, y, &dx, &dy);
          if (power > 0 || power < sp.min_power) continue;
          const double alpha = std::min(o.max_alpha, sp.opacity * std::exp(power));
          if (alpha < o.min_alpha) continue;
          const double next_T = T[j] * (1.0 - alpha);
          if (next_T < o.min_transmittance) {
            done[j] = 1;
            --active;
            continue;
          }
          for (int c = 0; c < C; ++c) col[3 * j + c] += sp.colour[c] * alpha * T[j];
          T[j] = next_T;
          last[j] = sp.entry + 1;
        }
        if (active == 0) break;
      }
      for (int j = 0; j < n; ++j) {
        const size_t pix = size_t(y) * W + x0 + j;
        r.transmittance[pix] = T[j];
        r.last_entry[pix] = last[j];
        for (int c = 0; c < C; ++c) r.image.at(c, y, x0 + j) = col[3 * j + c] + T[j] * o.background[c];
      }
    }
  });
  return r;
}

Image Coverage(const RenderResult& r) {
  Image cov(r.image.width, r.image.height, 1);
  for (size_t i = 0; i < r.transmittance.size(); ++i) cov.data[i] = 1.0 - r.transmittance[i];
  return cov;
}

RenderGradients RenderBackward(const GaussianSet& set, const View& view, const RasterOptions& o,
                               const RenderResult& r, const Image& dL_dimage, bool want_pose) {
  if (!dL_dimage.SameShape(r.image)) throw Error("RenderBackward: gradient image shape differs from the render");
  const int W = view.width(), H = view.height();
  const TileGrid grid = Grid(view, o);
  std::vector<Splat2DGrad> entry_grad(r.list.size());  // one slot per (tile, Gaussian) entry

  ForEachTile(grid.count(), o.threads,
              [&](int t) { BackwardTile(set, r, o, grid, t, dL_dimage, &entry_grad); });

  // The chain rule per Gaussian from its entries' sum.
  const size_t n = set.size();
  const std::vector<Splat2DGrad> g2 = SumPerGaussian(r, entry_grad, n);
  RenderGradients out;
  out.params.assign(n, GaussianGrad{});
  out.uv_norm.assign(n, 0.0);
  out.visible.assign(n, false);
  std::vector<Vec6> pose_share(want_pose ? n : 0, Vec6::Zero());
  const ColourModel cm = ColourModelOf(set);
  const size_t stride = set.RestStride();
  out.sh_rest.assign(n * stride, 0.0);
  ParallelRange(n, o.threads, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      if (!r.splats[i].visible) continue;
      out.visible[i] = true;
      ProjectGaussianBackward(set.gaussians[i], view, o, g2[i], &out.params[i], want_pose ? &pose_share[i] : nullptr,
                              cm, stride ? &out.sh_rest[i * stride] : nullptr);
      out.uv_norm[i] = std::hypot(g2[i].uv.x() * 0.5 * W, g2[i].uv.y() * 0.5 * H);
    }
  });
  for (const Vec6& s : pose_share) out.pose += s;
  return out;
}

}  // namespace dkvins::map
