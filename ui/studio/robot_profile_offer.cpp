// The offer to use the connected robot's own geometry (robot_profile_offer.h).
#include "ui/studio/robot_profile_offer.h"

#include "device/robot_geometry.h"
#include "device/robot_session.h"

#include <QAction>
#include <QDir>
#include <QFileInfo>
#include <QLabel>
#include <QMainWindow>
#include <QToolBar>

namespace delta::ui {

RobotProfileOffer::RobotProfileOffer(device::RobotSession* session, QMainWindow* window, QString profilePath)
    : QObject(window), session_(session), profilePath_(std::move(profilePath)) {
    bar_ = new QToolBar(tr("Robot geometry"), window);
    bar_->setObjectName(QStringLiteral("robotProfileOffer"));
    bar_->setMovable(false);
    label_ = new QLabel(bar_);
    label_->setWordWrap(true);
    bar_->addWidget(label_);
    bar_->addAction(tr("Use it"), this, &RobotProfileOffer::use);
    bar_->addAction(tr("Dismiss"), this, &RobotProfileOffer::dismiss);
    window->addToolBarBreak(Qt::TopToolBarArea);
    window->addToolBar(Qt::TopToolBarArea, bar_);
    bar_->hide();
    connect(session_, &device::RobotSession::settingsAtConnectRead, this, &RobotProfileOffer::onSettings);
    connect(session_, &device::RobotSession::disconnected, this, &RobotProfileOffer::dismiss);
}

bool RobotProfileOffer::offered() const {
    return !bar_->isHidden();
}

QString RobotProfileOffer::text() const {
    return label_->text();
}

void RobotProfileOffer::onSettings(const QStringList& m503Lines) {
    if (session_->firmware().isDeltaStudio())
        return; // our firmware has no geometry of its own to offer
    const device::RobotGeometry g = device::robotGeometryFromReport(session_->firmware().firmwareName, m503Lines);
    if (!g.profile) {
        robot_.reset();
        label_->setText(tr("The robot's geometry could not be read, so moves are checked against the loaded profile "
                           "\"%1\": %2")
                            .arg(QString::fromStdString(session_->profile().name), g.why));
        bar_->actions().value(1)->setVisible(false); // nothing to use
        bar_->show();
        return;
    }
    if (!device::geometryDiffers(*g.profile, session_->profile()))
        return;
    robot_ = g.profile;
    label_->setText(tr("The connected robot reports a geometry that differs from the loaded profile \"%1\": %2. "
                       "Use it to check moves, jogs and jobs against the robot's own workspace.")
                        .arg(QString::fromStdString(session_->profile().name), g.summary()));
    bar_->actions().value(1)->setVisible(true);
    bar_->show();
}

void RobotProfileOffer::use() {
    if (!robot_)
        return;
    session_->setProfile(*robot_);
    QString saved;
    QDir().mkpath(QFileInfo(profilePath_).absolutePath());
    const std::string error = saveProfileFile(*robot_, profilePath_.toStdString());
    if (error.empty()) {
        saved = tr(" Saved as %1; the 3D view and the sketch still show the loaded profile (start DeltaStudio with "
                   "--profile %1 to show the robot's).")
                    .arg(profilePath_);
    } else {
        saved = tr(" It could not be saved (%1): the 3D view and the sketch keep the loaded profile.")
                    .arg(QString::fromStdString(error));
    }
    bar_->hide();
    emit used(tr("Moves, jogs and jobs are checked against the robot's own geometry.") + saved);
}

void RobotProfileOffer::dismiss() {
    bar_->hide();
}

} // namespace delta::ui
