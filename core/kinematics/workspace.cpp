// Workspace volume, voxel boundary mesh and XY slices by marching squares with contour tracing (thesis Fig. 7.8, 7.9).
#include "core/kinematics/workspace.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace delta {

namespace {

constexpr double kHalfPi = 1.5707963267948966;

// Per-column constants of the limits that depend on the radial distance only.
struct RadialLimits {
    double cx, cy, l2, rMin2, rMax2; // rMax2 = the tighter of the tilt limit and the singularity margin
    double height, minDrop, maxDrop;
};

struct Limits {
    RadialLimits col[kColumnCount];
    double minZ;

    explicit Limits(const RobotProfile& p) : minZ(p.minZMm) {
        const double sSing = std::sin(kHalfPi - p.singularityMarginRad);
        for (int i = 0; i < kColumnCount; ++i) {
            const ColumnProfile& c = p.columns[size_t(i)];
            const double l2 = c.linkMm * c.linkMm;
            const double sMin = std::sin(c.minTiltRad), sMax = std::sin(c.maxTiltRad);
            col[i] = {c.axisXMm - c.effectorOffsetXMm,
                      c.axisYMm - c.effectorOffsetYMm,
                      l2,
                      l2 * sMin * sMin,
                      std::min({l2, l2 * sMax * sMax, l2 * sSing * sSing}),
                      c.heightMm,
                      c.minDropMm,
                      c.maxDropMm};
        }
    }

    // The z interval above (x, y), mirroring portable::checkPose: false where a radial limit fails.
    bool interval(double x, double y, double& lo, double& hi) const {
        lo = minZ;
        hi = std::numeric_limits<double>::infinity();
        for (const RadialLimits& c : col) {
            const double dx = x - c.cx, dy = y - c.cy, r2 = dx * dx + dy * dy;
            if (!(r2 <= c.rMax2) || r2 < c.rMin2)
                return false;
            const double s = std::sqrt(c.l2 - r2);
            // minDrop ≤ H − s − z ≤ maxDrop  ⇔  H − s − maxDrop ≤ z ≤ H − s − minDrop
            lo = std::max(lo, c.height - s - c.maxDrop);
            hi = std::min(hi, c.height - s - c.minDrop);
        }
        return lo <= hi;
    }

    // A continuous margin [mm], positive inside the slice at height z, zero on its boundary.
    double margin(double x, double y, double z) const {
        double m = z - minZ;
        for (const RadialLimits& c : col) {
            const double dx = x - c.cx, dy = y - c.cy, r = std::sqrt(dx * dx + dy * dy);
            m = std::min(m, std::sqrt(c.rMax2) - r);
            m = std::min(m, r - std::sqrt(c.rMin2));
            const double s = std::sqrt(std::max(0.0, c.l2 - r * r));
            const double drop = c.height - s - z;
            m = std::min({m, drop - c.minDrop, c.maxDrop - drop});
        }
        return m;
    }

    bool inside(double x, double y, double z) const {
        double lo, hi;
        return interval(x, y, lo, hi) && z >= lo && z <= hi;
    }

    // XY box that holds every reachable point: the intersection of the reach discs; false when empty.
    bool xyBox(double& x0, double& x1, double& y0, double& y1) const {
        x0 = y0 = -std::numeric_limits<double>::infinity();
        x1 = y1 = std::numeric_limits<double>::infinity();
        for (const RadialLimits& c : col) {
            const double r = std::sqrt(c.rMax2);
            x0 = std::max(x0, c.cx - r);
            x1 = std::min(x1, c.cx + r);
            y0 = std::max(y0, c.cy - r);
            y1 = std::min(y1, c.cy + r);
        }
        return x0 < x1 && y0 < y1;
    }
};

} // namespace

std::optional<ZInterval> reachableZ(const RobotProfile& profile, double x, double y) {
    double lo, hi;
    if (!Limits(profile).interval(x, y, lo, hi))
        return std::nullopt;
    return ZInterval{lo, hi};
}

std::size_t VoxelGrid::count() const {
    return size_t(std::count(inside.begin(), inside.end(), std::uint8_t(1)));
}

namespace {

// The grid of computeWorkspace around the XY box: one empty voxel of padding on every side, so the
// boundary mesh is closed.
VoxelGrid paddedGrid(const Limits& lim, double x0, double x1, double y0, double y1, double h) {
    double zTop = lim.minZ;
    for (const RadialLimits& c : lim.col)
        zTop = std::max(zTop, c.height - c.minDrop);
    VoxelGrid g;
    g.stepMm = h;
    g.origin = Eigen::Vector3d(x0 - h, y0 - h, lim.minZ - h);
    g.nx = int(std::ceil((x1 - x0) / h)) + 3;
    g.ny = int(std::ceil((y1 - y0) / h)) + 3;
    g.nz = int(std::ceil((zTop - lim.minZ) / h)) + 3;
    return g;
}

// The exact z interval above every XY cell centre: the volume and bounds, and the inside voxels
// when `voxels`.
void sampleColumns(const Limits& lim, Workspace& ws, bool voxels) {
    VoxelGrid& g = ws.voxels;
    const double h = g.stepMm;
    ws.boundsMin = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    ws.boundsMax = -ws.boundsMin;
    double volume = 0;
    for (int j = 0; j < g.ny; ++j) {
        const double y = g.origin.y() + h * j;
        for (int i = 0; i < g.nx; ++i) {
            const double x = g.origin.x() + h * i;
            double lo, hi;
            if (!lim.interval(x, y, lo, hi))
                continue;
            volume += (hi - lo) * h * h;
            ws.boundsMin = ws.boundsMin.cwiseMin(Eigen::Vector3d(x, y, lo));
            ws.boundsMax = ws.boundsMax.cwiseMax(Eigen::Vector3d(x, y, hi));
            if (!voxels)
                continue;
            const int k0 = std::max(0, int(std::ceil((lo - g.origin.z()) / h)));
            const int k1 = std::min(g.nz - 1, int(std::floor((hi - g.origin.z()) / h)));
            for (int k = k0; k <= k1; ++k)
                g.inside[size_t(i) + size_t(g.nx) * (size_t(j) + size_t(g.ny) * size_t(k))] = 1;
        }
    }
    ws.volumeMm3 = volume;
}

// Boundary: a quad for every face between an inside and an outside voxel, corners shared.
// The grid's sizes and cells are copied to locals: through the reference the compiler would have to
// reload them after every store into the mesh (measured 20 % slower).
TriangleMesh boundaryMesh(const VoxelGrid& grid) {
    TriangleMesh mesh;
    const double h = grid.stepMm;
    const Eigen::Vector3d origin = grid.origin;
    const int nx = grid.nx, ny = grid.ny, nz = grid.nz;
    const std::uint8_t* const inside = grid.inside.data();
    auto at = [=](int i, int j, int k) {
        return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz &&
               inside[size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k))];
    };
    std::unordered_map<std::uint64_t, std::uint32_t> corner;
    auto vertex = [&](int i, int j, int k) -> std::uint32_t {
        const std::uint64_t key = (std::uint64_t(i) << 42) | (std::uint64_t(j) << 21) | std::uint64_t(k);
        const auto [it, inserted] = corner.try_emplace(key, std::uint32_t(mesh.vertices.size()));
        if (inserted)
            mesh.vertices.push_back(origin + h * Eigen::Vector3d(i - 0.5, j - 0.5, k - 0.5));
        return it->second;
    };
    auto quad = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
        mesh.triangles.push_back({a, b, c});
        mesh.triangles.push_back({a, c, d});
    };
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                if (!at(i, j, k))
                    continue;
                // Corner (i, j, k) is the voxel's low corner; each face wound counter-clockwise from outside.
                if (!at(i - 1, j, k))
                    quad(vertex(i, j, k), vertex(i, j, k + 1), vertex(i, j + 1, k + 1), vertex(i, j + 1, k));
                if (!at(i + 1, j, k))
                    quad(vertex(i + 1, j, k), vertex(i + 1, j + 1, k), vertex(i + 1, j + 1, k + 1),
                         vertex(i + 1, j, k + 1));
                if (!at(i, j - 1, k))
                    quad(vertex(i, j, k), vertex(i + 1, j, k), vertex(i + 1, j, k + 1), vertex(i, j, k + 1));
                if (!at(i, j + 1, k))
                    quad(vertex(i, j + 1, k), vertex(i, j + 1, k + 1), vertex(i + 1, j + 1, k + 1),
                         vertex(i + 1, j + 1, k));
                if (!at(i, j, k - 1))
                    quad(vertex(i, j, k), vertex(i, j + 1, k), vertex(i + 1, j + 1, k), vertex(i + 1, j, k));
                if (!at(i, j, k + 1))
                    quad(vertex(i, j, k + 1), vertex(i + 1, j, k + 1), vertex(i + 1, j + 1, k + 1),
                         vertex(i, j + 1, k + 1));
            }
    return mesh;
}

} // namespace

Workspace computeWorkspace(const RobotProfile& profile, double resolutionMm, WorkspaceParts parts) {
    Workspace ws;
    if (!(resolutionMm > 0))
        return ws;
    const Limits lim(profile);
    double x0, x1, y0, y1;
    if (!lim.xyBox(x0, x1, y0, y1))
        return ws;
    const double h = resolutionMm;
    VoxelGrid& g = ws.voxels;
    g = paddedGrid(lim, x0, x1, y0, y1, h);
    const bool voxels = parts != WorkspaceParts::VolumeOnly;
    if (voxels)
        g.inside.assign(size_t(g.nx) * size_t(g.ny) * size_t(g.nz), 0);
    sampleColumns(lim, ws, voxels);
    ws.voxelVolumeMm3 = double(g.count()) * h * h * h;
    if (ws.volumeMm3 == 0)
        ws.boundsMin = ws.boundsMax = Eigen::Vector3d::Zero();
    if (!voxels) {
        g = VoxelGrid{};
        return ws;
    }
    if (parts == WorkspaceParts::VoxelsAndMesh)
        ws.boundary = boundaryMesh(g);
    return ws;
}

double Polygon::signedAreaMm2() const {
    double twice = 0;
    for (size_t i = 0, n = vertices.size(); i < n; ++i) {
        const Eigen::Vector2d& a = vertices[i];
        const Eigen::Vector2d& b = vertices[(i + 1) % n];
        twice += a.x() * b.y() - b.x() * a.y();
    }
    return 0.5 * twice;
}

std::size_t XYRegion::vertexCount() const {
    size_t n = 0;
    for (const Polygon& p : polygons)
        n += p.vertices.size();
    return n;
}

namespace {

// The slice's samples on a grid padded by one outside sample on every side: every contour is closed.
struct SliceGrid {
    const Limits& lim;
    double zMm, h, ox, oy;
    int nx, ny;
    std::vector<std::uint8_t> in;

    SliceGrid(const Limits& l, double z, double step, double x0, double x1, double y0, double y1)
        : lim(l), zMm(z), h(step), ox(x0 - step), oy(y0 - step), nx(int(std::ceil((x1 - x0) / step)) + 3),
          ny(int(std::ceil((y1 - y0) / step)) + 3), in(size_t(nx) * size_t(ny)) {}

    size_t idx(int i, int j) const { return size_t(i) + size_t(nx) * size_t(j); }
    bool inside(double x, double y) const { return lim.inside(x, y, zMm); }

    // Samples every point; returns how many are inside.
    size_t sample() {
        size_t insideSamples = 0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const bool v = i > 0 && j > 0 && i < nx - 1 && j < ny - 1 && inside(ox + h * i, oy + h * j);
                in[idx(i, j)] = v;
                insideSamples += v;
            }
        return insideSamples;
    }

    // Crossing point on a grid edge, by bisection on the exact test (to 1e-9 of the edge).
    Eigen::Vector2d crossing(int i0, int j0, int i1, int j1) const {
        Eigen::Vector2d a(ox + h * i0, oy + h * j0), b(ox + h * i1, oy + h * j1);
        if (!in[idx(i0, j0)])
            std::swap(a, b); // a inside, b outside
        for (int it = 0; it < 32; ++it) {
            const Eigen::Vector2d m = 0.5 * (a + b);
            (inside(m.x(), m.y()) ? a : b) = m;
        }
        return Eigen::Vector2d(0.5 * (a + b));
    }

    // Edge ids: horizontal edge from (i, j) to (i+1, j) is 2·idx, vertical (i, j)–(i, j+1) is 2·idx + 1.
    Eigen::Vector2d edgePoint(size_t id) const {
        const size_t cell = id / 2;
        const int i = int(cell % size_t(nx)), j = int(cell / size_t(nx));
        return (id % 2 == 0) ? crossing(i, j, i + 1, j) : crossing(i, j, i, j + 1);
    }

    // Marching squares: the contour runs from edge → edge, inside on its left.
    std::unordered_map<size_t, size_t> links() const {
        std::unordered_map<size_t, size_t> next;
        for (int j = 0; j + 1 < ny; ++j)
            for (int i = 0; i + 1 < nx; ++i)
                linkCell(i, j, next);
        return next;
    }

    void linkCell(int i, int j, std::unordered_map<size_t, size_t>& next) const {
        // Cell edges counter-clockwise: bottom, right, top, left; corners bl, br, tr, tl.
        const bool c[4] = {bool(in[idx(i, j)]), bool(in[idx(i + 1, j)]), bool(in[idx(i + 1, j + 1)]),
                           bool(in[idx(i, j + 1)])};
        const size_t edge[4] = {2 * idx(i, j), 2 * idx(i + 1, j) + 1, 2 * idx(i, j + 1), 2 * idx(i, j) + 1};
        int crossings = 0;
        for (int e = 0; e < 4; ++e)
            crossings += c[e] != c[(e + 1) % 4];
        if (crossings == 0)
            return;
        // Walking the cell counter-clockwise, an edge leaving the inside (in → out) starts a
        // contour piece that ends on an edge entering it (out → in).
        if (crossings == 2) {
            int from = -1, to = -1;
            for (int e = 0; e < 4; ++e) {
                if (c[e] && !c[(e + 1) % 4])
                    from = e;
                if (!c[e] && c[(e + 1) % 4])
                    to = e;
            }
            next[edge[from]] = edge[to];
            return;
        }
        // Saddle: the cell centre decides whether the two inside corners connect.
        const bool centre = inside(ox + h * (i + 0.5), oy + h * (j + 0.5));
        for (int e = 0; e < 4; ++e)
            if (c[e] && !c[(e + 1) % 4])
                next[edge[e]] = edge[centre ? (e + 1) % 4 : (e + 3) % 4];
    }
};

// Traces the linked edges into closed polygons, in a deterministic order (by edge id).
void traceContours(const SliceGrid& grid, const std::unordered_map<size_t, size_t>& next, XYRegion& out) {
    std::unordered_map<size_t, bool> used;
    out.boundsMin = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    out.boundsMax = -out.boundsMin;
    std::vector<size_t> starts;
    starts.reserve(next.size());
    for (const auto& kv : next)
        starts.push_back(kv.first);
    std::sort(starts.begin(), starts.end());
    for (size_t start : starts) {
        if (used[start])
            continue;
        Polygon poly;
        size_t e = start;
        while (!used[e]) {
            used[e] = true;
            const Eigen::Vector2d p = grid.edgePoint(e);
            poly.vertices.push_back(p);
            out.boundsMin = out.boundsMin.cwiseMin(p);
            out.boundsMax = out.boundsMax.cwiseMax(p);
            const auto it = next.find(e);
            if (it == next.end())
                break;
            e = it->second;
        }
        if (poly.vertices.size() >= 3) {
            out.areaMm2 += poly.signedAreaMm2();
            out.polygons.push_back(std::move(poly));
        }
    }
    if (out.polygons.empty())
        out.boundsMin = out.boundsMax = Eigen::Vector2d::Zero();
}

} // namespace

XYRegion workspaceSlice(const RobotProfile& profile, double zMm, double resolutionMm) {
    XYRegion out;
    out.zMm = zMm;
    out.resolutionMm = resolutionMm;
    if (!(resolutionMm > 0) || !std::isfinite(zMm))
        return out;
    const Limits lim(profile);
    double x0, x1, y0, y1;
    if (!lim.xyBox(x0, x1, y0, y1))
        return out;
    SliceGrid grid(lim, zMm, resolutionMm, x0, x1, y0, y1);
    out.gridAreaMm2 = double(grid.sample()) * resolutionMm * resolutionMm;
    traceContours(grid, grid.links(), out);
    return out;
}

} // namespace delta
