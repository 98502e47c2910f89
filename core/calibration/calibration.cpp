// Levenberg–Marquardt fit of column geometry to measured points, with conditioning and uncertainty checks.
//
// Residual: for each point, FK(profile, counts / countsPerMm) − measured, three per point.
// The Jacobian is taken by central differences; its columns are scaled to unit norm before the
// condition number is judged, so parameters in different units (mm, counts/mm) compare fairly.
// Covariance: σ² (JᵀJ)⁻¹ with σ² = SSR / (m − n) (Gauss–Newton approximation at the optimum).
#include "core/calibration/calibration.h"

#include "core/portable/delta_kinematics.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <cmath>
#include <cstdio>

namespace delta {
namespace {

constexpr double kFkFailureResidualMm = 1000.0;

// The value a parameter names in a column (const or not).
template <typename Column> auto& paramRef(Column& c, CalibParam p) {
    switch (p) {
    case CalibParam::AxisX:
        return c.axisXMm;
    case CalibParam::AxisY:
        return c.axisYMm;
    case CalibParam::Height:
        return c.heightMm;
    case CalibParam::Link:
        return c.linkMm;
    case CalibParam::CountsPerMm:
        return c.countsPerMm;
    }
    return c.axisXMm;
}

struct Slot {
    int column;
    CalibParam param;
};

double& field(RobotProfile& p, const Slot& s) {
    return calibParamValue(p.columns[size_t(s.column)], s.param);
}
double field(const RobotProfile& p, const Slot& s) {
    return calibParamValue(p.columns[size_t(s.column)], s.param);
}

RobotProfile withParams(const RobotProfile& base, const std::vector<Slot>& slots, const Eigen::VectorXd& x) {
    RobotProfile p = base;
    for (size_t i = 0; i < slots.size(); ++i)
        field(p, slots[i]) = x[Eigen::Index(i)];
    return p;
}

Eigen::VectorXd residuals(const RobotProfile& p, const std::vector<CalibrationPoint>& points) {
    Eigen::VectorXd r(Eigen::Index(points.size() * 3));
    for (size_t i = 0; i < points.size(); ++i) {
        Eigen::Vector3d pos;
        if (predictPosition(p, points[i].counts, pos))
            r.segment<3>(Eigen::Index(3 * i)) = pos - points[i].measured;
        else
            r.segment<3>(Eigen::Index(3 * i)).setConstant(kFkFailureResidualMm);
    }
    return r;
}

Eigen::MatrixXd jacobian(const RobotProfile& base, const std::vector<Slot>& slots, const Eigen::VectorXd& x,
                         const std::vector<CalibrationPoint>& points) {
    Eigen::MatrixXd J(Eigen::Index(points.size() * 3), x.size());
    for (Eigen::Index k = 0; k < x.size(); ++k) {
        const double h = 1e-6 * std::max(1.0, std::abs(x[k]));
        Eigen::VectorXd xp = x, xm = x;
        xp[k] += h;
        xm[k] -= h;
        J.col(k) =
            (residuals(withParams(base, slots, xp), points) - residuals(withParams(base, slots, xm), points)) / (2 * h);
    }
    return J;
}

double rms3d(const Eigen::VectorXd& r) {
    return r.size() ? std::sqrt(r.squaredNorm() / double(r.size() / 3)) : 0;
}

std::string slotName(const Slot& s) {
    return std::string("column ") + kColumnNames[s.column] + " " + calibParamName(s.param);
}

} // namespace

const char* calibParamName(CalibParam p) {
    switch (p) {
    case CalibParam::AxisX:
        return "axisXMm";
    case CalibParam::AxisY:
        return "axisYMm";
    case CalibParam::Height:
        return "heightMm";
    case CalibParam::Link:
        return "linkMm";
    case CalibParam::CountsPerMm:
        return "countsPerMm";
    }
    return "?";
}

double& calibParamValue(ColumnProfile& c, CalibParam p) {
    return paramRef(c, p);
}

double calibParamValue(const ColumnProfile& c, CalibParam p) {
    return paramRef(c, p);
}

bool predictPosition(const RobotProfile& profile, const std::array<double, kColumnCount>& counts,
                     Eigen::Vector3d& position) {
    const portable::ForwardSolver<double> fk(profile.geometry<double>());
    double drop[kColumnCount];
    for (int c = 0; c < kColumnCount; ++c) {
        if (!(profile.columns[c].countsPerMm > 0))
            return false;
        drop[c] = counts[c] / profile.columns[c].countsPerMm;
    }
    double x, y, z;
    if (!fk.solve(drop, x, y, z))
        return false;
    position = {x, y, z};
    return true;
}

namespace {

std::vector<Slot> fitSlots(const CalibrationOptions& options) {
    std::vector<Slot> slots;
    for (int c = 0; c < kColumnCount; ++c)
        for (int k = 0; k < kCalibParamKinds; ++k)
            if (options.fit[k])
                slots.push_back({c, CalibParam(k)});
    return slots;
}

// Levenberg–Marquardt with Marquardt's diagonal scaling from x (residuals r): x, r and the cost at
// the minimum found; returns the iterations made.
int levenbergMarquardt(const RobotProfile& nominal, const std::vector<Slot>& slots,
                       const std::vector<CalibrationPoint>& points, int maxIterations, Eigen::VectorXd& x,
                       Eigen::VectorXd& r, double& cost) {
    cost = r.squaredNorm();
    double lambda = 1e-3;
    int it = 0;
    bool converged = false;
    for (; it < maxIterations && !converged; ++it) {
        const Eigen::MatrixXd J = jacobian(nominal, slots, x, points);
        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd g = J.transpose() * r;
        bool improved = false;
        for (int tries = 0; tries < 30 && !improved; ++tries) {
            Eigen::MatrixXd A = JtJ;
            A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-12);
            const Eigen::VectorXd step = A.ldlt().solve(-g);
            const Eigen::VectorXd xNew = x + step;
            const Eigen::VectorXd rNew = residuals(withParams(nominal, slots, xNew), points);
            const double costNew = rNew.squaredNorm();
            if (std::isfinite(costNew) && costNew < cost) {
                const double rel = (cost - costNew) / std::max(cost, 1e-300);
                x = xNew;
                r = rNew;
                cost = costNew;
                lambda = std::max(lambda / 3.0, 1e-12);
                improved = true;
                if (rel < 1e-14 || step.norm() < 1e-12 * (1.0 + x.norm()))
                    converged = true;
            } else {
                lambda *= 4.0;
            }
        }
        if (!improved)
            break; // no step lowers the cost: at the minimum
    }
    return std::min(it, maxIterations);
}

// Conditioning and uncertainty at the solution x: out.condition and out.parameters; the SVD of
// the column-scaled Jacobian is returned for the refusal.
Eigen::JacobiSVD<Eigen::MatrixXd> conditioning(const RobotProfile& nominal, const std::vector<Slot>& slots,
                                               const std::vector<CalibrationPoint>& points, const Eigen::VectorXd& x,
                                               double cost, CalibrationResult& out) {
    const Eigen::Index n = x.size();
    const Eigen::Index m = Eigen::Index(points.size() * 3);
    const Eigen::MatrixXd J = jacobian(nominal, slots, x, points);
    Eigen::VectorXd colNorm = J.colwise().norm().transpose();
    for (Eigen::Index k = 0; k < n; ++k)
        if (colNorm[k] == 0)
            colNorm[k] = 1e-300;
    const Eigen::MatrixXd Js = J * colNorm.cwiseInverse().asDiagonal();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeThinV);
    const Eigen::VectorXd sv = svd.singularValues();
    out.condition = sv[n - 1] > 0 ? sv[0] / sv[n - 1] : INFINITY;

    const double sigma2 = cost / double(m - n);
    const Eigen::MatrixXd covScaled =
        svd.matrixV() * sv.cwiseAbs2().cwiseMax(1e-300).cwiseInverse().asDiagonal() * svd.matrixV().transpose();
    for (Eigen::Index k = 0; k < n; ++k) {
        ParameterEstimate e;
        e.column = slots[size_t(k)].column;
        e.param = slots[size_t(k)].param;
        e.before = field(nominal, slots[size_t(k)]);
        e.after = x[k];
        e.sigma = std::sqrt(sigma2 * covScaled(k, k)) / colNorm[k];
        out.parameters.push_back(e);
    }
    return svd;
}

// The parameters that dominate the weakest direction are the ones the points cannot separate.
std::string illConditioned(const Eigen::JacobiSVD<Eigen::MatrixXd>& svd, const std::vector<Slot>& slots,
                           double condition, double maxCondition) {
    const Eigen::Index n = Eigen::Index(slots.size());
    const Eigen::VectorXd weak = svd.matrixV().col(n - 1).cwiseAbs();
    Eigen::Index a = 0, b = 0;
    weak.maxCoeff(&a);
    double second = -1;
    for (Eigen::Index k = 0; k < n; ++k)
        if (k != a && weak[k] > second) {
            second = weak[k];
            b = k;
        }
    char msg[320];
    std::snprintf(msg, sizeof msg,
                  "ill-conditioned fit (condition number %.3g > %.3g): %s and %s cannot be told apart from these "
                  "points; measure points spread further in X, Y and Z or fit fewer parameters",
                  condition, maxCondition, slotName(slots[size_t(a)]).c_str(), slotName(slots[size_t(b)]).c_str());
    return msg;
}

} // namespace

CalibrationResult calibrate(const RobotProfile& nominal, const std::vector<CalibrationPoint>& points,
                            const CalibrationOptions& options) {
    CalibrationResult out;
    out.profile = nominal;
    const std::vector<Slot> slots = fitSlots(options);
    const Eigen::Index n = Eigen::Index(slots.size());
    const Eigen::Index m = Eigen::Index(points.size() * 3);

    Eigen::VectorXd x(n);
    for (Eigen::Index i = 0; i < n; ++i)
        x[i] = field(out.profile, slots[size_t(i)]);
    Eigen::VectorXd r = residuals(nominal, points);
    out.rmsBeforeMm = rms3d(r);
    out.rmsAfterMm = out.rmsBeforeMm;

    if (n == 0) {
        out.refusal = "no parameters selected to fit";
        return out;
    }
    if (m <= n) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "%d parameters need more than %d measured points; got %d", int(n), int(n / 3),
                      int(points.size()));
        out.refusal = msg;
        return out;
    }
    double cost = 0;
    out.iterations = levenbergMarquardt(nominal, slots, points, options.maxIterations, x, r, cost);
    out.profile = withParams(nominal, slots, x);
    out.rmsAfterMm = rms3d(r);

    const Eigen::JacobiSVD<Eigen::MatrixXd> svd = conditioning(nominal, slots, points, x, cost, out);
    if (!(out.condition <= options.maxCondition)) {
        out.refusal = illConditioned(svd, slots, out.condition, options.maxCondition);
        return out;
    }
    if (!(out.rmsAfterMm < out.rmsBeforeMm)) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "the fit is not better: RMS %.4f mm after against %.4f mm before",
                      out.rmsAfterMm, out.rmsBeforeMm);
        out.refusal = msg;
        return out;
    }
    const std::vector<Error> problems = validate(out.profile);
    if (!problems.empty()) {
        out.refusal = "the fitted profile is not valid: " + problems.front().toString();
        return out;
    }
    out.accepted = true;
    return out;
}

std::string calibratedProfilePath(const std::string& originalPath) {
    const std::string suffix = ".json";
    std::string stem = originalPath;
    if (stem.size() >= suffix.size() && stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0)
        stem.resize(stem.size() - suffix.size());
    return stem + ".calibrated.json";
}

} // namespace delta
