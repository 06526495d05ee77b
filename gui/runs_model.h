#pragma once

#include <cstdint>
#include <deque>
#include <exception>
#include <map>
#include <optional>
#include <vector>

#include <QAbstractTableModel>

#include "db/run_store.h"

namespace ats::gui {

/// An error as the user reads it: the message, then what to do about it (ats::Error's hint).
QString errorText(const std::exception& error);

/// The stored runs as a table model, paged from the database so that it stays fast at 10 000
/// runs: rowCount() is RunStore::count() of the filter, and a row's page of kPageSize rows is
/// read with RunStore::list() the first time a view asks for one of its cells. At most
/// kCachedPages pages are kept (the least recently read go first). Sorting runs in SQL (the
/// columns with a RunFilter::SortKey); the other columns are not sortable.
///
/// Cells are in the display units (DisplayUnits: standoff in, pressure psig, orifice in, peak
/// velocity ft/s, or mm, kPag, mm, m/s), the score 0–1, the start "YYYY-MM-DD HH:MM" UTC; the
/// tooltip gives the value in both systems; ValueRole gives the
/// shown number unrounded (or the text), RunIdRole the run's id.
class RunsModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column {
    Id,
    Started,
    Operator,
    Bag,
    Target,
    Standoff,
    Pressure,
    Orifice,
    Status,
    PeakVelocity,
    Score,
    Tags,
    ColumnCount
  };
  static constexpr int ValueRole = Qt::UserRole;
  static constexpr int RunIdRole = Qt::UserRole + 1;
  static constexpr int kPageSize = 200;
  static constexpr int kCachedPages = 32;

  explicit RunsModel(QObject* parent = nullptr);

  /// The store read from (not owned; nullptr: no rows). Reloads.
  void setStore(db::RunStore* store);
  /// Filters by `filter` (its sort and paging fields are the model's own). Reloads.
  void setFilter(const db::RunFilter& filter);
  const db::RunFilter& filter() const { return filter_; }
  /// Counts again and forgets every page read (after a shot, an import, an edit, a delete).
  void reload();

  /// The summary of the run on `row`, read with its page if needed; nullopt if out of range or
  /// its page cannot be read.
  std::optional<db::RunSummary> summaryAt(int row) const;
  /// The id of the run on `row`, 0 if none.
  std::int64_t runIdAt(int row) const;
  /// Runs matching the filter (rowCount()).
  std::int64_t total() const { return total_; }
  /// The pages read since the last reload (for tests: scrolling reads only what is shown).
  std::vector<int> cachedPages() const;
  /// Keeps at most `pages` pages (kCachedPages by default), dropping the least recently read.
  void setCacheLimit(int pages);
  /// Queries run since the model was made (count and list), for tests.
  int queries() const { return queries_; }

  /// The sort key of `column`, none for the columns that cannot be sorted.
  static std::optional<db::RunFilter::SortKey> sortKeyOf(int column);
  /// The column's title; numbers carry their display unit ("Standoff (in)", "v (m/s)"), and
  /// the titles and cells follow a change of the display units.
  static QString columnTitle(int column);
  int sortColumn() const { return sortColumn_; }
  Qt::SortOrder sortOrder() const { return sortOrder_; }

  int rowCount(const QModelIndex& parent = QModelIndex()) const override;
  int columnCount(const QModelIndex& parent = QModelIndex()) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation orientation,
                      int role = Qt::DisplayRole) const override;
  /// Sorts by a column with a sort key in SQL and reloads; ignores the other columns.
  void sort(int column, Qt::SortOrder order = Qt::AscendingOrder) override;

 signals:
  /// A database error while counting or reading a page (errorText of it).
  void failed(const QString& message) const;
  /// After every reload, with the new total.
  void totalChanged(qint64 total);

 private:
  const std::vector<db::RunSummary>* page(int index) const;
  std::int64_t countRuns();

  db::RunStore* store_ = nullptr;
  db::RunFilter filter_;
  std::int64_t total_ = 0;
  int sortColumn_ = Started;
  Qt::SortOrder sortOrder_ = Qt::DescendingOrder;
  int cacheLimit_ = kCachedPages;
  mutable std::map<int, std::vector<db::RunSummary>> pages_;
  mutable std::deque<int> recent_;  ///< page indexes, most recently read last
  mutable int queries_ = 0;
};

}  // namespace ats::gui
