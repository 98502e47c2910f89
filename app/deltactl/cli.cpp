// deltactl's shared helpers: the registry, option/number parsing with precise messages, profile loading, output.
#include "app/deltactl/cli.h"

#include <QJsonDocument>

#include <cmath>
#include <cstdio>

namespace delta::cli {

const Command* Registry::find(const QString& name) const {
    for (const Command& c : commands_)
        if (c.name == name)
            return &c;
    return nullptr;
}

namespace {
bool looksLikeNumber(const QString& a) {
    return a.size() > 1 && a[0] == '-' && (a[1].isDigit() || a[1] == '.');
}
} // namespace

Args::Args(QString command, const QStringList& args, const QStringList& valueOptions, const QStringList& flags)
    : command_(std::move(command)) {
    for (int i = 0; i < args.size(); ++i) {
        const QString& a = args[i];
        if (a == "--") {
            positionals_ += args.mid(i + 1);
            break;
        }
        if (!a.startsWith('-') || looksLikeNumber(a) || a == "-") {
            positionals_ << a;
            continue;
        }
        QString name = a, inlineValue;
        bool hasInline = false;
        if (const int eq = a.indexOf('='); a.startsWith("--") && eq > 0) {
            name = a.left(eq);
            inlineValue = a.mid(eq + 1);
            hasInline = true;
        }
        if (name == "-h")
            name = "--help";
        if (valueOptions.contains(name)) {
            if (hasInline) {
                values_ << qMakePair(name, inlineValue);
            } else if (i + 1 < args.size()) {
                values_ << qMakePair(name, args[++i]);
            } else {
                error_ = QString("deltactl %1: %2 needs a value").arg(command_, name);
                return;
            }
        } else if (flags.contains(name) || name == "--help") {
            if (hasInline) {
                error_ = QString("deltactl %1: %2 takes no value").arg(command_, name);
                return;
            }
            flags_ << name;
        } else {
            error_ = QString("deltactl %1: unknown option '%2' (see deltactl %1 --help)").arg(command_, a);
            return;
        }
    }
}

std::optional<QString> Args::value(const QString& name) const {
    std::optional<QString> v;
    for (const auto& kv : values_)
        if (kv.first == name)
            v = kv.second; // the last one wins, as in most tools
    return v;
}

static std::optional<double> parseNumber(const QString& text) {
    bool ok = false;
    const double v = text.trimmed().toDouble(&ok);
    if (!ok || !std::isfinite(v))
        return std::nullopt;
    return v;
}

bool Args::parsed() const {
    if (!ok())
        err(error_);
    return ok();
}

std::optional<double> Args::number(int index, const QString& argName) const {
    const QString& text = positionals_.at(index);
    const std::optional<double> v = parseNumber(text);
    if (!v)
        err(QString("deltactl %1: '%2' is not a number (argument %3)").arg(command_, text, argName));
    return v;
}

std::optional<double> Args::numberOption(const QString& name) const {
    const std::optional<QString> text = value(name);
    if (!text)
        return std::nullopt;
    const std::optional<double> v = parseNumber(*text);
    if (!v)
        err(QString("deltactl %1: '%2' is not a number (option %3)").arg(command_, *text, name));
    return v;
}

bool Args::expectPositionals(int n, const QString& names) const {
    if (positionals_.size() == n)
        return true;
    err(QString("deltactl %1: expected %2, got %3 argument%4 (see deltactl %1 --help)")
            .arg(command_, names)
            .arg(positionals_.size())
            .arg(positionals_.size() == 1 ? "" : "s"));
    return false;
}

std::optional<LoadedProfile> loadProfile(const Args& args) {
    std::string path;
    if (const std::optional<QString> p = args.value("--profile")) {
        path = p->toStdString();
    } else {
        path = defaultProfilePath();
        if (path.empty()) {
            err(QString("deltactl %1: the default profile (share/deltastudio/profiles/thesis-prototype.json) is not "
                        "installed; pass --profile FILE")
                    .arg(args.command()));
            return std::nullopt;
        }
    }
    const ProfileLoad load = loadProfileFile(path);
    if (!load.profile) {
        err(QString("deltactl %1: cannot use the profile:").arg(args.command()));
        for (const Error& e : load.errors)
            err("  " + QString::fromStdString(e.toString()));
        return std::nullopt;
    }
    return LoadedProfile{*load.profile, path};
}

void out(const QString& text) {
    const QByteArray b = text.toUtf8();
    std::fwrite(b.constData(), 1, size_t(b.size()), stdout);
    std::fputc('\n', stdout);
}

void err(const QString& text) {
    std::fflush(stdout);
    const QByteArray b = text.toUtf8();
    std::fwrite(b.constData(), 1, size_t(b.size()), stderr);
    std::fputc('\n', stderr);
}

void printJson(const QJsonObject& object) {
    const QByteArray b = QJsonDocument(object).toJson(QJsonDocument::Indented);
    std::fwrite(b.constData(), 1, size_t(b.size()), stdout);
}

QString num(double v, int decimals) {
    QString s = QString::number(v, 'f', decimals);
    if (s.startsWith('-') && s.mid(1).count('0') + s.mid(1).count('.') == s.size() - 1)
        s.remove(0, 1);
    return s;
}

} // namespace delta::cli
