#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "database.h"
#include "run_record.h"

/// The runs in the database: created when a shot starts, journaled while it runs, finalized in
/// one transaction, then queried, loaded, annotated (audited) and deleted. All SQL uses bound
/// parameters. Throws db::Error (NotFound for a run that does not exist).
namespace ats::db {

/// Filters of the runs list; unset fields do not filter. Setup fields come from the run's setup
/// JSON: `bag.id`, `target.name`, `target.standoff_m`, `reservoir.pressure_gauge_Pa`,
/// `reservoir.orifice_diameter_m`.
struct RunFilter {
  std::optional<std::string> fromUtc;  ///< started at or after (ISO 8601, any prefix: "2026-12")
  std::optional<std::string> toUtc;    ///< started before
  std::optional<std::string> operatorName;
  std::optional<std::string> bag;
  std::optional<std::string> target;
  std::optional<double> standoffMinM;
  std::optional<double> standoffMaxM;
  std::optional<RunStatus> status;
  std::optional<std::string> tag;
  std::optional<std::string> text;  ///< in notes, tags, operator, bag, target, uuid

  enum class SortKey { Started, Operator, Bag, Target, Standoff, Pressure, Status, PeakVelocity };
  SortKey sortBy = SortKey::Started;
  bool descending = true;
  std::size_t limit = 100;
  std::size_t offset = 0;
};

/// One row of the runs list (the browser's columns).
struct RunSummary {
  std::int64_t id = 0;
  std::string uuid;
  std::string startedUtc;
  std::string operatorName;
  RunStatus status = RunStatus::Acquiring;
  std::string bag;
  std::string target;
  std::optional<double> standoffM;
  std::optional<double> reservoirPressureGaugePa;
  std::optional<double> orificeDiameterM;
  double sampleRateHz = 0;
  std::int64_t scans = 0;
  std::vector<std::string> tags;
  std::optional<double> peakVelocityMS;  ///< from the latest derived result, if any
  std::optional<double> score;           ///< ISO 18571 velocity rating of the latest prediction
};

struct AuditEntry {
  std::string utc;
  std::string editor;
  std::string field;  ///< "notes" or "tags"
  std::string before;
  std::string after;
};

/// A transducer's calibration record, kept across runs.
struct SensorRow {
  std::string serial;
  std::string model;
  std::string quantity;
  double sensitivityVPerSi = 1;
  std::string calibrationDate;
  std::string calibrationDueDate;
};

/// A model prediction of a run (what produced it and what it predicted).
struct PredictionRecord {
  std::int64_t id = 0;
  std::string createdUtc;
  std::string modelVersion;
  nlohmann::json parameters;         ///< the case it ran
  std::vector<std::string> columns;  ///< names of the series columns, e.g. "t_s", "p_bag_Pa"
  std::vector<double> series;        ///< row-major, columns.size() per row (a LE float64 BLOB)
  nlohmann::json summary;
};

/// A derived result of a run (filtered channels, metrics), naming what produced it.
struct DerivedRecord {
  std::int64_t id = 0;
  std::string createdUtc;
  std::string producer;       ///< e.g. "ats_analysis 0.1.0"
  std::string filterClass;    ///< e.g. "CFC180"
  std::string filterVariant;  ///< "j211" or "iso6487"
  nlohmann::json metrics;     ///< e.g. {"peak_target_velocity_m_s": 7.0, ...}
};

/// Whole scans to journal: `scans` × channels raw samples, interleaved in channel-list order.
struct JournalChunk {
  std::int64_t firstScan = 0;
  std::size_t scans = 0;
  const std::uint32_t* interleaved = nullptr;
};

class RunStore {
 public:
  explicit RunStore(Database& database);

  /// Creates the run (status `acquiring`) with its channels' names and scaling (no samples),
  /// recording this process as its writer (pid and start time) so that a later open can tell a
  /// run whose writer died (→ `interrupted`) from one still being written.
  std::int64_t beginRun(const RunHeader& header, const std::vector<ChannelRecord>& channels);
  /// Journals chunks of whole scans in one transaction.
  void appendChunks(std::int64_t run, const std::vector<JournalChunk>& chunks);
  /// Finalizes a run in one transaction: status, end time, fire/T0 scans, events, counters,
  /// checklist, and every channel's samples (from `record.channels[i].raw`, or — when that is
  /// empty — the journaled chunks moved into the channel BLOB); the chunks are then deleted.
  /// The record's events, counters and checklist replace those stored so far (so events added
  /// during the shot belong in the record too). Refuses a run already finalized, a record whose
  /// channels are not the run's, and journaled chunks with a gap (naming the missing scans).
  void finalize(const RunRecord& record);
  /// Stores a complete run from elsewhere (an import, a shot saved after a full disk).
  std::int64_t insertRun(const RunRecord& record);

  /// One run with every channel (journaled chunks too, for a run not finalized).
  RunRecord load(std::int64_t run);
  std::vector<RunSummary> list(const RunFilter& filter);
  std::int64_t count(const RunFilter& filter);
  /// The named channels (all if empty) of several runs, for overlays.
  std::vector<RunRecord> loadOverlay(const std::vector<std::int64_t>& runs,
                                     const std::vector<std::string>& channels);
  void remove(std::int64_t run);

  void addEvent(std::int64_t run, const EventRecord& event);
  void setNotes(std::int64_t run, const std::string& notes, const std::string& editor);
  void setTags(std::int64_t run, const std::vector<std::string>& tags, const std::string& editor);
  std::vector<AuditEntry> audit(std::int64_t run);

  void upsertSensor(const SensorRow& sensor);
  std::vector<SensorRow> sensors();

  std::int64_t storePrediction(std::int64_t run, const PredictionRecord& prediction);
  std::vector<PredictionRecord> predictions(std::int64_t run);
  std::int64_t storeDerived(std::int64_t run, const DerivedRecord& derived);
  std::vector<DerivedRecord> derived(std::int64_t run);

 private:
  Database& database_;
};

}  // namespace ats::db
