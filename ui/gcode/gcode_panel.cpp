// GcodePanel: generate / edit / validate G-code and drive the JobStreamer; shows progress, ETA and
// the running line.
#include "ui/gcode/gcode_panel.h"

#include "core/base/atomic_file.h"
#include "core/base/number_format.h"
#include "core/program/gcode_parser.h"
#include "core/program/program_validation.h"
#include "device/job_start.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"
#include "ui/common/message_label.h"
#include "ui/gcode/gcode_editor.h"
#include "ui/gcode/gcode_highlighter.h"
#include "ui/sketch/sketch_document.h"

#include <QAction>
#include <QFile>
#include <QFileInfo>
#include <QLabel>
#include <QListWidget>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QSplitter>
#include <QToolBar>
#include <QVBoxLayout>

#include <algorithm>
#include <utility>

namespace delta::ui {

namespace {
QString formatDuration(double seconds) {
    return QString::fromStdString(delta::formatDuration(seconds));
}
} // namespace

GcodePanel::GcodePanel(device::RobotSession* session, device::JobStreamer* streamer, SketchModel* sketch,
                       const RobotProfile& profile, QWidget* parent)
    : QWidget(parent), session_(session), streamer_(streamer), sketch_(sketch), profile_(profile),
      editor_(new GcodeEditor(this)), errors_(new QListWidget(this)), progress_(new QProgressBar(this)),
      eta_(new QLabel(this)), summary_(new MessageLabel(2, this)), jobOptions_(new QLabel(this)),
      homeFirst_(new device::HomeFirst(session, this)) {
    eta_->setObjectName(QStringLiteral("jobEta"));
    setObjectName(QStringLiteral("gcodePanel"));
    new GcodeHighlighter(editor_->document());
    editor_->setObjectName(QStringLiteral("gcodeEditor"));
    errors_->setObjectName(QStringLiteral("gcodeErrors"));
    progress_->setObjectName(QStringLiteral("jobProgress"));
    eta_->setObjectName(QStringLiteral("jobEta"));
    summary_->setObjectName(QStringLiteral("jobSummary"));
    jobOptions_->setObjectName(QStringLiteral("jobOptions"));
    jobOptions_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
    progress_->setRange(0, 1000);
    progress_->setValue(0);
    progress_->setFormat(QStringLiteral("%p%"));

    createActions();
    buildLayout();
    connectJob();
    showJobOptions({});
    connect(session_, &device::RobotSession::stateChanged, this, &GcodePanel::updateActions);
    updateActions();
}

void GcodePanel::createActions() {
    const auto make = [this](const QString& text, const QKeySequence& key, const QString& name, const QString& tip) {
        auto* a = new QAction(text, this);
        a->setObjectName(name);
        a->setShortcut(key);
        a->setToolTip(tip + QStringLiteral(" (") + key.toString(QKeySequence::NativeText) + QLatin1Char(')'));
        return a;
    };
    generate_ = make(tr("&Generate from sketch"), QKeySequence(tr("F5")), QStringLiteral("actionGenerate"),
                     tr("Generate G-code from the sketch"));
    validate_ = make(tr("&Validate"), QKeySequence(tr("F6")), QStringLiteral("actionValidate"),
                     tr("Check the G-code against the robot's workspace"));
    run_ = make(tr("&Run job"), QKeySequence(tr("F9")), QStringLiteral("actionRun"), tr("Validate and send the job"));
    pause_ = make(tr("&Pause"), QKeySequence(tr("F10")), QStringLiteral("actionPause"), tr("Pause the job"));
    resume_ = make(tr("Re&sume"), QKeySequence(tr("F11")), QStringLiteral("actionResume"), tr("Resume the job"));
    abort_ = make(tr("&Abort"), QKeySequence(tr("Ctrl+.")), QStringLiteral("actionAbort"),
                  tr("Abort the job: motion stops, the queue is flushed"));
    paperHeight_ =
        make(tr("Set this as the &paper height"), QKeySequence(tr("Ctrl+Shift+P")), QStringLiteral("actionPaperHeight"),
             tr("The robot's reported Z (jog it onto the paper first) becomes the file's Z 0"));
    connect(paperHeight_, &QAction::triggered, this, &GcodePanel::setPaperHeightHere);
    connect(generate_, &QAction::triggered, this, &GcodePanel::generateFromSketch);
    connect(validate_, &QAction::triggered, this, &GcodePanel::validateProgram);
    connect(run_, &QAction::triggered, this, &GcodePanel::runJob);
    const auto report = [this](const device::Result& r) {
        if (!r) {
            summary_->setMessage(r.message());
            emit message(r.message());
        }
        updateActions();
    };
    connect(pause_, &QAction::triggered, this, [this, report] { report(streamer_->pause()); });
    connect(resume_, &QAction::triggered, this, [this, report] { report(streamer_->resume()); });
    connect(abort_, &QAction::triggered, this, [this, report] { report(streamer_->abort()); });
}

void GcodePanel::buildLayout() {
    auto* bar = new QToolBar(this);
    bar->setToolButtonStyle(Qt::ToolButtonTextOnly);
    bar->addAction(generate_);
    bar->addAction(validate_);
    bar->addSeparator();
    bar->addAction(run_);
    bar->addAction(pause_);
    bar->addAction(resume_);
    bar->addAction(abort_);
    bar->addSeparator();
    bar->addAction(paperHeight_);

    // Both scroll: small minimum heights keep the dock (and the window) short on a laptop.
    editor_->setMinimumHeight(48);
    errors_->setMinimumHeight(36);
    auto* split = new QSplitter(Qt::Vertical, this);
    split->addWidget(editor_);
    split->addWidget(errors_);
    split->setStretchFactor(0, 4);
    split->setStretchFactor(1, 1);
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(2, 2, 2, 2);
    layout->addWidget(bar);
    layout->addWidget(split, 1);
    layout->addWidget(summary_);
    auto* progressRow = new QHBoxLayout;
    progressRow->addWidget(progress_, 1);
    progressRow->addWidget(eta_);
    progressRow->addWidget(jobOptions_, 1); // one line, no taller dock: the whole text is its tool tip
    layout->addLayout(progressRow);
}

void GcodePanel::connectJob() {
    connect(homeFirst_, &device::HomeFirst::ready, this, [this] {
        updateActions();
        streamJob(std::exchange(pendingGenerated_, QString()));
    });
    connect(homeFirst_, &device::HomeFirst::failed, this, [this](const QString& why) {
        pendingGenerated_.clear();
        summary_->setMessage(tr("Not run: %1").arg(why));
        emit message(summary_->message());
        updateActions();
    });
    connect(errors_, &QListWidget::itemActivated, this, &GcodePanel::errorClicked);
    connect(errors_, &QListWidget::itemClicked, this, &GcodePanel::errorClicked);
    connect(editor_, &QPlainTextEdit::textChanged, this, [this] {
        if (!editor_->isReadOnly())
            editor_->setErrorLines({});
    });
    connect(streamer_, &device::JobStreamer::started, this, [this] {
        summary_->setMessage(tr("Running…"));
        updateActions();
    });
    connect(streamer_, &device::JobStreamer::progressed, this, &GcodePanel::onProgress);
    connect(streamer_, &device::JobStreamer::pausing, this, [this] {
        summary_->setText(tr("Pausing…"));
        updateActions();
    });
    connect(streamer_, &device::JobStreamer::paused, this, [this] {
        summary_->setMessage(tr("Paused."));
        updateActions();
    });
    // The program's pause and messages (M0/M1, M117), as the robot reaches them.
    connect(streamer_, &device::JobStreamer::programPaused, this,
            [this](quint64 line, const QString& code, const QString& text) {
                const QString said =
                    text.isEmpty()
                        ? tr("Paused by the program (%1, line %2): Resume goes on.").arg(code).arg(line)
                        : tr("Paused by the program (%1, line %2): %3 — Resume goes on.").arg(code).arg(line).arg(text);
                summary_->setMessage(said);
                emit message(said);
                updateActions();
            });
    connect(streamer_, &device::JobStreamer::programMessage, this, [this](quint64 line, const QString& text) {
        const QString said = tr("Line %1: %2").arg(line).arg(text);
        summary_->setMessage(said);
        emit message(said);
    });
    connect(streamer_, &device::JobStreamer::resumed, this, [this] {
        summary_->setMessage(tr("Running…"));
        updateActions();
    });
    const auto ended = [this](const QString& text) {
        summary_->setMessage(text);
        emit message(text);
        updateActions();
    };
    // A job that did not finish: no time is left to count; the bar and the marked line stay where
    // the robot stopped, and the label names that line.
    const auto stopped = [this, ended](const QString& text) {
        const device::JobProgress& p = streamer_->progress();
        const quint64 line = p.robotReported ? p.executingLine : p.lastConfirmedLine;
        eta_->setText(line > 0 ? tr("stopped in line %1 of %2").arg(line).arg(p.linesTotal) : tr("stopped"));
        ended(text);
    };
    connect(streamer_, &device::JobStreamer::finished, this, [this, ended](const device::JobProgress& p) {
        onProgress(p);
        editor_->setExecutingLine(0);
        ended(tr("Job finished in %1.").arg(formatDuration(p.elapsedS)));
    });
    connect(streamer_, &device::JobStreamer::failed, this,
            [stopped](const QString& why) { stopped(tr("Job failed: %1").arg(why)); });
    connect(streamer_, &device::JobStreamer::aborted, this,
            [stopped](const QString& why) { stopped(tr("Job aborted: %1").arg(why)); });
    connect(streamer_, &device::JobStreamer::linkWaiting, this,
            [this](const QString& why) { summary_->setMessage(why); });
}

QList<QAction*> GcodePanel::menuActions() const {
    return {generate_, validate_, run_, pause_, resume_, abort_};
}
QList<QAction*> GcodePanel::toolBarActions() const {
    return {run_, pause_, resume_, abort_};
}

QString GcodePanel::text() const {
    return editor_->toPlainText();
}

void GcodePanel::setText(const QString& gcode) {
    editor_->setPlainText(gcode);
    editor_->setErrorLines({});
    errors_->clear();
    summary_->setMessage(QString());
}

bool GcodePanel::loadFile(const QString& path, QString* error) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly | QIODevice::Text)) {
        *error = tr("%1: cannot open: %2").arg(path, f.errorString());
        return false;
    }
    setText(QString::fromUtf8(f.readAll()));
    source_ = QFileInfo(path).fileName();
    validateProgram();
    return true;
}

bool GcodePanel::saveFile(const QString& path, QString* error) const {
    const std::string why = saveFileAtomically(path.toStdString(), text().toUtf8().toStdString());
    if (!why.empty()) {
        *error = QString::fromStdString(why);
        return false;
    }
    return true;
}

bool GcodePanel::generateFromSketch() {
    const SketchGcode g = sketchToGcode(*sketch_, profile_);
    if (!g.errors.isEmpty()) {
        showErrors(g.errors, {});
        summary_->setMessage(tr("The sketch cannot become a job yet."));
        return false;
    }
    setText(g.gcode);
    source_ = tr("sketch");
    return validateProgram();
}

device::JobStart GcodePanel::jobStart() const {
    std::unique_ptr<device::JobSource> source = device::JobSource::fromText(text().toUtf8(), source_);
    return device::jobStart(*session_, source.get());
}

void GcodePanel::showCheck(const device::JobCheck& check) {
    QStringList messages;
    QList<int> lines;
    if (!check.fatal.isEmpty()) {
        messages << check.fatal;
        lines << 0;
    }
    for (const device::JobProblem& problem : check.problems) {
        messages << problem.reason;
        lines << int(problem.line);
    }
    if (check.problemCount > check.problems.size())
        messages << tr("… and %n more", nullptr, int(check.problemCount - check.problems.size()));
    showErrors(messages, lines);
    showJobOptions(check);
    if (check.ok())
        summary_->setMessage(tr("%n command(s), path %1 mm, %2", nullptr, int(check.commands))
                                 .arg(check.pathMm, 0, 'f', 0)
                                 .arg(device::jobTimeText(check)));
    else
        summary_->setMessage(
            tr("%n problem(s): the job cannot run.", nullptr, int(qMax<quint64>(1, check.problemCount))));
}

// The options in effect (the pen mapping, the paper height) and, after a check, what it ignored and mapped.
void GcodePanel::showJobOptions(const device::JobCheck& check) {
    const CamOptions& cam = streamer_->model().cam;
    QString t = tr("Pen: %1").arg(QString::fromStdString(cam.tool.describe()));
    t += cam.paperZMm ? tr("; paper height Z %1 mm").arg(*cam.paperZMm, 0, 'f', 2) : tr("; no paper height set");
    if (const QString report = check.camText(); !report.isEmpty())
        t += QStringLiteral("; ") + QString(report).replace(QLatin1Char('\n'), QStringLiteral("; "));
    jobOptions_->setText(t);
    jobOptions_->setToolTip(t);
}

// The robot's reported Z (homed) becomes the file's Z 0; unknown is refused, never taken as 0.
void GcodePanel::setPaperHeightHere() {
    const device::JobStart at = device::jobStart(*session_);
    if (!at.positionMm) {
        summary_->setMessage(tr("Cannot set the paper height: %1.").arg(at.why));
        emit message(summary_->message());
        return;
    }
    streamer_->setPaperHeight(at.positionMm->z());
    showJobOptions(streamer_->lastCheck());
    summary_->setMessage(tr("Paper height set: Z %1 mm (the robot's reported position) is the file's Z 0.")
                             .arg(at.positionMm->z(), 0, 'f', 2));
    emit message(summary_->message());
}

bool GcodePanel::validateProgram() {
    std::unique_ptr<device::JobSource> source = device::JobSource::fromText(text().toUtf8(), source_);
    device::JobModel model = streamer_->model(); // the job's options (tool mapping, paper height) are the streamer's
    model.motion = session_->machineMotion();
    model.motionUnknown = session_->machineMotionUnknown();
    const device::JobStart from = device::jobStart(*session_, source.get());
    device::JobCheck check = device::validateJob(*source, profile_, from.checkFromMm, model);
    check.startNote = from.note();
    showCheck(check);
    qsizetype moves = -1;
    if (check.fatal.isEmpty()) {
        GcodeOptions options = gcodeOptionsFor(profile_);
        options.startMm = from.checkFromMm;
        options.keepComments = false;
        const GcodeParse parse = parseGcode(text().toStdString(), options);
        if (parse.ok()) {
            moves = std::count_if(parse.program.steps.begin(), parse.program.steps.end(),
                                  [](const Step& st) { return st.isMove(); });
            emit programChanged(parse.program);
        }
    }
    // The answer, good or bad, also in the status bar: F6 on a good job must say so.
    if (check.ok() && moves >= 0)
        summary_->setMessage(tr("No problems: %1, %2 mm, %3")
                                 .arg(moves == 1 ? tr("1 move") : tr("%1 moves").arg(moves))
                                 .arg(check.pathMm, 0, 'f', 0)
                                 .arg(device::jobTimeText(check)) +
                             (check.startNote.isEmpty() ? QString() : QStringLiteral("; ") + check.startNote));
    emit message(summary_->message());
    return check.ok();
}

bool GcodePanel::runJob() {
    progress_->setValue(0);
    // An empty editor and a sketch to draw (the first start: the example is loaded): the job is
    // the sketch's, generated now, and the user is told so.
    QString generated;
    if (editorHasNoCommands() && sketch_ && !sketch_->shapes().empty()) {
        if (!generateFromSketch())
            return false;
        generated = tr("The editor was empty: generated the G-code from the sketch. ");
    }
    // Not homed (or its position unknown) and the job does not home it before it moves: homed first, once the
    // user says so, and once the check from where the homing puts it passed (a refused job homes nothing).
    const device::JobStart from = jobStart();
    if (from.homeFirst && session_->state() == device::RobotState::Idle) {
        const device::Result checked =
            streamer_->checkText(text().toUtf8(), source_.isEmpty() ? tr("editor") : source_);
        showCheck(streamer_->lastCheck());
        if (!checked) {
            summary_->setMessage(generated + checked.message());
            emit message(generated + checked.message().section(QLatin1Char('\n'), 0, 0));
            return false;
        }
        askHomeFirst(from, generated);
        return true;
    }
    return streamJob(generated);
}

void GcodePanel::askHomeFirst(const device::JobStart& from, const QString& generated) {
    auto* box = new QMessageBox(QMessageBox::Question, tr("Home the robot first?"),
                                tr("The job cannot start yet: %1. Home it now (G28), then run the job from the "
                                   "position it reports?")
                                    .arg(from.why),
                                QMessageBox::Cancel, this);
    box->setObjectName(QStringLiteral("homeFirstQuestion"));
    box->addButton(tr("Home and run"), QMessageBox::AcceptRole)->setObjectName(QStringLiteral("homeAndRun"));
    box->setAttribute(Qt::WA_DeleteOnClose);
    connect(box, &QMessageBox::finished, this, [this, box, generated, why = from.why] {
        const bool yes = box->buttonRole(box->clickedButton()) == QMessageBox::AcceptRole;
        if (!yes) {
            summary_->setMessage(tr("Not run: %1 (nothing sent).").arg(why));
            return;
        }
        if (const device::Result r = homeFirst_->start(); !r) {
            summary_->setMessage(tr("Cannot home: %1").arg(r.message()));
            emit message(summary_->message());
            return;
        }
        summary_->setMessage(tr("Homing before the job…"));
        pendingGenerated_ = generated;
        updateActions();
    });
    box->open();
}

bool GcodePanel::streamJob(const QString& generated) {
    const device::Result r = streamer_->runText(text().toUtf8(), source_.isEmpty() ? tr("editor") : source_);
    showCheck(streamer_->lastCheck());
    if (!r) {
        summary_->setMessage(generated + r.message());
        emit message(generated + r.message().section(QLatin1Char('\n'), 0, 0));
        return false;
    }
    summary_->setMessage(generated + tr("Running…"));
    if (!generated.isEmpty())
        emit message(generated);
    return true;
}

bool GcodePanel::editorHasNoCommands() const {
    const QStringList lines = text().split(QLatin1Char('\n'));
    return std::all_of(lines.begin(), lines.end(), [](const QString& line) {
        const QString code = line.section(QLatin1Char(';'), 0, 0).trimmed();
        return code.isEmpty() || code.startsWith(QLatin1Char('('));
    });
}

void GcodePanel::showErrors(const QStringList& errors, const QList<int>& lines) {
    errors_->clear();
    QSet<int> marked;
    for (int i = 0; i < errors.size(); ++i) {
        const int line = lines.value(i, 0);
        auto* item = new QListWidgetItem(line > 0 ? tr("line %1: %2").arg(line).arg(errors[i]) : errors[i], errors_);
        item->setData(Qt::UserRole, line);
        item->setForeground(QColor(0xb0, 0x18, 0x18));
        if (line > 0)
            marked.insert(line);
    }
    editor_->setErrorLines(marked);
}

void GcodePanel::errorClicked(QListWidgetItem* item) {
    const int line = item->data(Qt::UserRole).toInt();
    if (line > 0)
        editor_->goToLine(line);
}

void GcodePanel::onProgress(const device::JobProgress& p) {
    progress_->setValue(int(p.fraction() * 1000 + 0.5));
    // The robot's own report when it gives one (the line it executes); else the last line the
    // firmware has taken (its planner runs up to 8 moves behind it).
    const QString left = p.etaKnown ? tr("%1 left").arg(formatDuration(p.etaS)) : tr("time left unknown");
    if (p.robotReported && p.executingLine > 0)
        eta_->setText(tr("line %1 of %2, %3").arg(p.executingLine).arg(p.linesTotal).arg(left));
    else
        eta_->setText(left);
    const quint64 line = p.robotReported ? p.executingLine : p.lastConfirmedLine;
    if (line > 0)
        editor_->setExecutingLine(int(line));
}

void GcodePanel::updateActions() {
    using JS = device::JobStreamer::State;
    const JS js = streamer_->state();
    const bool running = js == JS::Checking || js == JS::Streaming || js == JS::Finishing;
    const bool paused = js == JS::Pausing || js == JS::Paused;
    const bool idle = !running && !paused && !homeFirst_->running();
    const bool connected = session_->state() != device::RobotState::Disconnected;
    run_->setEnabled(idle && connected);
    pause_->setEnabled(running);
    resume_->setEnabled(paused);
    abort_->setEnabled(running || paused);
    generate_->setEnabled(idle);
    paperHeight_->setEnabled(idle && connected);
    editor_->setReadOnly(!idle);
}

} // namespace delta::ui
