// JobSource: a job's G-code lines from a file or from text, as a stream (core/program/job_check.h's JobLines), for
// the check and then the streaming.
#pragma once

#include "core/program/job_check.h"

#include <QByteArray>
#include <QString>

#include <memory>

namespace delta::device {

class JobSource : public JobLines {
public:
    // Null when the file cannot be opened (`error` says why: "<path>: cannot open: <reason>").
    static std::unique_ptr<JobSource> fromFile(const QString& path, QString* error);
    static std::unique_ptr<JobSource> fromText(QByteArray text, QString name);
    // The source another holder shares (the asynchronous check's worker hands it on to the streaming).
    static std::unique_ptr<JobSource> shared(std::shared_ptr<JobSource> source);
    QString displayName() const { return QString::fromStdString(name); }
};

} // namespace delta::device
