// JobResumeStore: what `deltactl run` keeps on disk about a job in progress, so that a run cut off (a lost link, a
// killed deltactl) resumes exactly.
//
// One small JSON file per job, named by the SHA-256 of the job file's bytes (the same bytes resume,
// wherever the file is): the tag of the firmware's job line count (M1108) for the run in
// progress and how many of the job's commands ran before that run. The firmware's count is the
// truth of what ran since; this file only says which count is this job's and where it started.
#pragma once

#include "device/result.h"

#include <QByteArray>
#include <QString>

#include <optional>

namespace delta::device {

struct JobResumeRecord {
    QString file;               // the job file's absolute path when it ran (shown, not trusted)
    QByteArray sha256;          // hex of the file's bytes: the key
    quint16 tag = 0;            // M1108 S1 T<tag> of the run in progress
    quint64 commandsBefore = 0; // the job's commands that ran before that run (earlier resumes)
    quint64 commandsTotal = 0;  // the job's wire commands (arc chords one by one)
    QString firmware;           // FIRMWARE_NAME of the board it ran on
    // The run before (its tag and start), kept until the firmware has surely seen the new tag: a
    // deltactl killed between writing this record and sending M1108 S1 still resumes from it.
    quint16 previousTag = 0;
    quint64 previousCommandsBefore = 0;
};

class JobResumeStore {
public:
    // dir: where the files go; empty: defaultDir().
    explicit JobResumeStore(QString dir = {});
    // $XDG_STATE_HOME/deltastudio/jobs, or ~/.local/state/deltastudio/jobs.
    static QString defaultDir();
    // The SHA-256 of a file's bytes, as hex.
    static Result hashFile(const QString& path, QByteArray& sha256Hex);
    // A fresh tag for M1108 (1..65535).
    static quint16 newTag();

    // The record of this job, if one is kept; a record that cannot be read is an error.
    std::optional<JobResumeRecord> load(const QByteArray& sha256Hex, QString* error) const;
    Result save(const JobResumeRecord& record) const; // written whole or not at all
    void remove(const QByteArray& sha256Hex) const;
    QString pathFor(const QByteArray& sha256Hex) const;

private:
    QString dir_;
};

} // namespace delta::device
