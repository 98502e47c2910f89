// JobResumeStore: the per-job resume record as a small JSON file (its fields read and written by
// core/program/job_resume_record), written atomically.
#include "device/job_resume.h"

#include "core/program/job_resume_record.h"

#include <QCryptographicHash>
#include <QDir>
#include <QFile>
#include <QRandomGenerator>
#include <QSaveFile>
#include <QStringList>

namespace delta::device {

JobResumeStore::JobResumeStore(QString dir) : dir_(dir.isEmpty() ? defaultDir() : std::move(dir)) {}

QString JobResumeStore::defaultDir() {
    QString base = qEnvironmentVariable("XDG_STATE_HOME");
    if (base.isEmpty())
        base = QDir::homePath() + QStringLiteral("/.local/state");
    return base + QStringLiteral("/deltastudio/jobs");
}

Result JobResumeStore::hashFile(const QString& path, QByteArray& sha256Hex) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return Result::failure(QStringLiteral("%1: cannot open: %2").arg(path, f.errorString()));
    QCryptographicHash h(QCryptographicHash::Sha256);
    if (!h.addData(&f))
        return Result::failure(QStringLiteral("%1: cannot read: %2").arg(path, f.errorString()));
    sha256Hex = h.result().toHex();
    return Result::success();
}

quint16 JobResumeStore::newTag() {
    return quint16(QRandomGenerator::global()->bounded(1, 65536));
}

QString JobResumeStore::pathFor(const QByteArray& sha256Hex) const {
    return dir_ + QLatin1Char('/') + QString::fromLatin1(sha256Hex) + QStringLiteral(".json");
}

namespace {

JobResumeRecord fromFields(const JobResumeFields& f) {
    JobResumeRecord r;
    r.file = QString::fromStdString(f.file);
    r.sha256 = QByteArray::fromStdString(f.sha256);
    r.tag = f.tag;
    r.commandsBefore = f.commandsBefore;
    r.commandsTotal = f.commandsTotal;
    r.firmware = QString::fromStdString(f.firmware);
    r.previousTag = f.previousTag;
    r.previousCommandsBefore = f.previousCommandsBefore;
    return r;
}

JobResumeFields toFields(const JobResumeRecord& r) {
    JobResumeFields f;
    f.file = r.file.toStdString();
    f.sha256 = r.sha256.toStdString();
    f.tag = r.tag;
    f.commandsBefore = r.commandsBefore;
    f.commandsTotal = r.commandsTotal;
    f.firmware = r.firmware.toStdString();
    f.previousTag = r.previousTag;
    f.previousCommandsBefore = r.previousCommandsBefore;
    return f;
}

} // namespace

std::optional<JobResumeRecord> JobResumeStore::load(const QByteArray& sha256Hex, QString* error) const {
    QFile f(pathFor(sha256Hex));
    if (!f.exists())
        return std::nullopt;
    if (!f.open(QIODevice::ReadOnly)) {
        if (error)
            *error = QStringLiteral("%1: cannot open: %2").arg(f.fileName(), f.errorString());
        return std::nullopt;
    }
    const JobResumeRead read =
        readJobResumeRecord(f.readAll().toStdString(), f.fileName().toStdString(), sha256Hex.toStdString());
    if (!read.fields) {
        if (error) {
            QStringList problems;
            for (const Error& e : read.errors)
                problems << QString::fromStdString(e.toString());
            *error = problems.join(QStringLiteral("; ")) + QStringLiteral(" (not a valid resume record)");
        }
        return std::nullopt;
    }
    return fromFields(*read.fields);
}

Result JobResumeStore::save(const JobResumeRecord& r) const {
    if (!QDir().mkpath(dir_))
        return Result::failure(QStringLiteral("cannot create %1").arg(dir_));
    QSaveFile f(pathFor(r.sha256));
    if (!f.open(QIODevice::WriteOnly))
        return Result::failure(QStringLiteral("%1: cannot write: %2").arg(f.fileName(), f.errorString()));
    f.write(QByteArray::fromStdString(jobResumeRecordText(toFields(r))));
    if (!f.commit())
        return Result::failure(QStringLiteral("%1: cannot write: %2").arg(f.fileName(), f.errorString()));
    return Result::success();
}

void JobResumeStore::remove(const QByteArray& sha256Hex) const {
    QFile::remove(pathFor(sha256Hex));
}

} // namespace delta::device
