#pragma once

/// The custom descriptors (the "." prefix iso-mme.org's forum proposes) in which exportMme keeps
/// the run's own fields, so that importMme restores the run exactly: ISO-MME readers skip them,
/// and a file without them (another lab's) imports from its standard descriptors alone. Values
/// are text as written (NOVALUE when empty), numbers as the shortest text that reads back the
/// same, and structured fields as one line of JSON with non-ASCII characters escaped.
namespace ats::db::mme::own {

// In the test file (.mme).
inline constexpr const char* kRunUuid = ".Run UUID";
inline constexpr const char* kRunId = ".Run id";
inline constexpr const char* kStatus = ".Run status";
inline constexpr const char* kStartedUtc = ".Started UTC";
inline constexpr const char* kEndedUtc = ".Ended UTC";
inline constexpr const char* kOperator = ".Operator";
inline constexpr const char* kSampleRate = ".Sample rate Hz";  ///< exact; the interval is 1/it
inline constexpr const char* kPretrigger = ".Pretrigger scans";
inline constexpr const char* kFireScan = ".Fire scan";
inline constexpr const char* kFireScanSource = ".Fire scan source";
inline constexpr const char* kT0Scan = ".T0 scan";
inline constexpr const char* kTags = ".Tags JSON";
inline constexpr const char* kNotes = ".Notes JSON";
inline constexpr const char* kSetup = ".Setup JSON";
inline constexpr const char* kRig = ".Rig JSON";
inline constexpr const char* kCounters = ".Counters JSON";
inline constexpr const char* kChecklist = ".Checklist JSON";
inline constexpr const char* kEvents = ".Events JSON";

// In each channel file (.001 …).
inline constexpr const char* kRole = ".Role";
inline constexpr const char* kQuantity = ".Quantity";

}  // namespace ats::db::mme::own
