// JobResumeStore: the per-job resume record as a small JSON file, written atomically.
#include "device/job_resume.h"

#include <QCryptographicHash>
#include <QDir>
#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QRandomGenerator>
#include <QSaveFile>

#include <algorithm>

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

std::optional<JobResumeRecord> JobResumeStore::load(const QByteArray& sha256Hex, QString* error) const {
    QFile f(pathFor(sha256Hex));
    if (!f.exists())
        return std::nullopt;
    if (!f.open(QIODevice::ReadOnly)) {
        if (error)
            *error = QStringLiteral("%1: cannot open: %2").arg(f.fileName(), f.errorString());
        return std::nullopt;
    }
    QJsonParseError pe;
    const QJsonObject o = QJsonDocument::fromJson(f.readAll(), &pe).object();
    JobResumeRecord r;
    r.file = o.value(QLatin1String("file")).toString();
    r.sha256 = o.value(QLatin1String("sha256")).toString().toLatin1();
    const double tag = o.value(QLatin1String("tag")).toDouble(-1);
    r.commandsBefore = quint64(o.value(QLatin1String("commandsBefore")).toDouble(-1));
    r.commandsTotal = quint64(o.value(QLatin1String("commandsTotal")).toDouble(-1));
    r.firmware = o.value(QLatin1String("firmware")).toString();
    r.previousTag = quint16(std::clamp(o.value(QLatin1String("previousTag")).toInt(0), 0, 65535));
    r.previousCommandsBefore = quint64(std::max(0.0, o.value(QLatin1String("previousCommandsBefore")).toDouble(0)));
    if (pe.error != QJsonParseError::NoError || r.sha256 != sha256Hex || !(tag >= 1 && tag <= 65535) ||
        o.value(QLatin1String("commandsBefore")).toDouble(-1) < 0) {
        if (error)
            *error = QStringLiteral("%1: not a valid resume record (%2)")
                         .arg(f.fileName(), pe.error != QJsonParseError::NoError
                                                ? pe.errorString()
                                                : QStringLiteral("fields missing or wrong"));
        return std::nullopt;
    }
    r.tag = quint16(tag);
    return r;
}

Result JobResumeStore::save(const JobResumeRecord& r) const {
    if (!QDir().mkpath(dir_))
        return Result::failure(QStringLiteral("cannot create %1").arg(dir_));
    QSaveFile f(pathFor(r.sha256));
    if (!f.open(QIODevice::WriteOnly))
        return Result::failure(QStringLiteral("%1: cannot write: %2").arg(f.fileName(), f.errorString()));
    const QJsonObject o{{"file", r.file},
                        {"sha256", QString::fromLatin1(r.sha256)},
                        {"tag", int(r.tag)},
                        {"commandsBefore", double(r.commandsBefore)},
                        {"commandsTotal", double(r.commandsTotal)},
                        {"firmware", r.firmware},
                        {"previousTag", int(r.previousTag)},
                        {"previousCommandsBefore", double(r.previousCommandsBefore)}};
    f.write(QJsonDocument(o).toJson());
    if (!f.commit())
        return Result::failure(QStringLiteral("%1: cannot write: %2").arg(f.fileName(), f.errorString()));
    return Result::success();
}

void JobResumeStore::remove(const QByteArray& sha256Hex) const {
    QFile::remove(pathFor(sha256Hex));
}

} // namespace delta::device
