// JobSource: lines from a QFile (read line by line, never whole) or from text in memory.
#include "device/job_source.h"

#include <QFile>

namespace delta::device {

namespace {

class FileSource final : public JobSource {
public:
    explicit FileSource(const QString& path) : file_(path) { name = path.toStdString(); }
    bool openFile(QString* error) {
        if (!file_.open(QIODevice::ReadOnly)) {
            if (error)
                *error = QStringLiteral("%1: cannot open: %2").arg(file_.fileName(), file_.errorString());
            return false;
        }
        return true;
    }
    bool next(std::string& line) override {
        if (file_.atEnd())
            return false;
        const QByteArray read = file_.readLine();
        if (read.isEmpty() && file_.error() != QFileDevice::NoError)
            return false;
        qsizetype n = read.size();
        while (n > 0 && (read[n - 1] == '\n' || read[n - 1] == '\r'))
            --n;
        line.assign(read.constData(), std::size_t(n));
        return true;
    }
    bool rewind() override { return file_.seek(0); }
    std::string error() const override {
        return file_.error() == QFileDevice::NoError
                   ? std::string()
                   : (file_.fileName() + QStringLiteral(": ") + file_.errorString()).toStdString();
    }

private:
    QFile file_;
};

class TextSource final : public JobSource {
public:
    TextSource(const QByteArray& text, const QString& sourceName) : lines_(text.toStdString()) {
        name = sourceName.toStdString();
    }
    bool next(std::string& line) override { return lines_.next(line); }
    bool rewind() override { return lines_.rewind(); }

private:
    JobTextLines lines_;
};

class SharedSource final : public JobSource {
public:
    explicit SharedSource(std::shared_ptr<JobSource> s) : s_(std::move(s)) { name = s_->name; }
    bool next(std::string& line) override { return s_->next(line); }
    bool rewind() override { return s_->rewind(); }
    std::string error() const override { return s_->error(); }

private:
    std::shared_ptr<JobSource> s_;
};

} // namespace

std::unique_ptr<JobSource> JobSource::fromFile(const QString& path, QString* error) {
    auto s = std::make_unique<FileSource>(path);
    if (!s->openFile(error))
        return nullptr;
    return s;
}

std::unique_ptr<JobSource> JobSource::fromText(QByteArray text, QString name) {
    return std::make_unique<TextSource>(text, name);
}

std::unique_ptr<JobSource> JobSource::shared(std::shared_ptr<JobSource> source) {
    return std::make_unique<SharedSource>(std::move(source));
}

} // namespace delta::device
