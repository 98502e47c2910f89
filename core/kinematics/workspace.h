// The workspace of a profile (thesis Fig. 7.8, 7.9): reachable volume, its voxel grid and boundary mesh, and XY slices
// as polygons.
//
// Every limit of checkPose() but the runner travel depends on x and y only, and the travel gives
// an interval in z, so above each point of the bed the reachable set is one interval
// [zLow, zHigh]. The volume integrates that interval exactly in z over an XY grid; slices use it
// directly.
#pragma once

#include "core/profile/robot_profile.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace delta {

// Reachable Z interval above bed point (x, y), or nullopt where no height is reachable.
struct ZInterval {
    double lowMm, highMm;
};
std::optional<ZInterval> reachableZ(const RobotProfile& profile, double x, double y);

// A triangle mesh (counter-clockwise seen from outside), e.g. the voxel boundary for a 3D view.
struct TriangleMesh {
    std::vector<Eigen::Vector3d> vertices;
    std::vector<std::array<std::uint32_t, 3>> triangles;
};

// Voxels of edge stepMm; voxel (i, j, k) has its centre at origin + step·(i, j, k) and is inside
// when that centre is reachable.
struct VoxelGrid {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    double stepMm = 0;
    int nx = 0, ny = 0, nz = 0;
    std::vector<std::uint8_t> inside; // index i + nx (j + ny k)

    bool at(int i, int j, int k) const {
        return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz &&
               inside[size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k))];
    }
    std::size_t count() const;
};

struct Workspace {
    double volumeMm3 = 0;      // XY grid with the exact z interval above each cell centre
    double voxelVolumeMm3 = 0; // inside voxels × step³ (the same set, coarser in z)
    Eigen::Vector3d boundsMin = Eigen::Vector3d::Zero(), boundsMax = Eigen::Vector3d::Zero(); // of the reachable set
    VoxelGrid voxels;
    TriangleMesh boundary; // the outer faces of the inside voxels
};

// What to compute besides the volume and bounds (the voxels and the mesh cost memory: at 1 mm
// the prototype's grid has about 80 M voxels).
enum class WorkspaceParts { VolumeOnly, Voxels, VoxelsAndMesh };

// The reachable set sampled at resolutionMm (> 0; 2 mm gives the volume within 0.1 %).
Workspace computeWorkspace(const RobotProfile& profile, double resolutionMm = 2.0,
                           WorkspaceParts parts = WorkspaceParts::VoxelsAndMesh);

// A closed polygon in the XY plane; counter-clockwise for an outer boundary, clockwise for a hole.
struct Polygon {
    std::vector<Eigen::Vector2d> vertices;
    double signedAreaMm2() const;
};

// The effective XY region at one height (thesis Fig. 7.9).
struct XYRegion {
    double zMm = 0;
    double resolutionMm = 0;
    std::vector<Polygon> polygons; // outer boundaries and holes
    double areaMm2 = 0;            // sum of the signed areas
    double gridAreaMm2 = 0;        // inside grid samples × resolution² (a cross-check)
    Eigen::Vector2d boundsMin = Eigen::Vector2d::Zero(), boundsMax = Eigen::Vector2d::Zero();
    std::size_t vertexCount() const;
    bool empty() const { return polygons.empty(); }
};

// Marching squares on the limit margins sampled at resolutionMm, boundary points refined by
// bisection on the exact reachability test, contours traced into closed polygons.
XYRegion workspaceSlice(const RobotProfile& profile, double zMm, double resolutionMm = 1.0);

} // namespace delta
