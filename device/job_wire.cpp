// JobWire: source lines to wire commands, with their path and time shares.
#include "device/job_wire.h"

#include "core/portable/protocol.h"

namespace delta::device {

JobWire::JobWire(const RobotProfile& profile, const Eigen::Vector3d& startMm, const JobCheckModel& model,
                 std::shared_ptr<const JobTime> plan)
    : parse_(profile, startMm, model), plan_(std::move(plan)) {}

WireLine JobWire::line(const std::string& text, std::uint64_t lineNo) {
    JobParse::LineCost cost = parse_.line(text, false);
    WireLine out;
    out.event = std::move(cost.event);
    // The canonical lines (core/program/cam_lines.h); a pause's end with its M400, whose ok comes once the moves
    // before the pause are done.
    std::vector<std::string> texts = std::move(cost.commands);
    if (texts.empty())
        return out;
    const double parts = double(texts.size());
    out.commands.reserve(texts.size());
    for (std::size_t k = 0; k < texts.size(); ++k) {
        WireCommand c;
        c.lastOfLine = k + 1 == texts.size();
        c.pathMm = cost.pathMm / parts;
        // Its planned time (the job's plan; 0: unknown), or for a homing the firmware's own limit.
        c.runS = texts[k].rfind("G28", 0) == 0 ? portable::protocol::kHomingLimitMs / 1000.0
                                               : (plan_ ? plan_->lineS(lineNo) / parts : 0);
        c.text = std::move(texts[k]);
        out.commands.push_back(std::move(c));
    }
    return out;
}

} // namespace delta::device
