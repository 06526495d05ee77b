#pragma once

#include <string>

#include "run_record.h"

/// Runs to and from files other programs read: CSV for spreadsheets, ISO-MME (ISO/TS 13499) for
/// crash-data tools (STANDARDS.md §3.2), as a folder or a .zip.
namespace ats::db {

/// One CSV file: a header block of `# key: value` lines (run metadata, units, scaling, sample
/// rate), a header row, one row per scan. First column `t_s` (from T0, negative before it), then
/// one column per channel in engineering units, scaled but neither zeroed nor filtered:
/// `P1_gauge_Pa`, `P2_gauge_Pa`, `ACC_m_s2`, … (CLI.md).
void exportCsv(const RunRecord& run, const std::string& path);

/// An ISO-MME test folder `<path>/` (or a `.zip` when `path` ends in .zip): the test file, the
/// channel list, one file per channel with its descriptors, `Time of first sample` negative for
/// pre-trigger data. Channel codes: P1 T0GENR000000PR00, P2 T0AIRB000000PR00, acceleration
/// T0IMPA000000ACX0, velocity T0IMPA000000VAX0, fire loop-back T0TIRS000000VO00.
void exportMme(const RunRecord& run, const std::string& path);

/// Reads an ISO-MME folder or .zip written by this project or by another writer: descriptor
/// lines split at the first colon, NOVALUE as missing, cp1252 / Latin-1 / UTF-8 (with or without
/// BOM) text. Channels arrive as values (ChannelRecord::values). Throws ats::InputError naming
/// the file and line for a malformed file.
RunRecord importMme(const std::string& path);

}  // namespace ats::db
