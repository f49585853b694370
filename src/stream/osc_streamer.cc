#include "facecap/stream/osc_streamer.h"

#include <lo/lo.h>
#include <netdb.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include "facecap/core/error.h"
#include "facecap/perform/frame_latency.h"

namespace facecap::stream {
namespace {

int ParsePort(const std::string& text, const std::string& url, const char* what) {
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos)
    throw Error("--stream '" + url + "': " + what + " '" + text + "' is not a port number (1-65535)");
  const int port = std::stoi(text);
  if (port < 1 || port > 65535) throw Error("--stream '" + url + "': " + what + " " + text + " is outside 1-65535");
  return port;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::floor(q * (v.size() - 1) + 0.5)));
  return v[k];
}

void AddFloats(lo_message m, std::initializer_list<double> values) {
  for (double v : values) lo_message_add_float(m, static_cast<float>(v));
}

}  // namespace

StreamFrame MakeStreamFrame(const perform::PerformedFrame& frame, const perform::ArkitValues& arkit,
                            const perform::HeadSample& head, const std::vector<std::string>& dof_names,
                            const std::vector<std::string>& labels,
                            const std::vector<std::optional<Eigen::Vector3d>>& markers_in_head_mm,
                            const std::vector<std::string>& statuses) {
  StreamFrame s;
  s.index = frame.index;
  s.time_s = frame.time_s;
  s.capture_time_s = frame.capture_time_s;
  const auto& names = perform::ArkitChannelNames();
  s.blend_names.assign(names.begin(), names.end());
  s.blend_values.assign(arkit.begin(), arkit.end());
  const Eigen::Index n = std::min<Eigen::Index>(frame.dofs.size(), static_cast<Eigen::Index>(dof_names.size()));
  for (Eigen::Index d = 0; d + 1 < n; ++d) {
    s.muscle_names.push_back(dof_names[d]);
    s.muscle_values.push_back(frame.dofs[d]);
  }
  if (n > 0) s.jaw_rad = frame.dofs[n - 1];
  s.head = head;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t m = 0; m < labels.size(); ++m) {
    StreamMarker mk;
    mk.label = labels[m];
    mk.position_mm = m < markers_in_head_mm.size() && markers_in_head_mm[m] ? *markers_in_head_mm[m]
                                                                            : Eigen::Vector3d::Constant(nan);
    mk.status = m < statuses.size() ? statuses[m] : (markers_in_head_mm[m] ? "tracked" : "lost");
    s.markers.push_back(mk);
  }
  return s;
}

std::string OscUrl::ToString() const {
  return "osc://" + host + ":" + std::to_string(port) + (local_port ? "?from=" + std::to_string(local_port) : "");
}

OscUrl ParseOscUrl(const std::string& url) {
  std::string rest;
  for (const char* scheme : {"osc://", "osc.udp://"})
    if (url.rfind(scheme, 0) == 0) rest = url.substr(std::strlen(scheme));
  if (rest.empty()) throw Error("--stream '" + url + "': expected osc://HOST:PORT (e.g. osc://127.0.0.1:39539)");
  OscUrl out;
  const size_t q = rest.find('?');
  std::string query;
  if (q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  std::string host, port;
  if (!rest.empty() && rest[0] == '[') {  // [IPv6]:port
    const size_t close = rest.find(']');
    if (close == std::string::npos) throw Error("--stream '" + url + "': unclosed '[' in the host");
    host = rest.substr(1, close - 1);
    if (close + 1 >= rest.size() || rest[close + 1] != ':')
      throw Error("--stream '" + url + "': no port after the host");
    port = rest.substr(close + 2);
  } else {
    const size_t colon = rest.rfind(':');
    if (colon == std::string::npos) throw Error("--stream '" + url + "': no port (osc://HOST:PORT)");
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
  }
  if (host.empty()) throw Error("--stream '" + url + "': no host (osc://HOST:PORT)");
  if (host.find_first_of("/ @") != std::string::npos) throw Error("--stream '" + url + "': bad host '" + host + "'");
  out.host = host;
  out.port = ParsePort(port, url, "port");
  if (!query.empty()) {
    if (query.rfind("from=", 0) != 0)
      throw Error("--stream '" + url + "': unknown option '" + query + "' (only ?from=LOCAL_PORT)");
    out.local_port = ParsePort(query.substr(5), url, "local port");
  }
  return out;
}

std::optional<StreamFormat> ParseStreamFormat(const std::string& name) {
  if (name == "vmc") return StreamFormat::kVmc;
  if (name == "facecap") return StreamFormat::kFacecap;
  return std::nullopt;
}

const char* StreamFormatName(StreamFormat format) { return format == StreamFormat::kVmc ? "vmc" : "facecap"; }

struct OscStreamer::Impl {
  lo_address target = nullptr;
  lo_server from = nullptr;
  ~Impl() {
    if (target) lo_address_free(target);
    if (from) lo_server_free(from);
  }
};

namespace {
std::string g_server_error;  // liblo's error handler has no user pointer; only used during construction
void OnServerError(int num, const char* msg, const char* where) {
  g_server_error = std::string(msg ? msg : "error") + (where ? std::string(" (") + where + ")" : "") + " [" +
                   std::to_string(num) + "]";
}
}  // namespace

OscStreamer::OscStreamer(const OscUrl& url, StreamFormat format)
    : impl_(std::make_unique<Impl>()), url_(url), format_(format) {
  if (url.host.empty() || url.port < 1 || url.port > 65535) throw Error("stream: invalid target " + url.ToString());
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(url.host.c_str(), std::to_string(url.port).c_str(), &hints, &found);
  if (rc != 0 || !found)
    throw Error("stream: cannot resolve host '" + url.host + "' (" + gai_strerror(rc) + "); nothing was streamed");
  freeaddrinfo(found);
  if (url.local_port) {
    g_server_error.clear();
    impl_->from = lo_server_new_with_proto(std::to_string(url.local_port).c_str(), LO_UDP, OnServerError);
    if (!impl_->from)
      throw Error("stream: cannot send from local UDP port " + std::to_string(url.local_port) +
                  " (in use by another program?" + (g_server_error.empty() ? "" : " liblo: " + g_server_error) + ")");
  }
  impl_->target = lo_address_new(url.host.c_str(), std::to_string(url.port).c_str());
  if (!impl_->target) throw Error("stream: liblo could not make an address for " + url.ToString());
}

OscStreamer::~OscStreamer() = default;

bool OscStreamer::Send(const StreamFrame& f) {
  lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  auto add = [&](const std::string& path, lo_message m) { lo_bundle_add_message(bundle, path.c_str(), m); };
  const size_t nb = std::min(f.blend_names.size(), f.blend_values.size());
  if (format_ == StreamFormat::kVmc) {
    lo_message ok = lo_message_new();
    lo_message_add_int32(ok, 1);                       // loaded
    lo_message_add_int32(ok, 3);                       // calibration state: calibrated
    lo_message_add_int32(ok, 0);                       // calibration mode: normal
    lo_message_add_int32(ok, f.head.tracked ? 1 : 0);  // tracking status
    add("/VMC/Ext/OK", ok);
    lo_message t = lo_message_new();
    lo_message_add_float(t, static_cast<float>(f.time_s));
    add("/VMC/Ext/T", t);
    const perform::UnityPose u = perform::ToUnity(f.head);
    lo_message bone = lo_message_new();
    lo_message_add_string(bone, "Head");
    AddFloats(bone, {u.position_m.x(), u.position_m.y(), u.position_m.z(), u.rotation_xyzw[0], u.rotation_xyzw[1],
                     u.rotation_xyzw[2], u.rotation_xyzw[3]});
    add("/VMC/Ext/Bone/Pos", bone);
    for (size_t i = 0; i < nb; ++i) {
      lo_message m = lo_message_new();
      lo_message_add_string(m, f.blend_names[i].c_str());
      lo_message_add_float(m, static_cast<float>(f.blend_values[i]));
      add("/VMC/Ext/Blend/Val", m);
    }
    add("/VMC/Ext/Blend/Apply", lo_message_new());
  } else {
    lo_message frame = lo_message_new();
    lo_message_add_int32(frame, static_cast<int32_t>(f.index));
    lo_message_add_double(frame, f.time_s);
    lo_message_add_double(frame, f.capture_time_s);
    add("/facecap/frame", frame);
    for (size_t i = 0; i < std::min(f.muscle_names.size(), f.muscle_values.size()); ++i) {
      lo_message m = lo_message_new();
      lo_message_add_float(m, static_cast<float>(f.muscle_values[i]));
      add("/facecap/muscle/" + f.muscle_names[i], m);
    }
    lo_message jaw = lo_message_new();
    lo_message_add_float(jaw, static_cast<float>(f.jaw_rad));
    add("/facecap/jaw", jaw);
    lo_message head = lo_message_new();
    const Eigen::Quaterniond q = f.head.rotation;
    AddFloats(head, {q.x(), q.y(), q.z(), q.w(), f.head.translation_mm.x(), f.head.translation_mm.y(),
                     f.head.translation_mm.z()});
    lo_message_add_int32(head, f.head.tracked ? 1 : 0);
    add("/facecap/head", head);
    for (size_t i = 0; i < nb; ++i) {
      lo_message m = lo_message_new();
      lo_message_add_float(m, static_cast<float>(f.blend_values[i]));
      add("/facecap/blend/" + f.blend_names[i], m);
    }
    for (const auto& mk : f.markers) {
      lo_message m = lo_message_new();
      AddFloats(m, {mk.position_mm.x(), mk.position_mm.y(), mk.position_mm.z()});
      lo_message_add_string(m, mk.status.c_str());
      add("/facecap/marker/" + mk.label, m);
    }
  }
  const int bytes =
      impl_->from ? lo_send_bundle_from(impl_->target, impl_->from, bundle) : lo_send_bundle(impl_->target, bundle);
  const double sent_s = perform::SteadyClockNowS();
  lo_bundle_free_recursive(bundle);
  if (bytes < 0) {
    ++stats_.send_errors;
    const char* why = lo_address_errstr(impl_->target);
    stats_.last_error = "stream: sending frame " + std::to_string(f.index) + " to " + url_.ToString() + " failed (" +
                        (why ? why : "unknown error") + ")";
    return false;
  }
  ++stats_.frames_sent;
  stats_.bytes_sent += static_cast<size_t>(bytes);
  const double capture_s = std::isfinite(f.capture_time_s) ? f.capture_time_s : sent_s;
  const double latency_ms = 1000.0 * (sent_s - capture_s);
  if (latencies_ms_.size() < 1000000) latencies_ms_.push_back(latency_ms);
  stats_.latency_latest_ms = latency_ms;
  recent_send_s_.push_back(sent_s);
  while (recent_send_s_.size() > 1 && sent_s - recent_send_s_.front() > 1.0) recent_send_s_.pop_front();
  return true;
}

StreamStats OscStreamer::counts() const {
  StreamStats s = stats_;
  if (recent_send_s_.size() >= 2) {
    const double span = recent_send_s_.back() - recent_send_s_.front();
    s.packets_per_s = span > 0 ? (recent_send_s_.size() - 1) / span : 0.0;
  }
  return s;
}

StreamStats OscStreamer::stats() const {
  StreamStats s = counts();
  s.latency_median_ms = Percentile(latencies_ms_, 0.5);
  s.latency_p95_ms = Percentile(latencies_ms_, 0.95);
  s.latency_max_ms = latencies_ms_.empty() ? std::numeric_limits<double>::quiet_NaN()
                                           : *std::max_element(latencies_ms_.begin(), latencies_ms_.end());
  return s;
}

double ReplayClock::WaitUntil(double take_time_s) {
  const double now = perform::SteadyClockNowS();
  if (!started_) {
    started_ = true;
    start_host_s_ = now;
    start_take_s_ = take_time_s;
    return now;
  }
  double due = start_host_s_ + (take_time_s - start_take_s_);
  if (now - due > max_behind_s_) {  // behind schedule: slip the schedule to now
    start_host_s_ += now - due;
    due = now;
    ++slips_;
  }
  if (due > now) std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
  return due;
}

}  // namespace facecap::stream
