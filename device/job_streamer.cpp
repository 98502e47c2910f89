// JobStreamer: streaming validation pass, then windowed sending with progress, pause/resume/abort.
#include "device/job_streamer.h"

#include "core/base/number_format.h"
#include "core/portable/command_rules.h"
#include "core/portable/protocol.h"
#include "core/program/gcode_parser.h"
#include "core/program/gcode_writer.h"
#include "core/program/program_validation.h"
#include "device/frame.h"
#include "device/job_resume.h"

#include <QThread>
#include <QTimer>

#include <cctype>
#include <cmath>
#include <cstdio>

namespace delta::device {

QString JobProblem::toString() const {
    if (line == 0)
        return reason;
    return text.isEmpty() ? QStringLiteral("line %1: %2").arg(line).arg(reason)
                          : QStringLiteral("line %1: '%2': %3").arg(line).arg(text, reason);
}

QString JobCheck::text() const {
    QStringList out;
    if (!fatal.isEmpty())
        out << fatal;
    for (const JobProblem& p : problems)
        out << p.toString();
    if (problemCount > problems.size())
        out << QStringLiteral("... and %1 more").arg(problemCount - problems.size());
    return out.join(QLatin1Char('\n'));
}

// ---- sources -------------------------------------------------------------------------------------

JobSource::~JobSource() = default;

namespace {

class FileSource final : public JobSource {
public:
    explicit FileSource(const QString& path) : file_(path) {}
    bool openFile(QString* error) {
        if (!file_.open(QIODevice::ReadOnly)) {
            if (error)
                *error = QStringLiteral("%1: cannot open: %2").arg(file_.fileName(), file_.errorString());
            return false;
        }
        return true;
    }
    bool next(QByteArray& line) override {
        if (file_.atEnd())
            return false;
        line = file_.readLine();
        if (line.isEmpty() && file_.error() != QFileDevice::NoError)
            return false;
        while (!line.isEmpty() && (line.back() == '\n' || line.back() == '\r'))
            line.chop(1);
        return true;
    }
    bool rewind() override { return file_.seek(0); }
    QString error() const override {
        return file_.error() == QFileDevice::NoError ? QString()
                                                     : file_.fileName() + QStringLiteral(": ") + file_.errorString();
    }

private:
    QFile file_;
};

class TextSource final : public JobSource {
public:
    explicit TextSource(QByteArray text) : text_(std::move(text)) {}
    bool next(QByteArray& line) override {
        if (pos_ >= text_.size())
            return false;
        qsizetype end = text_.indexOf('\n', pos_);
        if (end < 0)
            end = text_.size();
        line = text_.mid(pos_, end - pos_);
        pos_ = end + 1;
        while (!line.isEmpty() && line.back() == '\r')
            line.chop(1);
        return true;
    }
    bool rewind() override {
        pos_ = 0;
        return true;
    }

private:
    QByteArray text_;
    qsizetype pos_ = 0;
};

// The command that goes on the wire for a source line: comments, a leading N word and a trailing
// *checksum (files exported with Marlin framing) removed.
std::string wireCommand(const QByteArray& line) {
    std::string c = cleanCommand(std::string_view(line.constData(), std::size_t(line.size())));
    if (!c.empty() && (c[0] == 'N' || c[0] == 'n') && c.size() > 1 && std::isdigit(static_cast<unsigned char>(c[1]))) {
        std::size_t i = 1;
        while (i < c.size() && std::isdigit(static_cast<unsigned char>(c[i])))
            ++i;
        while (i < c.size() && c[i] == ' ')
            ++i;
        c.erase(0, i);
    }
    if (const std::size_t star = c.rfind('*'); star != std::string::npos)
        c.erase(star);
    while (!c.empty() && c.back() == ' ')
        c.pop_back();
    return c;
}

// A command the firmware runs only once the moves before it have ended (so its planner drains):
// M400 and M18/M84 (which wait for the runners to settle as well: Wait::Settled), G92 (Wait::Ended).
// G4 and G28 are program steps, JobTime knows them.
enum class Wait { None, Ended, Settled };
Wait waitsForMotion(const std::string& cmd) {
    if (cmd.size() < 2 || !std::isdigit(static_cast<unsigned char>(cmd[1])))
        return Wait::None;
    const char letter = char(std::toupper(static_cast<unsigned char>(cmd[0])));
    const long code = std::strtol(cmd.c_str() + 1, nullptr, 10);
    if (letter == 'G' && code == 92)
        return Wait::Ended;
    if (letter == 'M' && (code == 400 || code == 18 || code == 84))
        return Wait::Settled;
    return Wait::None;
}

QString shortText(const QByteArray& line) {
    QString t = QString::fromLatin1(line.left(80));
    for (QChar& ch : t)
        if (ch.unicode() < 0x20 || ch.unicode() >= 0x7F)
            ch = QLatin1Char('?');
    return line.size() > 80 ? t + QStringLiteral("...") : t;
}

int nonTextByte(const QByteArray& line) {
    for (qsizetype i = 0; i < line.size(); ++i) {
        const auto u = static_cast<unsigned char>(line[i]);
        if (!(u == '\t' || u == '\r' || (u >= 0x20 && u < 0x7F)))
            return int(i);
    }
    return -1;
}

// Why the firmware would refuse a wire command for its words alone, by the firmware's own rules
// (core/portable/command_rules.h): "field P: G4: dwell must be 0..3600 s"; empty when it passes.
QString firmwareRefusal(const std::string& cmd) {
    namespace rules = portable::rules;
    portable::Words w;
    const portable::ParseResult parsed = portable::parseWords(cmd.c_str(), w);
    if (parsed.error != portable::ParseError::None) {
        QString why = QStringLiteral("the firmware cannot read it: %1")
                          .arg(QLatin1String(portable::parseErrorText(parsed.error)));
        if (parsed.letter >= 0x20 && parsed.letter < 0x7F)
            why += QStringLiteral(" at '%1'").arg(QChar(parsed.letter));
        return why;
    }
    const QString command = QStringLiteral("%1%2").arg(QChar(w.letter)).arg(w.code);
    const rules::Refusal r = rules::wordRefusal(w);
    switch (r.rule) {
    case rules::Rule::None:
        return {};
    case rules::Rule::UnknownCommand:
        if (command == QLatin1String("G20"))
            return QStringLiteral("G20 (inches): the firmware works in millimetres only (G21)");
        return QStringLiteral("the firmware does not know %1").arg(command);
    case rules::Rule::UnexpectedWord:
        return QStringLiteral("field %1: not a parameter of %2 in the firmware").arg(QChar(r.field)).arg(command);
    case rules::Rule::Range:
        return QStringLiteral("field %1: %2").arg(QChar(r.field)).arg(QLatin1String(r.text));
    }
    return {};
}

// The modal state a wire command leaves (G90/G91, the motion G0..G3) and whether it is an arc:
// a G2/G3 word, or axis words while G2/G3 is the modal motion. Only what the firmware lacks (arcs)
// needs tracking here; core's parser does the geometry.
struct Modes {
    bool relative = false;
    int motion = -1;
};

bool scanArc(const std::string& c, Modes& modes) {
    bool axis = false, motionWord = false;
    for (std::size_t i = 0; i < c.size(); ++i) {
        const char letter = char(std::toupper(static_cast<unsigned char>(c[i])));
        if (letter < 'A' || letter > 'Z')
            continue;
        std::size_t j = i + 1;
        while (j < c.size() && c[j] == ' ')
            ++j;
        if (letter == 'G') {
            int code = 0;
            bool digits = false;
            while (j < c.size() && std::isdigit(static_cast<unsigned char>(c[j]))) {
                code = code * 10 + (c[j] - '0');
                digits = true;
                ++j;
            }
            const bool fraction = j < c.size() && c[j] == '.';
            if (digits && !fraction) {
                if (code <= 3) {
                    modes.motion = code;
                    motionWord = true;
                } else if (code == 90) {
                    modes.relative = false;
                } else if (code == 91) {
                    modes.relative = true;
                }
            }
        } else if (letter == 'X' || letter == 'Y' || letter == 'Z' || letter == 'I' || letter == 'J' || letter == 'R') {
            axis = true;
        }
        i = j - 1;
    }
    return (modes.motion == 2 || modes.motion == 3) && (motionWord || axis);
}

// A number for a wire line: at most 4 decimals, no trailing zeros, never "-0".
std::string wireNumber(double v) {
    return formatNumber(v, 4);
}

} // namespace

std::unique_ptr<JobSource> JobSource::fromFile(const QString& path, QString* error) {
    auto s = std::make_unique<FileSource>(path);
    if (!s->openFile(error))
        return nullptr;
    s->name = path;
    return s;
}

std::unique_ptr<JobSource> JobSource::fromText(QByteArray text, QString name) {
    auto s = std::make_unique<TextSource>(std::move(text));
    s->name = std::move(name);
    return s;
}

// ---- the motion model and the per-line accounting ------------------------------------------------

struct JobParse {
    JobParse(const RobotProfile& profile, const Eigen::Vector3d& start, const JobModel& m, bool timed = false)
        : kin(profile), model(m), parser([&] {
              GcodeOptions o = gcodeOptionsFor(profile);
              o.startMm = start;
              o.keepComments = false;
              o.maxErrors = m.maxProblems;
              return o;
          }()),
          pos(start), home(homePositionMm(profile)) {
        if (timed && m.motion)
            time = std::make_shared<JobTime>(*m.motion, start, home);
    }

    struct LineCost {
        double pathMm = 0;
        QString problem;                      // the first problem of this line
        std::vector<std::string> arcCommands; // an arc: the G1 chords that go on the wire instead
    };

    // Parses one source line and costs (and, when checking, validates) its steps.
    LineCost line(const QByteArray& text, bool check) {
        LineCost cost;
        const bool arc = scanArc(wireCommand(text), modes);
        const Eigen::Vector3d arcStart = pos;
        const std::size_t errorsBefore = parser.errorCount();
        parser.feed(std::string_view(text.constData(), std::size_t(text.size())));
        parser.feed("\n");
        if (check && parser.errorCount() > errorsBefore && !parser.errors().empty() &&
            parser.errors().size() > storedErrors) {
            const GcodeError& e = parser.errors().back();
            cost.problem = QStringLiteral("column %1: %2").arg(e.column).arg(QString::fromStdString(e.reason));
        } else if (check && parser.errorCount() > errorsBefore) {
            cost.problem = QStringLiteral("G-code error");
        }
        storedErrors = parser.errors().size();
        parser.drainInto(steps);
        if (time) {
            for (const Step& s : steps.steps)
                time->add(s);
            if (const Wait w = waitsForMotion(wireCommand(text)); w != Wait::None)
                time->waitForMotion(w == Wait::Settled);
        }
        for (const Step& s : steps.steps) {
            switch (s.kind) {
            case StepKind::Move:
            case StepKind::PenDown:
            case StepKind::PenUp: {
                cost.pathMm += (s.target - pos).norm();
                if (check && cost.problem.isEmpty()) {
                    const ReachCheck end = kin.check(s.target);
                    if (!end.ok()) {
                        cost.problem = QStringLiteral("(%1, %2, %3) is outside the workspace: %4")
                                           .arg(s.target.x())
                                           .arg(s.target.y())
                                           .arg(s.target.z())
                                           .arg(QString::fromStdString(end.message));
                    } else if (kin.check(pos).ok()) {
                        const SegmentCheck seg = kin.checkSegment(pos, s.target);
                        if (!seg.ok)
                            cost.problem = QString::fromStdString(seg.message);
                    }
                }
                pos = s.target;
                break;
            }
            case StepKind::Home:
                pos = home;
                break;
            case StepKind::Dwell:
                break;
            case StepKind::GripperClose:
            case StepKind::GripperOpen:
                if (check && cost.problem.isEmpty() && !(s.angleDeg >= 0 && s.angleDeg <= 180))
                    cost.problem = QStringLiteral("gripper angle %1° is outside 0..180°").arg(s.angleDeg);
                break;
            case StepKind::Comment:
                break;
            }
        }
        if (arc)
            cost.arcCommands = chords(arcStart);
        steps.steps.clear();
        steps.texts.clear();
        return cost;
    }

    // The parser's chords of an arc as relative G1 moves (the G92 offsets cancel out in a
    // difference). Each delta is the difference of the rounded offsets from the arc's start, so
    // the rounding does not add up: the last chord ends on the rounded arc end. The program's
    // G90 is restored after them.
    std::vector<std::string> chords(const Eigen::Vector3d& start) const {
        std::vector<std::string> out;
        out.emplace_back("G91");
        Eigen::Vector3d sentMm(0, 0, 0);
        for (const Step& s : steps.steps) {
            if (!s.isMove())
                continue;
            const Eigen::Vector3d offset = s.target - start;
            std::string c = "G1";
            Eigen::Vector3d rounded;
            for (int k = 0; k < 3; ++k) {
                rounded[k] = std::round(offset[k] * 1e4) / 1e4;
                const double d = rounded[k] - sentMm[k];
                if (std::abs(d) >= 0.5e-4)
                    c += std::string(" ") + "XYZ"[k] + wireNumber(d);
            }
            sentMm = rounded;
            if (s.feedMmPerS > 0)
                c += " F" + wireNumber(s.feedMmPerS * 60);
            out.push_back(std::move(c));
        }
        if (!modes.relative)
            out.emplace_back("G90");
        return out;
    }

    Kinematics kin;
    JobModel model;
    GcodeParser parser;
    Program steps;
    Eigen::Vector3d pos, home;
    std::size_t storedErrors = 0;
    Modes modes;
    std::shared_ptr<JobTime> time; // the check's: the firmware's planner over the job
};

JobCheck validateJob(JobSource& source, const RobotProfile& profile, const Eigen::Vector3d& startMm,
                     const JobModel& model, const std::function<bool(quint64)>& progress) {
    JobCheck check;
    JobParse parse(profile, startMm, model, true);
    if (!parse.time)
        check.estimateUnknown = model.motionUnknown.isEmpty()
                                    ? QStringLiteral("the firmware's motion limits are not known")
                                    : model.motionUnknown;
    QByteArray line;
    quint64 lineNo = 0, nonText = 0, bytes = 0;
    auto problem = [&](quint64 n, const QByteArray& text, QString reason) {
        ++check.problemCount;
        if (check.problems.size() < model.maxProblems)
            check.problems.push_back({n, shortText(text), std::move(reason)});
    };
    while (source.next(line)) {
        ++lineNo;
        if (progress && lineNo % kCheckProgressLines == 0 && !progress(lineNo)) {
            check.fatal = QStringLiteral("%1: check cancelled at line %2").arg(source.name).arg(lineNo);
            check.sourceLines = lineNo;
            return check;
        }
        bytes += quint64(line.size()) + 1;
        const int bad = nonTextByte(line);
        if (bad >= 0) {
            nonText += quint64(std::count_if(line.begin(), line.end(), [](char c) {
                const auto u = static_cast<unsigned char>(c);
                return !(u == '\t' || u == '\r' || (u >= 0x20 && u < 0x7F));
            }));
            if (line.contains('\0') || nonText * 20 > bytes) {
                check.fatal = QStringLiteral("%1: not a G-code text file: binary data at line %2 (byte 0x%3)")
                                  .arg(source.name)
                                  .arg(lineNo)
                                  .arg(static_cast<unsigned char>(line[bad]), 2, 16, QLatin1Char('0'));
                check.sourceLines = lineNo;
                return check;
            }
            problem(lineNo, line,
                    QStringLiteral("non-text byte 0x%1 at column %2")
                        .arg(static_cast<unsigned char>(line[bad]), 2, 16, QLatin1Char('0'))
                        .arg(bad + 1));
            continue;
        }
        const std::string cmd = wireCommand(line);
        if (cmd.empty()) {
            parse.line(line, false);
            continue;
        }
        ++check.commands;
        if (cmd.size() > kMaxCommandBytes) {
            problem(lineNo, line,
                    QStringLiteral("%1 bytes without comments: longer than a wire line allows (%2)")
                        .arg(cmd.size())
                        .arg(kMaxCommandBytes));
            continue;
        }
        JobParse::LineCost cost = parse.line(line, true);
        if (!cost.arcCommands.empty()) // an arc goes as its chords (and the G91/G90 around them)
            check.commands += cost.arcCommands.size() - 1;
        else if (cost.problem.isEmpty()) // what goes on the wire as it is: the firmware's rules
            cost.problem = firmwareRefusal(cmd);
        check.pathMm += cost.pathMm;
        if (!cost.problem.isEmpty())
            problem(lineNo, line, cost.problem);
    }
    check.sourceLines = lineNo;
    if (parse.time) {
        parse.time->finish();
        check.estimatedS = parse.time->totalS();
        check.estimateKnown = true;
        check.homings = parse.time->homings();
        check.time = parse.time;
    }
    if (const QString e = source.error(); !e.isEmpty())
        check.fatal = e;
    else if (lineNo == 0 || check.commands == 0)
        check.fatal = QStringLiteral("%1: no commands in the file").arg(source.name);
    return check;
}

// ---- streaming -----------------------------------------------------------------------------------

JobStreamer::JobStreamer(RobotSession* session, QObject* parent) : QObject(parent), session_(session) {
    qRegisterMetaType<JobCheck>();
    qRegisterMetaType<JobProgress>();
    endTimer_.setSingleShot(true);
    connect(&endTimer_, &QTimer::timeout, this, &JobStreamer::finishEnd);
}

JobStreamer::~JobStreamer() {
    if (cancelCheck_)
        cancelCheck_->store(true);
    if (checkThread_) { // it stops within kCheckProgressLines lines
        checkThread_->wait();
        delete checkThread_;
    }
}

std::unique_ptr<JobSource> JobStreamer::openFile(const QString& path) {
    QString error;
    auto source = JobSource::fromFile(path, &error);
    if (!source) {
        check_ = JobCheck{};
        check_.fatal = error;
    }
    return source;
}

Result JobStreamer::runFile(const QString& path) {
    auto source = openFile(path);
    if (!source)
        return Result::failure(check_.fatal);
    return run(std::move(source));
}

Result JobStreamer::runText(const QByteArray& gcode, const QString& name) {
    return run(JobSource::fromText(gcode, name));
}

Result JobStreamer::runProgram(const Program& program, const QString& name) {
    GcodeWriteOptions o;
    o.header = true;
    return run(JobSource::fromText(QByteArray::fromStdString(toGcode(program, o)), name));
}

namespace {
QString refusalText(const JobCheck& check, const QString& name) {
    return check.fatal.isEmpty() ? QStringLiteral("%1: %2 line(s) refused before sending:\n%3")
                                       .arg(name)
                                       .arg(check.problemCount)
                                       .arg(check.text())
                                 : check.fatal;
}

// The source the check's worker read, handed on to the streaming (shared with the worker's
// closure until that is gone).
class SharedSource final : public JobSource {
public:
    explicit SharedSource(std::shared_ptr<JobSource> s) : s_(std::move(s)) { name = s_->name; }
    bool next(QByteArray& line) override { return s_->next(line); }
    bool rewind() override { return s_->rewind(); }
    QString error() const override { return s_->error(); }

private:
    std::shared_ptr<JobSource> s_;
};
} // namespace

JobModel JobStreamer::sessionModel() const {
    JobModel m = model_;
    m.motion = session_->machineMotion();
    m.motionUnknown = session_->machineMotionUnknown();
    return m;
}

Result JobStreamer::canStart() const {
    if (state_ == State::Streaming || state_ == State::Pausing || state_ == State::Paused ||
        state_ == State::Finishing || state_ == State::Checking)
        return Result::failure(QStringLiteral("a job is already running"));
    if (session_->state() != RobotState::Idle)
        return Result::failure(QStringLiteral("cannot start a job: the robot is %1")
                                   .arg(QLatin1String(robotStateName(session_->state()))));
    return Result::success();
}

Result JobStreamer::run(std::unique_ptr<JobSource> source) {
    if (Result r = canStart(); !r)
        return r;
    const RobotPosition& p = session_->position();
    const Eigen::Vector3d start =
        session_->positionKnown() ? Eigen::Vector3d(p.xMm, p.yMm, p.zMm) : homePositionMm(session_->profile());
    state_ = State::Checking;
    check_ = validateJob(*source, session_->profile(), start, sessionModel());
    if (!check_.ok()) {
        state_ = State::Idle;
        return Result::failure(refusalText(check_, source->name));
    }
    return beginStreaming(std::move(source), start);
}

Result JobStreamer::startFile(const QString& path) {
    auto source = openFile(path);
    if (!source)
        return Result::failure(check_.fatal);
    return start(std::move(source));
}

Result JobStreamer::start(std::unique_ptr<JobSource> source) {
    if (Result r = canStart(); !r)
        return r;
    const RobotPosition& p = session_->position();
    const Eigen::Vector3d from =
        session_->positionKnown() ? Eigen::Vector3d(p.xMm, p.yMm, p.zMm) : homePositionMm(session_->profile());
    state_ = State::Checking;
    check_ = JobCheck{};
    // The worker thread owns the source and writes only `result` and `linesRead`; this thread
    // reads them once the thread has finished (and the progress counter, atomically, meanwhile).
    auto cancel = std::make_shared<std::atomic<bool>>(false);
    auto linesRead = std::make_shared<std::atomic<quint64>>(0);
    auto result = std::make_shared<JobCheck>();
    std::shared_ptr<JobSource> src(std::move(source));
    cancelCheck_ = cancel;
    const quint64 runId = ++checkRun_;
    QThread* thread =
        QThread::create([cancel, linesRead, result, src, profile = session_->profile(), model = sessionModel(), from] {
            *result = validateJob(*src, profile, from, model, [&](quint64 lines) {
                linesRead->store(lines);
                return !cancel->load();
            });
        });
    auto* poll = new QTimer(this);
    connect(poll, &QTimer::timeout, this, [this, runId, linesRead, last = quint64(0)]() mutable {
        const quint64 n = linesRead->load();
        if (checkRun_ == runId && n != last) {
            last = n;
            emit checkProgress(n);
        }
    });
    poll->start(50);
    connect(thread, &QThread::finished, this, [this, thread, poll, runId, result, src, from] {
        poll->deleteLater();
        thread->deleteLater();
        if (checkThread_ == thread)
            checkThread_ = nullptr;
        if (checkRun_ != runId || state_ != State::Checking)
            return; // aborted meanwhile
        cancelCheck_.reset();
        check_ = std::move(*result);
        if (check_.ok() && session_->state() != RobotState::Idle)
            check_.fatal = QStringLiteral("cannot start a job: the robot is %1")
                               .arg(QLatin1String(robotStateName(session_->state())));
        if (!check_.ok()) {
            state_ = State::Idle;
            emit refused(check_);
            return;
        }
        if (Result r = beginStreaming(std::make_unique<SharedSource>(src), from); !r) {
            check_.fatal = r.message();
            emit refused(check_);
        }
    });
    checkThread_ = thread;
    thread->start();
    return Result::success();
}

Result JobStreamer::beginStreaming(std::unique_ptr<JobSource> source, const Eigen::Vector3d& start) {
    if (!source->rewind()) {
        state_ = State::Idle;
        return Result::failure(QStringLiteral("%1: cannot read it a second time").arg(source->name));
    }
    if (Result r = session_->beginJob(); !r) {
        state_ = State::Idle;
        return r;
    }
    source_ = std::move(source);
    parse_ = std::make_unique<JobParse>(session_->profile(), start, model_);
    progress_ = JobProgress{};
    progress_.linesTotal = check_.sourceLines;
    progress_.commandsTotal = check_.commands;
    progress_.pathTotalMm = check_.pathMm;
    progress_.etaS = check_.estimatedS;
    progress_.etaKnown = check_.estimateKnown;
    failure_.clear();
    sent_.clear();
    lineNo_ = 0;
    sourceDone_ = false;
    epilogueId_ = 0;
    wire_.clear();
    wireNumber_ = 0;
    reportedLine_ = 0;
    reportedPerMille_ = -1;
    executingDone_ = 0;
    ending_ = false;
    endReported_ = false;
    endTimer_.stop();
    clock_.start();
    for (const auto& c : sessionConns_)
        disconnect(c);
    sessionConns_.clear();
    sessionConns_ << connect(session_, &RobotSession::alarmRaised, this, [this](const AlarmInfo& a) {
        if (robotProgress_)
            endAfterStopReport(true, QStringLiteral("alarm %1 (%2)").arg(a.code, a.text));
        else
            fail(QStringLiteral("alarm %1 (%2) after source line %3").arg(a.code, a.text).arg(progress_.linesDone));
    });
    sessionConns_ << connect(session_, &RobotSession::linkInterrupted, this, [this](const QString& why) {
        emit linkWaiting(
            QStringLiteral("%1; waiting to resume after source line %2").arg(why).arg(progress_.linesDone));
    });
    sessionConns_ << connect(session_, &RobotSession::motionHeld, this, [this] {
        if (state_ != State::Pausing)
            return;
        state_ = State::Paused;
        emit paused();
    });
    sessionConns_ << connect(session_, &RobotSession::motionResumed, this, [this] {
        if ((state_ != State::Pausing && state_ != State::Paused) || !resumeSent_)
            return;
        resumeSent_ = false;
        state_ = resumeTo_;
        emit resumed();
        feed();
    });
    sessionConns_ << connect(session_, &RobotSession::disconnected, this, [this](const QString& why) {
        fail(QStringLiteral("link lost: %1; the firmware finished through source line %2")
                 .arg(why)
                 .arg(progress_.linesDone));
    });
    state_ = State::Streaming;
    // Lines already sent after one the firmware refuses must not run: the firmware skips them
    // (M1107 S1) until the job ends (M1107 S0).
    haltArmed_ = session_->firmware().haltOnRefusal;
    if (haltArmed_)
        session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_HALT_ON_REFUSAL " S1"));
    // After M1107 S1, so that the count is the job's commands alone. A firmware that reports the
    // line it executes numbers it in this count: then the progress is the robot's (a tag of our
    // own when the caller gave none).
    robotProgress_ = session_->firmware().jobLineCount && session_->firmware().execReport;
    if (robotProgress_ && jobTag_ == 0)
        jobTag_ = JobResumeStore::newTag();
    progress_.robotReported = robotProgress_;
    countTag_ = jobTag_;
    disconnect(execConn_);
    if (robotProgress_)
        execConn_ = connect(session_, &RobotSession::executionReported, this, &JobStreamer::onExecuted);
    counting_ = jobTag_ != 0 && session_->firmware().jobLineCount;
    if (counting_)
        session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_JOB_LINE_COUNT " S1 T%1").arg(jobTag_));
    jobTag_ = 0; // both for one job
    skip_ = skipCommands_;
    skipCommands_ = 0;
    skipped_ = 0;
    emit started(check_);
    feed();
    return Result::success();
}

void JobStreamer::disarmHalt() {
    if (counting_) { // first: the lines after it are no job's
        counting_ = false;
        if (session_->protocol() && session_->protocol()->state() == LineProtocol::State::Ready)
            session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_JOB_LINE_COUNT " S0"));
    }
    if (!haltArmed_)
        return;
    haltArmed_ = false;
    if (session_->protocol() && session_->protocol()->state() == LineProtocol::State::Ready)
        session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_HALT_ON_REFUSAL " S0"));
}

void JobStreamer::feed() {
    if (state_ != State::Streaming || ending_)
        return;
    LineProtocol* proto = session_->protocol();
    QByteArray line;
    while (!sourceDone_ && proto->queuedCount() < readAhead_) {
        if (!source_->next(line)) {
            sourceDone_ = true;
            break;
        }
        ++lineNo_;
        const std::string cmd = wireCommand(line);
        JobParse::LineCost cost = parse_->line(line, false);
        if (cmd.empty())
            continue;
        std::vector<std::string> commands;
        if (cost.arcCommands.empty())
            commands.push_back(cmd);
        else
            commands.swap(cost.arcCommands);
        for (std::size_t k = 0; k < commands.size(); ++k) {
            Sent s;
            s.line = lineNo_;
            s.lastOfLine = k + 1 == commands.size();
            s.pathMm = cost.pathMm / double(commands.size());
            if (skipped_ < skip_) { // ran before a resume: done, not sent again
                ++skipped_;
                ++progress_.commandsDone;
                progress_.linesDone = s.lastOfLine ? s.line : s.line - 1;
                progress_.lastConfirmedLine = s.line;
                progress_.pathDoneMm += s.pathMm;
                continue;
            }
            // The time the firmware may take over it (LineProtocol's bounds): its planned time
            // (the job's plan; 0: unknown), or for a homing the firmware's own limit.
            const double runS = commands[k].rfind("G28", 0) == 0
                                    ? portable::protocol::kHomingLimitMs / 1000.0
                                    : (check_.time ? check_.time->lineS(s.line) / double(commands.size()) : 0);
            s.id = session_->sendTracked(
                QString::fromStdString(commands[k]), [this](const CommandReply& r) { onReplied(r); }, runS);
            if (s.id == 0) {
                fail(QStringLiteral("line %1: cannot send: %2").arg(lineNo_).arg(proto->lastRefusal()));
                return;
            }
            sent_.push_back(s);
            if (robotProgress_)
                wire_.push_back(Wire{++wireNumber_, s.line, s.lastOfLine, s.pathMm, int(k), int(commands.size())});
        }
    }
    if (sourceDone_ && sent_.empty() && epilogueId_ == 0) {
        // Every line is in the firmware: wait until the moves are done.
        state_ = State::Finishing;
        epilogueId_ = session_->sendTracked(QStringLiteral("M400"), [this](const CommandReply& r) {
            if (ending_)
                return;
            if (state_ != State::Finishing &&
                !(resumeTo_ == State::Finishing && (state_ == State::Pausing || state_ == State::Paused)))
                return;
            if (state_ != State::Finishing) // held with nothing left to run: let the firmware go on
                session_->resumeJob();
            if (r.accepted)
                finishOk();
            else
                fail(QStringLiteral("waiting for the last moves: %1").arg(r.error));
        });
        if (robotProgress_ && epilogueId_ != 0) // counted too: the robot's last report may name it
            wire_.push_back(Wire{++wireNumber_, lineNo_, true, 0, 0, 0}); // no part of the last line's time
    }
}

void JobStreamer::onReplied(const CommandReply& reply) {
    if (sent_.empty() || sent_.front().id != reply.id)
        return;
    const Sent s = sent_.front();
    sent_.pop_front();
    if (ending_)
        return; // an alarm or an abort: the job ends with the robot's stop report (finishEnd)
    if (state_ == State::Aborted) {
        if (sent_.empty())
            emitProgress();
        return;
    }
    if (state_ != State::Streaming && state_ != State::Pausing && state_ != State::Paused)
        return;
    if (!reply.accepted) {
        if (reply.error == QLatin1String("firmware restarted"))
            fail(QStringLiteral("the firmware restarted during the job: it had finished through source line %1; "
                                "home it and run the job again from line %2")
                     .arg(progress_.linesDone)
                     .arg(progress_.linesDone + 1));
        else
            fail(QStringLiteral("line %1: the firmware refused it: %2").arg(s.line).arg(reply.error));
        return;
    }
    progress_.lastConfirmedLine = s.line;
    if (robotProgress_) { // done is what the robot reports executed (onExecuted), not what it took
        feed();
        return;
    }
    ++progress_.commandsDone;
    // A line sent as several commands (an arc's chords) is done with its last one.
    progress_.linesDone = s.lastOfLine ? s.line : s.line - 1;
    progress_.pathDoneMm += s.pathMm;
    emitProgress();
    feed();
}

// The robot's report of the line it executes (Cap:EXEC_REPORT): the commands before it are done,
// and the part of it reported. Never backwards (a report behind the last changes nothing).
void JobStreamer::onExecuted(const ExecReport& r) {
    if (!robotProgress_ || r.tag != countTag_ || endReported_)
        return;
    const bool live = state_ == State::Streaming || state_ == State::Pausing || state_ == State::Paused ||
                      state_ == State::Finishing || ending_;
    if (!live)
        return;
    const bool ahead = r.line > reportedLine_ || (r.line == reportedLine_ && r.perMille >= reportedPerMille_);
    if (ahead) {
        reportedLine_ = r.line;
        reportedPerMille_ = r.perMille;
        while (!wire_.empty() && (wire_.front().number < r.line || (wire_.front().number == r.line && r.finished()))) {
            const Wire& w = wire_.front();
            ++progress_.commandsDone;
            progress_.linesDone = w.lastOfLine ? w.line : w.line - 1;
            progress_.pathDoneMm += w.pathMm;
            wire_.pop_front();
        }
        progress_.pathExecutingMm = 0;
        executingDone_ = 0;
        progress_.executingLine = 0;
        if (!wire_.empty() && wire_.front().number == r.line) {
            const Wire& w = wire_.front();
            const double part = r.perMille / 1000.0;
            progress_.pathExecutingMm = w.pathMm * part;
            // An arc's chords share their line; the closing M400 (parts 0) comes after all of it.
            executingDone_ = w.parts > 0 ? (w.part + part) / w.parts : 1.0;
            progress_.executingLine = w.line;
        }
    }
    if (ending_ && (r.event == ExecReport::Event::Stopped || r.event == ExecReport::Event::Alarm)) {
        endReported_ = true;
        emitProgress();
        finishEnd();
        return;
    }
    emitProgress();
}

// Where the robot stopped, by its last report.
QString JobStreamer::stoppedWhere() const {
    if (reportedPerMille_ < 0)
        return QStringLiteral("the robot did not report where it stopped (done through source line %1 by the last "
                              "word from it)")
            .arg(progress_.linesDone);
    if (progress_.executingLine != 0)
        return QStringLiteral("the robot stopped in source line %1 (%2 % of it done)")
            .arg(progress_.executingLine)
            .arg(reportedPerMille_ / 10.0, 0, 'f', 1);
    if (progress_.linesDone == 0)
        return QStringLiteral("the robot stopped before it ran any line of the job");
    return QStringLiteral("the robot stopped after source line %1").arg(progress_.linesDone);
}

void JobStreamer::endAfterStopReport(bool alarm, const QString& prefix) {
    if (ending_)
        return;
    ending_ = true;
    endAlarm_ = alarm;
    if (alarm && session_->protocol())
        session_->protocol()->dropQueued(); // the firmware refuses them now
    endPrefix_ = prefix;
    endTimer_.start(3000);
}

void JobStreamer::finishEnd() {
    if (!ending_)
        return;
    endTimer_.stop();
    ending_ = false;
    endReported_ = true;
    const QString why = QStringLiteral("%1: %2").arg(endPrefix_, stoppedWhere());
    if (endAlarm_) {
        fail(why);
        return;
    }
    disarmHalt();
    session_->endJob();
    source_.reset();
    failure_ = why;
    emit aborted(why);
}

void JobStreamer::emitProgress() {
    progress_.elapsedS = clock_.isValid() ? clock_.elapsed() / 1000.0 : 0;
    if (!robotProgress_ && sourceDone_ && sent_.empty())
        progress_.linesDone = progress_.linesTotal;
    // The robot's time from where it is by its own report (the line it executes and how far), or
    // else from the first line the firmware has not confirmed (its planner and command buffer may
    // still hold earlier ones).
    const std::optional<double> left = progress_.executingLine != 0
                                           ? remainingS(progress_.executingLine, executingDone_)
                                           : remainingS(progress_.linesDone + 1);
    progress_.etaKnown = left.has_value();
    progress_.etaS = left.value_or(0);
    emit progressed(progress_);
}

QString jobTimeText(const JobCheck& check) {
    if (!check.estimateKnown)
        return QStringLiteral("time unknown: %1").arg(check.estimateUnknown);
    QString t = QStringLiteral("about %1").arg(QString::fromStdString(formatDuration(check.estimatedS)));
    if (check.homings > 0)
        t +=
            QStringLiteral(" plus %1 (not estimated)")
                .arg(check.homings == 1 ? QStringLiteral("1 homing") : QStringLiteral("%1 homings").arg(check.homings));
    return t;
}

std::optional<double> JobStreamer::remainingS(quint64 fromLine, double lineDone) const {
    if (!check_.time)
        return std::nullopt;
    return check_.time->remainingS(fromLine, lineDone);
}

void JobStreamer::finishOk() {
    state_ = State::Done;
    // M400's ok: the robot finished every move.
    progress_.linesDone = progress_.linesTotal;
    progress_.commandsDone = progress_.commandsTotal;
    progress_.pathDoneMm = progress_.pathTotalMm;
    progress_.pathExecutingMm = 0;
    progress_.executingLine = 0;
    executingDone_ = 0;
    wire_.clear();
    emitProgress();
    for (const auto& c : sessionConns_)
        disconnect(c);
    disarmHalt();
    session_->endJob();
    source_.reset();
    emit finished(progress_);
}

void JobStreamer::fail(const QString& reason) {
    if (state_ == State::Failed || state_ == State::Done || state_ == State::Aborted)
        return;
    state_ = State::Failed;
    failure_ = reason;
    ending_ = false;
    endTimer_.stop();
    for (const auto& c : sessionConns_)
        disconnect(c);
    if (session_->protocol())
        session_->protocol()->dropQueued();
    disarmHalt();
    session_->endJob();
    source_.reset();
    emit failed(reason);
}

Result JobStreamer::pause() {
    if (state_ != State::Streaming && state_ != State::Finishing)
        return Result::failure(QStringLiteral("cannot pause: no job is streaming"));
    if (Result r = session_->pauseJob(); !r)
        return r;
    resumeTo_ = state_;
    resumeSent_ = false;
    state_ = State::Pausing;
    emit pausing();
    return Result::success();
}

Result JobStreamer::resume() {
    if (state_ != State::Pausing && state_ != State::Paused)
        return Result::failure(QStringLiteral("cannot resume: no job is paused"));
    if (Result r = session_->resumeJob(); !r)
        return r;
    resumeSent_ = true; // Streaming again when the firmware reports it took the resume
    return Result::success();
}

Result JobStreamer::abort() {
    if (state_ == State::Checking && cancelCheck_) { // an asynchronous check: nothing was sent
        cancelCheck_->store(true);
        cancelCheck_.reset();
        ++checkRun_;
        state_ = State::Aborted;
        failure_ = QStringLiteral("aborted while checking the job");
        emit aborted(failure_);
        return Result::success();
    }
    if (state_ != State::Streaming && state_ != State::Pausing && state_ != State::Paused && state_ != State::Finishing)
        return Result::failure(QStringLiteral("cannot abort: no job is running"));
    state_ = State::Aborted;
    for (const auto& c : sessionConns_)
        disconnect(c);
    session_->quickStop();
    if (robotProgress_) { // aborted() names the line once the robot reported where it stopped
        endAfterStopReport(false, QStringLiteral("aborted"));
        return Result::success();
    }
    disarmHalt();
    session_->endJob();
    source_.reset();
    const QString why = QStringLiteral("aborted after source line %1").arg(progress_.linesDone);
    failure_ = why;
    emit aborted(why);
    return Result::success();
}

} // namespace delta::device
