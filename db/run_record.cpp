#include "run_record.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <random>

#include "model/error.h"

namespace ats::db {
namespace {

struct StatusWord {
  RunStatus status;
  const char* word;
};

constexpr StatusWord kStatusWords[] = {
    {RunStatus::Acquiring, "acquiring"}, {RunStatus::Complete, "complete"},
    {RunStatus::Aborted, "aborted"},     {RunStatus::Misfire, "misfire"},
    {RunStatus::Fault, "fault"},         {RunStatus::Interrupted, "interrupted"},
};

}  // namespace

const char* toString(RunStatus status) {
  for (const auto& entry : kStatusWords) {
    if (entry.status == status) {
      return entry.word;
    }
  }
  return "unknown";
}

RunStatus runStatusFrom(const std::string& word, const std::string& field) {
  for (const auto& entry : kStatusWords) {
    if (word == entry.word) {
      return entry.status;
    }
  }
  throw InputError(field, "unknown run status '" + word + "'",
                   "use one of acquiring, complete, aborted, misfire, fault, interrupted");
}

double ChannelScaling::volts(std::uint32_t raw) const {
  // The order is at most 3 (Comedi's polynomials); the clamp only keeps a bad stored order
  // inside the coefficient array.
  const int order = std::clamp(polynomialOrder, 0, 3);
  const double x = static_cast<double>(raw) - polynomialOrigin;
  double v = 0;
  for (int i = order; i >= 0; --i) {
    v = v * x + polynomial[static_cast<std::size_t>(i)];
  }
  return v;
}

double ChannelScaling::engineering(std::uint32_t raw) const {
  const double polarity = invert ? -1.0 : 1.0;
  return polarity * (volts(raw) - offsetV) / sensitivityVPerSi;
}

double RunRecord::timeOfScanS(std::size_t scan) const {
  const std::int64_t zero = t0Scan ? *t0Scan : fireScan.value_or(0);
  return static_cast<double>(static_cast<std::int64_t>(scan) - zero) / header.sampleRateHz;
}

const ChannelRecord* RunRecord::channel(const std::string& name) const {
  const auto found = std::find_if(channels.begin(), channels.end(),
                                  [&](const ChannelRecord& c) { return c.name == name; });
  return found == channels.end() ? nullptr : &*found;
}

std::string utcNow() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const std::time_t seconds = system_clock::to_time_t(now);
  const auto millis = duration_cast<milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[32];
  const std::size_t length = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(text + length, sizeof text - length, ".%03dZ", static_cast<int>(millis));
  return text;
}

std::string newUuid() {
  // A fresh std::random_device per call (no seeded generator kept in memory), so that processes
  // forked from one parent never repeat each other's UUIDs.
  std::random_device device;
  std::uniform_int_distribution<int> byte(0, 255);
  unsigned char bytes[16];
  for (auto& b : bytes) {
    b = static_cast<unsigned char>(byte(device));
  }
  bytes[6] = static_cast<unsigned char>((bytes[6] & 0x0F) | 0x40);  // version 4
  bytes[8] = static_cast<unsigned char>((bytes[8] & 0x3F) | 0x80);  // RFC 4122 variant
  char text[37];
  std::snprintf(text, sizeof text,
                "%02x%02x%02x%02x-%02x%02x-%02x%02x-%02x%02x-%02x%02x%02x%02x%02x%02x", bytes[0],
                bytes[1], bytes[2], bytes[3], bytes[4], bytes[5], bytes[6], bytes[7], bytes[8],
                bytes[9], bytes[10], bytes[11], bytes[12], bytes[13], bytes[14], bytes[15]);
  return text;
}

}  // namespace ats::db
