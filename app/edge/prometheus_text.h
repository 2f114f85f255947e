#pragma once
// /metrics: a StatusReport in Prometheus' text exposition format (version 0.0.4): counters with
// _total, durations in seconds as histograms, every family with its HELP and TYPE, label values
// escaped. Named dfgap_edge_* (docs/application.md#metrics lists them).
#include <string>

#include "app/edge/status_report.h"

namespace dfgap::edge {

std::string prometheus_text(const StatusReport& r);

}  // namespace dfgap::edge
