#include "gui/runs_model.h"

#include <algorithm>

#include <QBrush>
#include <QColor>

#include "gui/display_units.h"
#include "model/error.h"

namespace ats::gui {
namespace {

using SortKey = db::RunFilter::SortKey;

QString text(const std::string& s) {
  return QString::fromStdString(s);
}

/// "2026-12-12T09:41:07.123Z" → "2026-12-12 09:41" (UTC, as stored).
QString startedText(const std::string& utc) {
  QString t = text(utc.substr(0, 16));
  if (t.size() > 10 && t[10] == 'T')
    t[10] = ' ';
  return t;
}

QString tagsText(const std::vector<std::string>& tags) {
  QStringList words;
  for (const auto& tag : tags)
    words << text(tag);
  return words.join(", ");
}

/// A number column's value as shown (display units), its digits, and its tooltip (the value in
/// both systems).
struct ColumnNumber {
  std::optional<double> shown;
  int digits = 0;
  QString toolTip;
};

/// `si` in the display units with `labDigits` or `siDigits` decimals (4.00 in, 102 mm).
ColumnNumber dimensional(const std::optional<double>& si, Quantity quantity, int labDigits,
                         int siDigits) {
  const DisplayUnits& units = DisplayUnits::instance();
  const int digits = units.system() == UnitSystem::Lab ? labDigits : siDigits;
  if (!si)
    return {std::nullopt, digits, {}};
  return {units.fromSi(quantity, *si), digits, units.text(quantity, *si, digits)};
}

ColumnNumber numberOf(const db::RunSummary& r, int column) {
  switch (column) {
    case RunsModel::Standoff:
      return dimensional(r.standoffM, Quantity::Length, 2, 0);
    case RunsModel::Pressure:
      return dimensional(r.reservoirPressureGaugePa, Quantity::GaugePressure, 1, 0);
    case RunsModel::Orifice:
      return dimensional(r.orificeDiameterM, Quantity::Length, 3, 2);
    case RunsModel::PeakVelocity:
      return dimensional(r.peakVelocityMS, Quantity::Velocity, 1, 2);
    case RunsModel::Score:
      return {r.score, 2, "ISO 18571 velocity rating of the latest model prediction (0–1)"};
    default:
      return {};
  }
}

bool isNumeric(int column) {
  switch (column) {
    case RunsModel::Id:
    case RunsModel::Standoff:
    case RunsModel::Pressure:
    case RunsModel::Orifice:
    case RunsModel::PeakVelocity:
    case RunsModel::Score:
      return true;
    default:
      return false;
  }
}

QVariant displayOf(const db::RunSummary& r, int column) {
  switch (column) {
    case RunsModel::Id:
      return QString::number(r.id);
    case RunsModel::Started:
      return startedText(r.startedUtc);
    case RunsModel::Operator:
      return text(r.operatorName);
    case RunsModel::Bag:
      return text(r.bag);
    case RunsModel::Target:
      return text(r.target);
    case RunsModel::Status:
      return QString(db::toString(r.status));
    case RunsModel::Tags:
      return tagsText(r.tags);
    default: {
      const ColumnNumber n = numberOf(r, column);
      return n.shown ? QString::number(*n.shown, 'f', n.digits) : QString();
    }
  }
}

QVariant valueOf(const db::RunSummary& r, int column) {
  switch (column) {
    case RunsModel::Id:
      return QVariant::fromValue<qint64>(r.id);
    case RunsModel::Started:
      return text(r.startedUtc);
    case RunsModel::Standoff:
    case RunsModel::Pressure:
    case RunsModel::Orifice:
    case RunsModel::PeakVelocity:
    case RunsModel::Score: {
      const ColumnNumber n = numberOf(r, column);
      return n.shown ? QVariant(*n.shown) : QVariant();
    }
    default:
      return displayOf(r, column);
  }
}

QVariant toolTipOf(const db::RunSummary& r, int column) {
  if (column == RunsModel::Started)
    return text(r.startedUtc) + " (UTC)";
  if (column == RunsModel::Id)
    return QString("run %1, %2, %3 scans at %4 Hz")
        .arg(r.id)
        .arg(text(r.uuid))
        .arg(r.scans)
        .arg(r.sampleRateHz);
  const QString toolTip = numberOf(r, column).toolTip;
  return toolTip.isEmpty() ? QVariant() : QVariant(toolTip);
}

/// Runs that did not end well stand out.
QVariant foregroundOf(const db::RunSummary& r, int column) {
  if (column != RunsModel::Status)
    return {};
  switch (r.status) {
    case db::RunStatus::Complete:
      return {};
    case db::RunStatus::Acquiring:
      return QBrush(QColor(0x1f, 0x77, 0xb4));
    default:
      return QBrush(QColor(0xb0, 0x20, 0x20));
  }
}

}  // namespace

QString errorText(const std::exception& error) {
  QString message = QString::fromStdString(error.what());
  if (const auto* e = dynamic_cast<const ats::Error*>(&error); e && !e->hint().empty())
    message += " — " + QString::fromStdString(e->hint());
  return message;
}

RunsModel::RunsModel(QObject* parent) : QAbstractTableModel(parent) {
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, [this] {
    emit headerDataChanged(Qt::Horizontal, 0, ColumnCount - 1);
    if (rowCount() > 0)
      emit dataChanged(index(0, 0), index(rowCount() - 1, ColumnCount - 1));
  });
}

void RunsModel::setStore(db::RunStore* store) {
  store_ = store;
  reload();
}

void RunsModel::setFilter(const db::RunFilter& filter) {
  const auto sortBy = filter_.sortBy;
  const bool descending = filter_.descending;
  filter_ = filter;
  filter_.sortBy = sortBy;
  filter_.descending = descending;
  reload();
}

std::int64_t RunsModel::countRuns() {
  if (store_ == nullptr)
    return 0;
  try {
    ++queries_;
    return store_->count(filter_);
  } catch (const std::exception& e) {
    emit failed(errorText(e));
    return 0;
  }
}

void RunsModel::reload() {
  beginResetModel();
  pages_.clear();
  recent_.clear();
  total_ = countRuns();
  endResetModel();
  emit totalChanged(total_);
}

const std::vector<db::RunSummary>* RunsModel::page(int index) const {
  if (const auto found = pages_.find(index); found != pages_.end()) {
    recent_.erase(std::find(recent_.begin(), recent_.end(), index));
    recent_.push_back(index);
    return &found->second;
  }
  if (store_ == nullptr)
    return nullptr;
  db::RunFilter filter = filter_;
  filter.limit = kPageSize;
  filter.offset = static_cast<std::size_t>(index) * kPageSize;
  std::vector<db::RunSummary> rows;
  try {
    ++queries_;
    rows = store_->list(filter);
  } catch (const std::exception& e) {
    // Kept empty until the next reload, so that a failing page is not re-read at every paint.
    emit failed(errorText(e));
  }
  while (!recent_.empty() && static_cast<int>(recent_.size()) >= cacheLimit_) {
    pages_.erase(recent_.front());
    recent_.pop_front();
  }
  recent_.push_back(index);
  return &(pages_[index] = std::move(rows));
}

void RunsModel::setCacheLimit(int pages) {
  cacheLimit_ = std::max(1, pages);
  while (static_cast<int>(recent_.size()) > cacheLimit_) {
    pages_.erase(recent_.front());
    recent_.pop_front();
  }
}

std::optional<db::RunSummary> RunsModel::summaryAt(int row) const {
  if (row < 0 || row >= rowCount())
    return std::nullopt;
  const auto* rows = page(row / kPageSize);
  const auto at = static_cast<std::size_t>(row % kPageSize);
  if (rows == nullptr || at >= rows->size())
    return std::nullopt;
  return (*rows)[at];
}

std::int64_t RunsModel::runIdAt(int row) const {
  const auto summary = summaryAt(row);
  return summary ? summary->id : 0;
}

std::vector<int> RunsModel::cachedPages() const {
  std::vector<int> pages;
  for (const auto& entry : pages_)
    pages.push_back(entry.first);
  return pages;
}

std::optional<db::RunFilter::SortKey> RunsModel::sortKeyOf(int column) {
  switch (column) {
    case Started:
      return SortKey::Started;
    case Operator:
      return SortKey::Operator;
    case Bag:
      return SortKey::Bag;
    case Target:
      return SortKey::Target;
    case Standoff:
      return SortKey::Standoff;
    case Pressure:
      return SortKey::Pressure;
    case Status:
      return SortKey::Status;
    case PeakVelocity:
      return SortKey::PeakVelocity;
    default:
      return std::nullopt;
  }
}

int RunsModel::rowCount(const QModelIndex& parent) const {
  if (parent.isValid())
    return 0;
  return static_cast<int>(std::min<std::int64_t>(total_, INT32_MAX));
}

int RunsModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QVariant RunsModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid())
    return {};
  if (role == Qt::TextAlignmentRole) {
    return isNumeric(index.column()) ? int(Qt::AlignRight | Qt::AlignVCenter)
                                     : int(Qt::AlignLeft | Qt::AlignVCenter);
  }
  if (role != Qt::DisplayRole && role != Qt::ToolTipRole && role != ValueRole &&
      role != RunIdRole && role != Qt::ForegroundRole)
    return {};
  const auto summary = summaryAt(index.row());
  if (!summary)
    return {};
  switch (role) {
    case Qt::DisplayRole:
      return displayOf(*summary, index.column());
    case Qt::ToolTipRole:
      return toolTipOf(*summary, index.column());
    case ValueRole:
      return valueOf(*summary, index.column());
    case RunIdRole:
      return QVariant::fromValue<qint64>(summary->id);
    default:
      return foregroundOf(*summary, index.column());
  }
}

QString RunsModel::columnTitle(int column) {
  const DisplayUnits& units = DisplayUnits::instance();
  switch (column) {
    case Standoff:
      return units.titled("Standoff", Quantity::Length);
    case RunsModel::Pressure:
      return units.titled("P", Quantity::GaugePressure);
    case RunsModel::Orifice:
      return units.titled("Orifice", Quantity::Length);
    case RunsModel::PeakVelocity:
      return units.titled("v", Quantity::Velocity);
    default: {
      static const char* const kTitles[RunsModel::ColumnCount] = {
          "Run", "Started (UTC)", "Operator", "Bag",   "Target", "", "",
          "",    "Status",        "",         "Score", "Tags"};
      return column >= 0 && column < RunsModel::ColumnCount ? QString(kTitles[column]) : QString();
    }
  }
}

QVariant RunsModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal)
    return {};
  if (section < 0 || section >= ColumnCount)
    return {};
  if (role == Qt::DisplayRole)
    return columnTitle(section);
  const DisplayUnits& units = DisplayUnits::instance();
  if (role == Qt::ToolTipRole) {
    switch (section) {
      case Pressure:
        return "reservoir pressure set, " + units.unit(Quantity::GaugePressure);
      case PeakVelocity:
        return "peak target velocity, measured (latest analysis), " +
               units.unit(Quantity::Velocity);
      case Score:
        return QString("ISO 18571 velocity rating of the model (0–1); not sortable");
      default:
        return sortKeyOf(section) ? QString("click to sort") : QString("not sortable");
    }
  }
  if (role == Qt::InitialSortOrderRole) {
    // The newest and the fastest first; names, standoffs and pressures in series order.
    const bool newestFirst = section == Started || section == PeakVelocity;
    return int(newestFirst ? Qt::DescendingOrder : Qt::AscendingOrder);
  }
  return {};
}

void RunsModel::sort(int column, Qt::SortOrder order) {
  const auto key = sortKeyOf(column);
  if (!key)
    return;
  sortColumn_ = column;
  sortOrder_ = order;
  filter_.sortBy = *key;
  filter_.descending = order == Qt::DescendingOrder;
  reload();
}

}  // namespace ats::gui
