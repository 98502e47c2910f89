// core::Program: step constructors, path lengths and program comparison.
#include "core/program/program.h"

#include <cmath>
#include <sstream>

namespace delta {

const char* stepKindName(StepKind kind) {
    switch (kind) {
    case StepKind::Move:
        return "move";
    case StepKind::PenDown:
        return "pen down";
    case StepKind::PenUp:
        return "pen up";
    case StepKind::GripperClose:
        return "gripper close";
    case StepKind::GripperOpen:
        return "gripper open";
    case StepKind::Dwell:
        return "dwell";
    case StepKind::Home:
        return "home";
    case StepKind::Comment:
        return "comment";
    }
    return "unknown";
}

Step Step::move(const Eigen::Vector3d& target, double feedMmPerS, bool rapid, std::uint32_t line) {
    Step s;
    s.kind = StepKind::Move;
    s.rapid = rapid;
    s.target = target;
    s.feedMmPerS = feedMmPerS;
    s.line = line;
    return s;
}

Step Step::pen(bool down, const Eigen::Vector3d& target, double feedMmPerS, bool rapid, std::uint32_t line) {
    Step s = move(target, feedMmPerS, rapid, line);
    s.kind = down ? StepKind::PenDown : StepKind::PenUp;
    return s;
}

Step Step::gripper(bool close, int servo, double angleDeg, std::uint32_t line) {
    Step s;
    s.kind = close ? StepKind::GripperClose : StepKind::GripperOpen;
    s.servo = static_cast<std::uint8_t>(servo);
    s.angleDeg = angleDeg;
    s.line = line;
    return s;
}

Step Step::dwell(double seconds, std::uint32_t line) {
    Step s;
    s.kind = StepKind::Dwell;
    s.dwellS = seconds;
    s.line = line;
    return s;
}

Step Step::home(std::uint32_t line) {
    Step s;
    s.kind = StepKind::Home;
    s.line = line;
    return s;
}

void Program::addComment(std::string_view text, std::uint32_t line) {
    Step s;
    s.kind = StepKind::Comment;
    s.line = line;
    s.textIndex = static_cast<std::uint32_t>(texts.size());
    texts.emplace_back(text);
    steps.push_back(s);
}

Program::Lengths Program::lengths() const {
    Lengths out;
    Eigen::Vector3d at = startMm;
    for (const Step& s : steps) {
        if (s.kind == StepKind::Home) {
            at = homeMm;
        } else if (s.isMove()) {
            const double d = (s.target - at).norm();
            (s.rapid ? out.rapidMm : out.feedMm) += d;
            at = s.target;
        }
    }
    return out;
}

Eigen::Vector3d Program::positionBefore(std::size_t i) const {
    Eigen::Vector3d at = startMm;
    for (std::size_t k = 0; k < i && k < steps.size(); ++k) {
        if (steps[k].kind == StepKind::Home)
            at = homeMm;
        else if (steps[k].isMove())
            at = steps[k].target;
    }
    return at;
}

namespace {
bool near(double a, double b, double tol) {
    return std::abs(a - b) <= tol;
}
} // namespace

std::string compareProgram(const Program& a, const Program& b, double tol) {
    std::ostringstream os;
    const std::size_t n = std::min(a.steps.size(), b.steps.size());
    for (std::size_t i = 0; i < n; ++i) {
        const Step& x = a.steps[i];
        const Step& y = b.steps[i];
        os.str({});
        os << "step " << i << " (lines " << x.line << " and " << y.line << "): ";
        if (x.kind != y.kind)
            return os.str() + stepKindName(x.kind) + " vs " + stepKindName(y.kind);
        if (x.isMove()) {
            if (x.rapid != y.rapid)
                return os.str() + "rapid flag differs";
            if ((x.target - y.target).cwiseAbs().maxCoeff() > tol) {
                os << "target (" << x.target.transpose() << ") vs (" << y.target.transpose() << ")";
                return os.str();
            }
            if (!near(x.feedMmPerS, y.feedMmPerS, tol)) {
                os << "feed " << x.feedMmPerS << " vs " << y.feedMmPerS << " mm/s";
                return os.str();
            }
        }
        if (x.kind == StepKind::GripperClose || x.kind == StepKind::GripperOpen) {
            if (x.servo != y.servo || !near(x.angleDeg, y.angleDeg, tol)) {
                os << "servo " << int(x.servo) << " at " << x.angleDeg << " deg vs servo " << int(y.servo) << " at "
                   << y.angleDeg << " deg";
                return os.str();
            }
        }
        if (x.kind == StepKind::Dwell && !near(x.dwellS, y.dwellS, tol)) {
            os << "dwell " << x.dwellS << " vs " << y.dwellS << " s";
            return os.str();
        }
        if (x.kind == StepKind::Comment && a.commentText(x) != b.commentText(y)) {
            os << "comment '" << a.commentText(x) << "' vs '" << b.commentText(y) << "'";
            return os.str();
        }
    }
    if (a.steps.size() != b.steps.size()) {
        os.str({});
        os << "step counts differ: " << a.steps.size() << " vs " << b.steps.size();
        return os.str();
    }
    return {};
}

} // namespace delta
