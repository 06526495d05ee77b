#include "gui/log_panel.h"

#include <mutex>

#include <spdlog/details/log_msg.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/dist_sink.h>

#include "model/log.h"

namespace ats::gui {
namespace {

/// Lines kept in the panel; older ones scroll away.
constexpr int kMaxLines = 5000;

}  // namespace

/// Formats each message and hands it to the panel through a queued signal.
class LogPanel::Sink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit Sink(LogPanel* panel) : panel_(panel) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    QString line = QString::fromUtf8(formatted.data(), static_cast<int>(formatted.size()));
    while (line.endsWith('\n'))
      line.chop(1);
    emit panel_->lineLogged(line, static_cast<int>(msg.level));
  }
  void flush_() override {}

 private:
  LogPanel* panel_;
};

LogPanel::LogPanel(QWidget* parent) : QPlainTextEdit(parent), sink_(std::make_shared<Sink>(this)) {
  setObjectName("log");
  setReadOnly(true);
  setMaximumBlockCount(kMaxLines);
  setFont(QFont("monospace"));
  connect(this, &LogPanel::lineLogged, this, &LogPanel::append, Qt::QueuedConnection);
  log::sinks()->add_sink(sink_);
}

LogPanel::~LogPanel() {
  log::sinks()->remove_sink(sink_);
}

void LogPanel::append(const QString& line, int level) {
  const bool problem = level >= static_cast<int>(spdlog::level::warn);
  appendHtml(problem ? "<span style=\"color:#b00000\">" + line.toHtmlEscaped() + "</span>"
                     : line.toHtmlEscaped());
}

}  // namespace ats::gui
