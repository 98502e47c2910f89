// GcodePanel: G-code generated from the sketch or opened from a file, its validation errors, and
// the job controls.
#pragma once

#include "core/profile/robot_profile.h"
#include "core/program/program.h"

#include <Eigen/Core>

#include <QList>
#include <QWidget>

class QAction;
class QLabel;
class QListWidget;
class QListWidgetItem;
class QProgressBar;

namespace delta::device {
class HomeFirst;
struct JobStart;
class RobotSession;
class JobStreamer;
struct JobProgress;
struct JobCheck;
} // namespace delta::device

namespace delta::ui {

class GcodeEditor;
class MessageLabel;
class SketchModel;

class GcodePanel : public QWidget {
    Q_OBJECT
public:
    GcodePanel(device::RobotSession* session, device::JobStreamer* streamer, SketchModel* sketch,
               const RobotProfile& profile, QWidget* parent = nullptr);

    QList<QAction*> menuActions() const;
    QList<QAction*> toolBarActions() const;
    QAction* generateAction() const { return generate_; }
    QAction* validateAction() const { return validate_; }
    QAction* runAction() const { return run_; }
    QAction* pauseAction() const { return pause_; }
    QAction* resumeAction() const { return resume_; }
    QAction* abortAction() const { return abort_; }
    // The robot's reported Z becomes the paper height (the file's Z 0) of the streamer's job options.
    QAction* paperHeightAction() const { return paperHeight_; }
    GcodeEditor* editor() const { return editor_; }
    QListWidget* errorList() const { return errors_; }
    QProgressBar* progressBar() const { return progress_; }

    QString text() const;
    void setText(const QString& gcode);
    bool loadFile(const QString& path, QString* error);
    bool saveFile(const QString& path, QString* error) const;

public slots:
    // Replaces the editor text with G-code generated from the sketch. False (and errors listed)
    // when the sketch cannot become a job.
    bool generateFromSketch();
    // Parses and checks the text against the profile; lists the problems. True when the job can
    // run.
    bool validateProgram();
    // Runs the job; a robot that is not homed (and a job that does not home it before it moves) is homed first once
    // the user agrees (the question "homeFirstQuestion"). True when the job started or waits for that answer.
    bool runJob();

signals:
    void message(const QString& text);
    // After each validation of the editor text that parses: the program as the job would run it
    // (from the robot's position, or home), with source lines matching the streamer's.
    void programChanged(const delta::Program& program);

private:
    void createActions(); // generate, validate, run, pause, resume, abort
    void buildLayout();   // tool bar, editor over errors, summary, progress
    void connectJob();    // the editor's errors and the streamer's progress and end
    void showErrors(const QStringList& errors, const QList<int>& lines);
    void errorClicked(QListWidgetItem* item);
    void updateActions();
    void onProgress(const device::JobProgress& progress);
    void showCheck(const device::JobCheck& check);
    void showJobOptions(const device::JobCheck& check);
    void setPaperHeightHere();
    device::JobStart jobStart() const; // of the editor's text on the session now
    // The question before a run on a robot that is not homed; its answer homes it (homeFirst_) and then streams.
    void askHomeFirst(const device::JobStart& from, const QString& generated);
    bool streamJob(const QString& generated);
    bool editorHasNoCommands() const;

    device::RobotSession* session_;
    device::JobStreamer* streamer_;
    SketchModel* sketch_;
    RobotProfile profile_;
    GcodeEditor* editor_;
    QListWidget* errors_;
    QProgressBar* progress_;
    QLabel* eta_;
    MessageLabel* summary_;
    QLabel* jobOptions_; // the pen mapping and paper height in effect, the check's ignored/mapped report
    QAction* generate_;
    QAction* validate_;
    QAction* run_;
    QAction* pause_;
    QAction* resume_;
    QAction* abort_;
    QAction* paperHeight_;
    QString source_; // file name or "sketch", for messages
    device::HomeFirst* homeFirst_;
    QString pendingGenerated_; // the note for a job generated from the sketch, while homing before it
};

} // namespace delta::ui
