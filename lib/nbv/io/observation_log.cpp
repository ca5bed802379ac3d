#include "nbv/io/observation_log.hpp"

#include <algorithm>
#include <cmath>

#include "nbv/io/csv.hpp"

namespace nbv {

const char* const kObservationLogHeader =
    "frame,cam_x,cam_y,cam_theta,tag_id,u_left,u_right,x_left,x_right,est_x,est_y,cov_xx,cov_xy,"
    "cov_yy,true_x,true_y";

const char* const kObservationLogTimestampColumn = "timestamp_ns";

namespace {
constexpr std::size_t kColumns = 16;
std::string timestampHeader() {
  return std::string(kObservationLogHeader) + "," + kObservationLogTimestampColumn;
}
}  // namespace

ObservationRow makeObservationRow(int frame, const Pose2& camera, int tag_id,
                                  const StereoMeasurement& measurement,
                                  const TargetEstimate& estimate,
                                  const std::optional<Vec2>& truth) {
  ObservationRow row;
  row.frame = frame;
  row.camera = camera;
  row.tag_id = tag_id;
  row.u_left = measurement.u_left;
  row.u_right = measurement.u_right;
  row.x_left = measurement.x_left;
  row.x_right = measurement.x_right;
  if (estimate.updates > 0) {  // otherwise the zeros of a target not yet estimated: none
    row.estimate = estimate.mean;
    row.covariance = estimate.cov;
  }
  row.truth = truth;
  return row;
}

// --- writer -----------------------------------------------------------------------------------

struct ObservationLogWriter::Impl {
  std::unique_ptr<csv::Writer> out;
  bool timestamps = false;
};

ObservationLogWriter::~ObservationLogWriter() {
  if (impl_ && impl_->out) impl_->out->flush(nullptr);
}

std::unique_ptr<ObservationLogWriter> ObservationLogWriter::create(const std::string& path,
                                                                   std::string* why,
                                                                   bool timestamp_column) {
  auto out = csv::Writer::create(path, false, why);
  if (!out) return nullptr;
  out->field(timestamp_column ? timestampHeader() : std::string(kObservationLogHeader)).endRow();
  if (!out->flush(why)) return nullptr;
  std::unique_ptr<ObservationLogWriter> w(new ObservationLogWriter());
  w->impl_ = std::make_unique<Impl>();
  w->impl_->out = std::move(out);
  w->impl_->timestamps = timestamp_column;
  return w;
}

bool ObservationLogWriter::append(const ObservationRow& r, std::string* why) {
  const auto refuse = [&](const std::string& what) {
    if (why)
      *why = impl_->out->path() + ": frame " + std::to_string(r.frame) + ", tag " +
             std::to_string(r.tag_id) + ": refusing to log " + what;
    return false;
  };
  if (r.estimate.has_value() != r.covariance.has_value())
    return refuse("an estimate without its covariance or a covariance without its estimate");
  const double values[] = {r.camera.r.x(), r.camera.r.y(), r.camera.theta, r.u_left,
                           r.u_right,      r.x_left,       r.x_right};
  for (double v : values)
    if (!std::isfinite(v)) return refuse("a non-finite value");
  if (r.estimate && !(r.estimate->allFinite() && r.covariance->allFinite()))
    return refuse("a non-finite value");
  if (r.truth && !(std::isfinite(r.truth->x()) && std::isfinite(r.truth->y()))) {
    if (why) *why = impl_->out->path() + ": non-finite ground truth";
    return false;
  }
  csv::Writer& w = *impl_->out;
  w.field(r.frame).field(r.camera.r.x()).field(r.camera.r.y()).field(r.camera.theta);
  w.field(r.tag_id).field(r.u_left).field(r.u_right).field(r.x_left).field(r.x_right);
  if (r.estimate) {
    w.field(r.estimate->x()).field(r.estimate->y());
    w.field((*r.covariance)(0, 0)).field((*r.covariance)(0, 1)).field((*r.covariance)(1, 1));
  } else {  // no estimate: empty fields, never zeros
    w.empty().empty().empty().empty().empty();
  }
  if (r.truth)
    w.field(r.truth->x()).field(r.truth->y());
  else
    w.empty().empty();
  if (impl_->timestamps) {
    if (r.timestamp_ns)
      w.field(*r.timestamp_ns);
    else
      w.empty();
  }
  w.endRow();
  ++rows_;
  return true;
}

bool ObservationLogWriter::endFrame(std::string* why) {
  return impl_->out->flush(why);
}

bool ObservationLogWriter::writeFrame(const std::vector<ObservationRow>& rows, std::string* why) {
  for (const auto& r : rows)
    if (!append(r, why)) return false;
  return endFrame(why);
}

// --- reader -----------------------------------------------------------------------------------

struct ObservationLogReader::Impl {
  std::unique_ptr<csv::Reader> in;
  std::vector<std::string> header;
};

ObservationLogReader::~ObservationLogReader() = default;

std::unique_ptr<ObservationLogReader> ObservationLogReader::open(const std::string& path,
                                                                 std::string* why) {
  auto in = csv::Reader::open(path, why);
  if (!in) return nullptr;
  csv::Row row;
  if (!in->next(&row)) {
    if (why) *why = path + ": empty file (expected the header " + kObservationLogHeader + ")";
    return nullptr;
  }
  const std::vector<std::string> header = csv::splitRow(kObservationLogHeader);
  const std::vector<std::string> with_time = csv::splitRow(timestampHeader());
  if (row.fields != header && row.fields != with_time) {
    if (why)
      *why = path + ":" + std::to_string(row.line) + ": expected the header " +
             kObservationLogHeader + " (optionally followed by ," + kObservationLogTimestampColumn +
             ")";
    return nullptr;
  }
  std::unique_ptr<ObservationLogReader> r(new ObservationLogReader());
  r->impl_ = std::make_unique<Impl>();
  r->impl_->in = std::move(in);
  r->impl_->header = row.fields;
  return r;
}

bool ObservationLogReader::next(ObservationRow* out, std::string* why) {
  if (why) why->clear();
  csv::Row row;
  csv::Reader& in = *impl_->in;
  if (!in.next(&row)) return false;
  const auto& h = impl_->header;
  if (row.fields.size() != h.size()) {
    if (why)
      *why = in.path() + ":" + std::to_string(row.line) + ": expected " + std::to_string(h.size()) +
             " fields, got " + std::to_string(row.fields.size());
    return false;
  }
  const auto& f = row.fields;
  ObservationRow r;
  r.line = row.line;
  double* doubles[] = {&r.camera.r.x(), &r.camera.r.y(), &r.camera.theta};
  if (!csv::parseInt(f[0], in.at(row, 0, &h), &r.frame, why)) return false;
  for (std::size_t i = 0; i < 3; ++i)
    if (!csv::parseDouble(f[1 + i], in.at(row, 1 + i, &h), doubles[i], why)) return false;
  if (!csv::parseInt(f[4], in.at(row, 4, &h), &r.tag_id, why)) return false;
  double* pixels[] = {&r.u_left, &r.u_right, &r.x_left, &r.x_right};
  for (std::size_t i = 0; i < 4; ++i)
    if (!csv::parseDouble(f[5 + i], in.at(row, 5 + i, &h), pixels[i], why)) return false;
  // est_x, est_y, cov_xx, cov_xy, cov_yy (columns 9..13): all empty (no estimate) or all numbers.
  const auto empties =
      std::count_if(f.begin() + 9, f.begin() + 14, [](const std::string& v) { return v.empty(); });
  if (empties != 0 && empties != 5) {
    if (why)
      *why = in.path() + ":" + std::to_string(row.line) +
             ": est_x, est_y, cov_xx, cov_xy and cov_yy must all be empty (no estimate) or all "
             "be numbers";
    return false;
  }
  if (empties == 0) {
    double e[5];
    for (std::size_t i = 0; i < 5; ++i)
      if (!csv::parseDouble(f[9 + i], in.at(row, 9 + i, &h), &e[i], why)) return false;
    r.estimate = Vec2(e[0], e[1]);
    Mat2 cov;
    cov << e[2], e[3], e[3], e[4];
    r.covariance = cov;
  }
  if (f[14].empty() != f[15].empty()) {
    if (why)
      *why = in.path() + ":" + std::to_string(row.line) +
             ": true_x and true_y must both be empty or both be numbers";
    return false;
  }
  if (!f[14].empty()) {
    Vec2 t;
    if (!csv::parseDouble(f[14], in.at(row, 14, &h), &t.x(), why) ||
        !csv::parseDouble(f[15], in.at(row, 15, &h), &t.y(), why))
      return false;
    r.truth = t;
  }
  if (h.size() > kColumns && !f[kColumns].empty()) {
    std::int64_t t = 0;
    if (!csv::parseInt64(f[kColumns], in.at(row, kColumns, &h), &t, why)) return false;
    r.timestamp_ns = t;
  }
  *out = r;
  return true;
}

const std::string& ObservationLogReader::truncation() const {
  return impl_->in->truncation();
}

std::optional<std::vector<ObservationRow>> readObservationLog(const std::string& path,
                                                              std::string* why,
                                                              std::vector<std::string>* warnings) {
  std::string err;
  auto reader = ObservationLogReader::open(path, &err);
  if (!reader) {
    if (why) *why = err;
    return std::nullopt;
  }
  std::vector<ObservationRow> rows;
  ObservationRow row;
  while (reader->next(&row, &err)) rows.push_back(row);
  if (!err.empty()) {
    if (why) *why = err;
    return std::nullopt;
  }
  if (warnings && !reader->truncation().empty()) warnings->push_back(reader->truncation());
  return rows;
}

}  // namespace nbv
