// YAML -> Config with validation. Exceptions are used here only (ConfigError).
#include "config/config.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include <grp.h>
#include <sys/un.h>

#include <yaml-cpp/yaml.h>

#include "attention/strategy.h"
#include "common/printable.h"
#include "config/config_json.h"
#include "runtime/threads.h"
#include "saliency/weights.h"
#include "sim/bounded_file.h"

namespace saccade::daemon {
namespace {

// Carries the file name so every message can say file:line:column.
struct Ctx {
  std::string name;
  std::string base_dir;
};

[[noreturn]] void fail(const Ctx& ctx, const YAML::Mark& mark, const std::string& field, const std::string& what) {
  std::ostringstream os;
  os << ctx.name;
  if (mark.line >= 0) os << ":" << mark.line + 1 << ":" << mark.column + 1;
  os << ": " << (field.empty() ? std::string("(top level)") : field) << ": " << what;
  throw ConfigError(os.str());
}

std::string typeName(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Scalar:
      return "the scalar '" + n.Scalar() + "'";
    case YAML::NodeType::Null:
      return "null";
    default:
      return "undefined";
  }
}

// Reads one YAML mapping: every key must be consumed by a reader call, or finish() names it.
class MapReader {
 public:
  MapReader(const Ctx& ctx, const YAML::Node& node, std::string path) : ctx_(ctx), node_(node), path_(std::move(path)) {
    if (!node_.IsMap()) fail(ctx_, node_.Mark(), path_, "expected a mapping, got " + typeName(node_));
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      if (!keys_.insert(key).second) fail(ctx_, it->first.Mark(), field(key), "duplicate key");
    }
  }

  std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  // Calls fn with the node of key when present.
  void with(const std::string& key, const std::function<void(const YAML::Node&, const std::string&)>& fn) {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      if (it->first.as<std::string>() == key) {
        used_.insert(key);
        fn(it->second, field(key));
        return;
      }
    }
  }

  void boolean(const std::string& key, bool& out) {
    with(key, [&](const YAML::Node& n, const std::string& f) {
      bool v = false;
      if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
        fail(ctx_, n.Mark(), f, "expected true or false, got " + typeName(n));
      out = v;
    });
  }

  void integer(const std::string& key, int& out, long lo, long hi) {
    with(key, [&](const YAML::Node& n, const std::string& f) { out = toInt(n, f, lo, hi); });
  }

  void number(const std::string& key, double& out, double lo, double hi) {
    with(key, [&](const YAML::Node& n, const std::string& f) { out = toDouble(n, f, lo, hi); });
  }

  void string(const std::string& key, std::string& out, bool allow_empty = true) {
    with(key, [&](const YAML::Node& n, const std::string& f) {
      if (n.IsNull() && allow_empty) {
        out.clear();
        return;
      }
      if (!n.IsScalar()) fail(ctx_, n.Mark(), f, "expected a string, got " + typeName(n));
      if (n.Scalar().empty() && !allow_empty) fail(ctx_, n.Mark(), f, "must not be empty");
      out = n.Scalar();
    });
  }

  void choice(const std::string& key, std::string& out, const std::vector<std::string>& allowed) {
    with(key, [&](const YAML::Node& n, const std::string& f) {
      if (!n.IsScalar()) fail(ctx_, n.Mark(), f, "expected a string, got " + typeName(n));
      for (const auto& a : allowed) {
        if (n.Scalar() == a) {
          out = a;
          return;
        }
      }
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(ctx_, n.Mark(), f, "'" + n.Scalar() + "' is not one of: " + list);
    });
  }

  // A choice of two words that sets a flag: off_word false, on_word true.
  void flag(const std::string& key, bool& out, const char* off_word, const char* on_word) {
    std::string word = out ? on_word : off_word;
    choice(key, word, {off_word, on_word});
    out = word == on_word;
  }

  // A file path; relative paths are taken against the configuration file's folder.
  void path(const std::string& key, std::string& out, bool allow_empty = false) {
    with(key, [&](const YAML::Node& n, const std::string& f) {
      if (!n.IsScalar() || (n.Scalar().empty() && !allow_empty))
        fail(ctx_, n.Mark(), f, "expected a path, got " + typeName(n));
      // The system calls would see the path cut at the NUL (issue 27: control.socket bound a
      // truncated path).
      if (n.Scalar().find('\0') != std::string::npos) fail(ctx_, n.Mark(), f, "the path contains a NUL character");
      if (n.Scalar().empty()) {
        out.clear();
        return;
      }
      std::filesystem::path p(n.Scalar());
      out = p.is_absolute() || ctx_.base_dir.empty()
                ? p.string()
                : (std::filesystem::path(ctx_.base_dir) / p).lexically_normal().string();
    });
  }

  void section(const std::string& key, const std::function<void(MapReader&)>& fn) {
    with(key, [&](const YAML::Node& n, const std::string& f) {
      MapReader sub(ctx_, n, f);
      fn(sub);
      sub.finish();
    });
  }

  void finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      if (!used_.count(key)) fail(ctx_, it->first.Mark(), field(key), "unknown key");
    }
  }

  int toInt(const YAML::Node& n, const std::string& f, long lo, long hi) const {
    long v = 0;
    if (!n.IsScalar() || !YAML::convert<long>::decode(n, v))
      fail(ctx_, n.Mark(), f, "expected an integer, got " + typeName(n));
    if (v < lo || v > hi)
      fail(ctx_, n.Mark(), f,
           std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }

  double toDouble(const YAML::Node& n, const std::string& f, double lo, double hi) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || v != v)
      fail(ctx_, n.Mark(), f, "expected a number, got " + typeName(n));
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << n.Scalar() << " is outside [" << lo << ", " << hi << "]";
      fail(ctx_, n.Mark(), f, os.str());
    }
    return v;
  }

  const Ctx& ctx() const { return ctx_; }

 private:
  const Ctx& ctx_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> keys_;
  std::set<std::string> used_;
};

void readControl(MapReader& r, ControlConfig& c) {
  r.with("socket", [&](const YAML::Node& n, const std::string& f) {
    r.path("socket", c.socket);
    // sun_path holds 108 bytes with the terminating NUL; start-up cannot bind a longer one.
    if (c.socket.size() >= sizeof(sockaddr_un{}.sun_path))
      fail(r.ctx(), n.Mark(), f,
           "the path has " + std::to_string(c.socket.size()) + " bytes; a UNIX socket path may have at most " +
               std::to_string(sizeof(sockaddr_un{}.sun_path) - 1));
  });
  r.string("group", c.group);
  r.with("group", [&](const YAML::Node& n, const std::string& f) {
    // getgrnam() would see the name cut at a NUL; no system takes names longer than 256 bytes.
    if (c.group.find('\0') != std::string::npos) fail(r.ctx(), n.Mark(), f, "the group name contains a NUL character");
    if (c.group.size() > 256)
      fail(r.ctx(), n.Mark(), f,
           "a group name of " + std::to_string(c.group.size()) + " bytes; at most 256 are allowed");
    c.group_at = r.ctx().name + ":" + std::to_string(n.Mark().line + 1) + ":" + std::to_string(n.Mark().column + 1);
  });
  r.with("socket_mode", [&](const YAML::Node& n, const std::string& f) {
    // Written as an octal string ("0660") or a number; only owner and group bits make sense.
    if (!n.IsScalar()) fail(r.ctx(), n.Mark(), f, "expected an octal mode such as \"0660\", got " + typeName(n));
    std::size_t used = 0;
    int mode = 0;
    try {
      mode = std::stoi(n.Scalar(), &used, 8);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != n.Scalar().size()) fail(r.ctx(), n.Mark(), f, "'" + n.Scalar() + "' is not an octal mode");
    if (mode & ~0770) fail(r.ctx(), n.Mark(), f, "other users must get no access (mode " + n.Scalar() + ")");
    if ((mode & 0600) != 0600) fail(r.ctx(), n.Mark(), f, "the owner needs read and write (mode " + n.Scalar() + ")");
    c.socket_mode = mode;
  });
  r.integer("max_clients", c.max_clients, 1, 4096);
  r.integer("max_line_bytes", c.max_line_bytes, 64, 1 << 20);
  r.number("idle_timeout_s", c.idle_timeout_s, 0.1, 86400);
  r.integer("max_output_bytes", c.max_output_bytes, 4096, 64 << 20);
  r.number("unread_timeout_s", c.unread_timeout_s, 0.1, 86400);
  r.number("drop_grace_s", c.drop_grace_s, 0.1, 60);
  r.number("reply_timeout_s", c.reply_timeout_s, 0.1, 600);
  r.number("search_reply_timeout_s", c.search_reply_timeout_s, 0.1, 600);
  r.integer("max_requests_per_client", c.max_requests_per_client, 1, 64);
  r.number("max_connects_per_uid_s", c.max_connects_per_uid_s, 1, 100000);
}

void readThreads(MapReader& r, ThreadConfig& c) {
  r.integer("saliency_workers", c.saliency_workers, 1, kMaxSaliencyWorkers);
  r.boolean("realtime", c.realtime);
  r.with("cpus", [&](const YAML::Node& n, const std::string& f) {
    if (!n.IsSequence()) fail(r.ctx(), n.Mark(), f, "expected a list of CPU numbers, got " + typeName(n));
    c.cpus.clear();
    for (std::size_t i = 0; i < n.size(); ++i)
      c.cpus.push_back(r.toInt(n[i], f + "[" + std::to_string(i) + "]", 0, 1023));
  });
  r.number("heartbeat_timeout_s", c.heartbeat_timeout_s, 0.1, 600);
  r.integer("malloc_arenas", c.malloc_arenas, 0, 64);
  r.integer("compute_nice", c.compute_nice, 0, 19);
}

// attention: into attention::AttentionParams (bands on the 0..255 scale, descending and disjoint).
void readAttention(MapReader& r, attention::AttentionParams& a) {
  r.with("bands", [&](const YAML::Node& n, const std::string& f) {
    if (!n.IsSequence() || n.size() == 0)
      fail(r.ctx(), n.Mark(), f, "expected a non-empty list of [min, max] pairs, got " + typeName(n));
    a.bands.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string fi = f + "[" + std::to_string(i) + "]";
      const YAML::Node b = n[i];
      if (!b.IsSequence() || b.size() != 2) fail(r.ctx(), b.Mark(), fi, "expected [min, max], got " + typeName(b));
      const int lo = r.toInt(b[0], fi + ".min", 0, 255), hi = r.toInt(b[1], fi + ".max", 0, 255);
      if (lo > hi) fail(r.ctx(), b.Mark(), fi, "min is above max");
      // Descending and disjoint (touching ends allowed): a region in two bands would be fixated
      // twice, and the bands hand over in order.
      if (!a.bands.empty() && hi > a.bands.back().tmin)
        fail(r.ctx(), b.Mark(), fi,
             "[" + std::to_string(lo) + ", " + std::to_string(hi) + "] overlaps or comes above the band before it [" +
                 std::to_string(static_cast<int>(a.bands.back().tmin)) + ", " +
                 std::to_string(static_cast<int>(a.bands.back().tmax)) +
                 "]; bands go from the most salient down and do not overlap");
      a.bands.push_back({static_cast<double>(lo), static_cast<double>(hi)});
    }
  });
  r.number("min_region_px", a.min_region_px, 1, 1 << 20);
  r.integer("max_candidates", a.max_candidates, 1, 1000);
  r.boolean("lower_bands", a.lower_bands);
  r.boolean("scale_to_unfixated", a.scale_to_unfixated);
  r.integer("inhibition_radius", a.inhibition_radius, 0, 64);
  r.number("distractor_noise_scale", a.distractor_noise_scale, 1, 1e6);
}

// kalman: into attention::KalmanParams. Each of q, r and p0 is a number (every group) or a mapping
// {cm, fm_i, fm_c, fm_o} (the groups given; the rest keep their defaults). r is rho in weight
// units: R = rho / n^2 for a group of n weights, the same gain in every group for the same rho.
void readKalman(MapReader& r, attention::KalmanParams& k) {
  static constexpr std::array<const char*, saliency::kNumGroups> kGroups{"cm", "fm_i", "fm_c", "fm_o"};
  auto perGroup = [&](const char* key, std::array<double, saliency::kNumGroups>& out, double lo, double hi) {
    r.with(key, [&](const YAML::Node& n, const std::string& f) {
      if (n.IsScalar()) {
        out.fill(r.toDouble(n, f, lo, hi));
        return;
      }
      if (!n.IsMap())
        fail(r.ctx(), n.Mark(), f, "expected a number or a mapping {cm, fm_i, fm_c, fm_o}, got " + typeName(n));
      MapReader groups(r.ctx(), n, f);
      for (std::size_t g = 0; g < kGroups.size(); ++g) groups.number(kGroups[g], out[g], lo, hi);
      groups.finish();
    });
  };
  auto groupSize = [](std::size_t g) {
    return static_cast<double>(saliency::groupRange(static_cast<saliency::Group>(g)).size);
  };
  std::array<double, saliency::kNumGroups> rho{};
  for (std::size_t g = 0; g < rho.size(); ++g) rho[g] = k.r[g] * groupSize(g) * groupSize(g);
  perGroup("q", k.q, 0, 1e6);
  perGroup("r", rho, 1e-12, 1e6);
  perGroup("p0", k.p0, 0, 1e6);
  for (std::size_t g = 0; g < rho.size(); ++g) k.r[g] = rho[g] / (groupSize(g) * groupSize(g));
}

// Runs a driver's section parser and turns its exception into a ConfigError (the message already
// names file:line:column and the key).
template <typename Fn>
void driverSection(const Ctx& ctx, Fn&& fn) {
  try {
    fn();
  } catch (const camera::CameraConfigError& e) {
    throw ConfigError(e.what());
  } catch (const pantilt::PtuConfigError& e) {
    throw ConfigError(e.what());
  } catch (const YAML::Exception& e) {
    fail(ctx, e.mark, "", e.msg);
  }
}

// Keys the daemon used to read, and what replaced them (a clearer message than "unknown key").
const std::pair<const char*, const char*> kMovedCameraKeys[] = {
    {"wide_width", "camera.left.width (and camera.right.width)"},
    {"wide_height", "camera.left.height (and camera.right.height)"},
    {"wide_fps", "camera.left.fps (and camera.right.fps)"},
    {"tele_width", "camera.tele.width"},
    {"tele_height", "camera.tele.height"},
    {"left_device", "camera.left.device"},
    {"right_device", "camera.right.device"},
    {"tele_device", "camera.tele.device"},
};
const std::pair<const char*, const char*> kMovedPtuKeys[] = {
    {"device", "ptu.canopen.interface or ptu.modbus.device"},
    {"node_id", "ptu.canopen.pan.node_id and ptu.canopen.tilt.node_id"},
};

void readCamera(const Ctx& ctx, const YAML::Node& n, const std::string& f, Config& c) {
  MapReader r(ctx, n, f);
  for (const auto& moved : kMovedCameraKeys) {
    const char* old_key = moved.first;  // not a structured binding: clang 14 cannot capture one
    const char* now = moved.second;
    r.with(old_key, [&](const YAML::Node& v, const std::string& fld) {
      fail(ctx, v.Mark(), fld, std::string("replaced by ") + now + " (docs/config.md, \"Cameras\")");
    });
  }
  r.integer("frame_pool", c.camera.frame_pool, 2, 256);
  bool rig = false;
  for (const char* key : {"left", "right", "tele", "side_by_side", "rectification"})
    r.with(key, [&](const YAML::Node&, const std::string&) { rig = true; });
  r.finish();
  const bool webcam = c.drivers.camera == "webcam";
  if (!rig && c.drivers.camera != "v4l2" && !webcam) return;  // the simulated cameras come from the scene
  driverSection(ctx, [&] { c.camera.rig = camera::parseCameraRig(n, ctx.name, webcam); });
  c.camera.has_rig = true;
  if (c.drivers.camera == "v4l2" && !c.camera.rig.tele)
    fail(ctx, n.Mark(), "camera.tele", "missing: drivers.camera: v4l2 verifies on the telephoto camera");
}

void readPtu(const Ctx& ctx, const YAML::Node& n, Config& c) {
  if (n && n.IsMap()) {
    for (const auto& [old_key, now] : kMovedPtuKeys) {
      if (const YAML::Node v = n[old_key])
        fail(ctx, v.Mark(), std::string("ptu.") + old_key, std::string("replaced by ") + now);
    }
  }
  driverSection(ctx, [&] { c.ptu.driver = pantilt::parsePtuConfig(n, c.drivers.ptu, ctx.name); });
  c.ptu.stabilisation_s = c.ptu.driver.stabilisation.max_wait_s;
}

template <std::size_t N>
void readFixed(MapReader& r, const std::string& key, std::array<double, N>& out, double lo, double hi,
               const char* what = "[x, y, z] in metres") {
  r.with(key, [&](const YAML::Node& n, const std::string& f) {
    if (!n.IsSequence() || n.size() != N)
      fail(r.ctx(), n.Mark(), f, std::string("expected ") + what + ", got " + typeName(n));
    for (std::size_t i = 0; i < N; ++i) out[i] = r.toDouble(n[i], f + "[" + std::to_string(i) + "]", lo, hi);
  });
}

void readTriple(MapReader& r, const std::string& key, std::array<double, 3>& out, double lo, double hi) {
  readFixed(r, key, out, lo, hi);
}

// The same keys (and ranges) as a scene file's head: block, less the sizes the cameras give.
void readHead(MapReader& r, HeadConfig& h) {
  r.section("wide", [&](MapReader& w) {
    w.number("hfov_deg", h.wide_hfov_deg, 10, 150);
    w.number("baseline_m", h.baseline_m, 0.01, 1);
  });
  r.section("telephoto", [&](MapReader& t) {
    t.number("hfov_deg", h.tele_hfov_deg, 1, 60);
    readTriple(t, "offset_m", h.tele_offset_m, -0.5, 0.5);
    readFixed(t, "rotation_deg", h.tele_rotation_deg, -30, 30, "a rotation vector [x, y, z] in degrees");
  });
  r.section("ptu", [&](MapReader& p) {
    readTriple(p, "origin_m", h.ptu_origin_m, -1, 1);
    readFixed(p, "rotation_deg", h.ptu_rotation_deg, -30, 30, "a rotation vector [x, y, z] in degrees");
    readFixed(p, "zero_deg", h.ptu_zero_deg, -180, 180, "[pan, tilt] in degrees");
  });
}

// With camera.rectification the rectified pair defines the wide cameras: head.wide.baseline_m
// is |T| and head.wide.hfov_deg the rectified field of view. Given as well, they must agree.
void wideFromRectification(const Ctx& ctx, const YAML::Node& root, Config& c) {
  const calib::StereoCalibration& r = *c.camera.rig.rectification;
  const double baseline = r.baseline();
  const double hfov = 2.0 * std::atan(0.5 * r.image_size.width / r.rectifiedFocal()) * 180.0 / M_PI;
  const YAML::Node head = root["head"];
  const YAML::Node wide = head && head.IsMap() ? head["wide"] : YAML::Node();
  auto check = [&](const char* key, double derived, double& value, double tolerance, double lo, double hi,
                   const char* what) {
    const std::string field = std::string("head.wide.") + key;
    if (wide && wide.IsMap() && wide[key]) {
      if (std::abs(value - derived) > tolerance)
        fail(ctx, wide[key].Mark(), field,
             std::to_string(value) + " disagrees with camera.rectification's " + what + " " + std::to_string(derived) +
                 " (leave it out: it follows the calibration)");
      return;
    }
    if (derived < lo || derived > hi)
      fail(ctx, root["camera"]["rectification"].Mark(), "camera.rectification",
           std::string("its ") + what + " " + std::to_string(derived) + " lies outside " + field + "'s range " +
               std::to_string(lo) + ".." + std::to_string(hi));
    value = derived;
  };
  check("baseline_m", baseline, c.head.baseline_m, 0.01 * baseline, 0.01, 1, "baseline |T| (m)");
  check("hfov_deg", hfov, c.head.wide_hfov_deg, 0.5, 10, 150, "rectified horizontal field of view (deg)");
}

}  // namespace

void readVerify(MapReader& r, VerifyConfig& v) {
  verify::VerifierParams& p = v.params;
  r.integer("min_inliers", p.min_inliers, 4, 100000);
  r.integer("max_attempts", p.max_attempts, 1, 100);
  r.number("ratio", p.ratio, 0.1, 1.0);
  r.with("max_features", [&](const YAML::Node& n, const std::string& f) {
    p.max_frame_features = p.max_sample_features = r.toInt(n, f, 10, 100000);
  });
  r.number("ransac_px", p.ransac_reproj_px, 0.1, 100);
  r.integer("early_negative_matches", p.early_negative_matches, 0, 100000);
  r.integer("near_miss_min_inliers", p.near_miss_min_inliers, 0, 100000);
  r.boolean("affine_look", p.affine_look);
  r.integer("affine_min_inliers", p.affine_min_inliers, 4, 100000);
  r.integer("affine_long_side", p.affine_long_side, 64, 16384);
  r.integer("affine_sample_side", p.affine_sample_side, 64, 16384);
  r.integer("affine_max_tilt_index", p.affine_max_tilt_index, 0, 6);
  r.integer("affine_view_features", p.affine_view_features, 0, 100000);
  r.number("affine_min_spread", p.affine_min_spread, 0, 1);
  r.with("max_sample_side", [&](const YAML::Node& n, const std::string& f) {
    v.max_sample_side = r.toInt(n, f, 0, 16384);
    if (v.max_sample_side > 0 && v.max_sample_side < 64)
      fail(r.ctx(), n.Mark(), f, "must be 0 (no limit) or at least 64");
  });
  r.integer("max_sample_pixels", v.max_sample_pixels, 10000, 1 << 30);
}

void readSearch(MapReader& r, SearchConfig& c) {
  search::SearchParams& s = c.params;
  r.choice("strategy", c.strategy, attention::strategyNames());
  r.boolean("sample_evidence", s.sample_evidence);
  r.number("evidence_weight", s.evidence_weight, 0, 0.99);
  r.number("evidence_full", s.evidence_full, 0.01, 1000);
  r.number("evidence_min", s.evidence_min, 0, 1000);
  r.with("evidence_weak", [&](const YAML::Node& n, const std::string& f) {
    s.evidence_weak = r.toDouble(n, f, 0, 1000);
    if (s.evidence_weak > s.evidence_min) {
      fail(r.ctx(), n.Mark(), f, "must not exceed search.evidence_min (" + std::to_string(s.evidence_min) + ")");
    }
  });
  r.boolean("cues", s.cues);
  r.number("cue_min", s.cue_min, 0.01, 1);
  r.number("exemplar_min", s.exemplar_min, 0.01, 1);
  r.boolean("complete", s.complete);
  r.number("coverage_target_fraction", s.coverage.target_fraction, 0, 0.8);
  r.number("coverage_min_new", s.coverage.min_new, 0.01, 1);
  r.number("coverage_ptu_accuracy_deg", s.coverage.ptu_accuracy_deg, 0, 5);
  r.integer("coverage_verify_attempts", s.coverage.verify_attempts, 1, 100);
  r.number("max_modelled_s", s.max_time_s, 0, 1e6);  // the key's earlier name, still read
  r.number("max_time_s", s.max_time_s, 0, 1e6);
  {
    std::string lap = search::toString(s.lap);
    r.choice("lap", lap, {"evidence", "cues", "all"});
    s.lap = lap == "all"    ? search::LapPasses::All
            : lap == "cues" ? search::LapPasses::Cues
                            : search::LapPasses::Evidence;
  }
  r.boolean("second_look", s.second_look);
  r.flag("contribution_region", s.contributions_from_box, "outline", "candidate_box");
  r.flag("contribution_cms", s.contributions_measured_cms, "retuned", "measured");
  r.boolean("verify_hint", s.verify_hint);
  r.boolean("contrast_contributions", s.contrast_contributions);
  r.integer("views", c.views, 1, 64);
  r.number("rotate_deg", c.rotate_deg, -360, 360);
  r.integer("max_fixations", s.max_fixations, 1, 100000);
  r.number("timeout_s", c.timeout_s, 0.1, 86400);
  r.path("output_dir", c.output_dir, true);  // "" turns the pictures off
}

void readDebug(MapReader& r, DebugConfig& d) {
  r.with("hang_thread", [&](const YAML::Node& n, const std::string& f) {
    if (!n.IsScalar()) fail(r.ctx(), n.Mark(), f, "expected a thread name, got " + typeName(n));
    if (!n.Scalar().empty() && !isThreadName(n.Scalar()))
      fail(r.ctx(), n.Mark(), f, "'" + n.Scalar() + "' is not a thread of threads.h");
    d.hang_thread = n.Scalar();
  });
  r.number("hang_after_s", d.hang_after_s, 0, 3600);
}

// record: and replay: (docs/recording.md).
void readRecord(MapReader& r, RecordConfig& rc) {
  r.path("dir", rc.dir, true);
  r.number("max_bytes", rc.max_bytes, 1 << 20, 1e15);
  r.path("spool_dir", rc.spool_dir, true);
  r.integer("image_slots", rc.image_slots, 2, 1024);
}

void readReplay(MapReader& r, ReplayConfig& rc) { r.path("file", rc.file, true); }

// faults: (fault injection and recovery, daemon/engine/faults.h).
void readFaults(MapReader& r, FaultsConfig& fc) {
  r.integer("seed", fc.seed, 0, 1 << 30);
  for (int k = 0; k < kNumFaultKinds; ++k) {
    FaultSpec& s = fc.spec[static_cast<std::size_t>(k)];
    r.section(toString(static_cast<FaultKind>(k)), [&](MapReader& f) {
      f.number("probability", s.probability, 0, 1);
      f.with("at", [&](const YAML::Node& n, const std::string& fld) {
        if (!n.IsSequence()) fail(r.ctx(), n.Mark(), fld, "expected a list of opportunity numbers, got " + typeName(n));
        s.at.clear();
        for (std::size_t i = 0; i < n.size(); ++i)
          s.at.push_back(f.toInt(n[i], fld + "[" + std::to_string(i) + "]", 1, 1 << 30));
      });
      f.integer("count", s.count, 1, 1000);
      f.number("delay_s", s.delay_s, 0, 600);
    });
  }
  r.section("recovery", [&](MapReader& f) {
    f.integer("camera_retries", fc.recovery.camera_retries, 0, 100);
    f.number("camera_retry_delay_s", fc.recovery.camera_retry_delay_s, 0, 10);
    f.integer("ptu_retries", fc.recovery.ptu_retries, 0, 100);
    f.integer("verifier_retries", fc.recovery.verifier_retries, 0, 100);
    f.number("move_timeout_s", fc.recovery.move_timeout_s, 0.01, 3600);
    f.number("verify_timeout_s", fc.recovery.verify_timeout_s, 0.01, 3600);
    f.number("maps_timeout_s", fc.recovery.maps_timeout_s, 0.01, 3600);
    f.number("heartbeat_loss_s", fc.recovery.heartbeat_loss_s, 0, 60);
    f.number("ptu_reconnect_s", fc.recovery.ptu_reconnect_s, 0, 600);
  });
}

// What drivers.camera needs of the camera: section.
void checkCameraDrivers(const Ctx& ctx, const YAML::Node& root, const Config& c) {
  if (c.drivers.camera == "webcam") {
    const auto mark = root["drivers"] ? root["drivers"].Mark() : root.Mark();
    if (!c.camera.has_rig)
      fail(ctx, root.Mark(), "camera.left", "drivers.camera: webcam needs camera.left (the webcam)");
    if (c.drivers.ptu != "sim")
      fail(ctx, mark, "drivers.ptu", "drivers.camera: webcam turns a virtual telephoto: set drivers.ptu: sim");
    if (c.drivers.base != "none")
      fail(ctx, mark, "drivers.base", "drivers.camera: webcam sees one view: set drivers.base: none");
  }
  if (c.drivers.camera == "v4l2" && !c.camera.has_rig)
    fail(ctx, root.Mark(), "camera",
         "drivers.camera: v4l2 needs camera.left, camera.right (or side_by_side: true) and camera.tele");
}

// Cross-field checks, reported at the section they concern.
void checkAcrossSections(const Ctx& ctx, const YAML::Node& root, const Config& c) {
  if (c.saliency.gabor_size % 2 == 0) fail(ctx, root["saliency"].Mark(), "saliency.gabor_size", "must be odd");
  if (c.drivers.camera == "sim" && c.sim.scene.empty())
    fail(ctx, root["sim"] ? root["sim"].Mark() : root.Mark(), "sim.scene",
         "the simulated cameras (drivers.camera: sim) need a scene file");
  if (c.drivers.camera == "replay" && c.replay.file.empty())
    fail(ctx, root["replay"] ? root["replay"].Mark() : root.Mark(), "replay.file",
         "drivers.camera: replay needs the recording to replay (replay.file)");
  if (c.sim.mock_hardware) {
    const auto mark = root["sim"] ? root["sim"].Mark() : root.Mark();
    if (c.sim.scene.empty()) fail(ctx, mark, "sim.mock_hardware", "needs sim.scene (the world the mock hardware sees)");
    if (c.drivers.camera != "v4l2" && c.drivers.camera != "webcam" && c.drivers.ptu != "canopen")
      fail(ctx, mark, "sim.mock_hardware",
           "mocks the V4L2 cameras and the CANopen PTU: set drivers.camera: v4l2 or webcam, or drivers.ptu: canopen");
  }
}

Config parseConfig(const std::string& text, const std::string& name, const std::string& base_dir) {
  Ctx ctx{name, base_dir};
  YAML::Node root;
  try {
    std::vector<YAML::Node> docs = YAML::LoadAll(text);
    // A second document was silently ignored (issue 27).
    for (std::size_t i = 1; i < docs.size(); ++i)
      if (!docs[i].IsNull())
        fail(ctx, docs[i].Mark(), "",
             "a second YAML document (after ---) would be ignored; keep the configuration in one document");
    if (!docs.empty()) root = docs.front();
  } catch (const YAML::ParserException& e) {
    fail(ctx, e.mark, "", "YAML syntax: " + e.msg);
  }
  Config c;
  c.path = name;
  // An empty file is more often a truncated or unwritten one than a wish for every default, and
  // start-up refuses it; `{}` asks for the defaults.
  if (root.IsNull())
    fail(ctx, root.Mark(), "", "the file is empty: nothing is configured (a truncated or unwritten file?)");

  MapReader top(ctx, root, "");
  top.section("control", [&](MapReader& r) { readControl(r, c.control); });
  top.section("threads", [&](MapReader& r) { readThreads(r, c.threads); });
  top.section("drivers", [&](MapReader& r) {
    r.choice("camera", c.drivers.camera, {"sim", "v4l2", "webcam", "replay"});
    r.choice("ptu", c.drivers.ptu, {"sim", "canopen", "modbus"});
    r.choice("base", c.drivers.base, {"sim", "external", "none"});
  });
  top.section("sim", [&](MapReader& r) {
    r.path("scene", c.sim.scene);
    r.number("time_scale", c.sim.time_scale, 0.01, 1000);
    r.integer("seed", c.sim.seed, 0, 1 << 30);
    r.boolean("mock_hardware", c.sim.mock_hardware);
    r.boolean("head_from_config", c.sim.head_from_config);
  });
  // camera:, ptu: and base: are the drivers' own sections: their parsers check every key and
  // report file:line:column; their exceptions become ConfigError here.
  top.with("camera", [&](const YAML::Node& n, const std::string& f) { readCamera(ctx, n, f, c); });
  checkCameraDrivers(ctx, root, c);
  {
    YAML::Node ptu;
    top.with("ptu", [&](const YAML::Node& n, const std::string&) { ptu = n; });
    readPtu(ctx, ptu, c);
    YAML::Node base;
    top.with("base", [&](const YAML::Node& n, const std::string&) { base = n; });
    driverSection(ctx, [&] { c.base = pantilt::parseBaseConfig(base, c.drivers.base, ctx.name); });
  }
  top.section("head", [&](MapReader& r) { readHead(r, c.head); });
  if (c.camera.rig.rectification) wideFromRectification(ctx, root, c);
  top.section("saliency", [&](MapReader& r) {
    r.integer("output_level", c.saliency.output_level, 1, 8);
    r.number("gabor_wavelength", c.saliency.gabor_wavelength, 1, 64);
    r.number("gabor_sigma", c.saliency.gabor_sigma, 0.1, 32);
    r.integer("gabor_size", c.saliency.gabor_size, 3, 63);
    r.flag("orientation_cm", c.saliency.joint_orientation, "itti", "joint");
  });
  top.section("attention", [&](MapReader& r) { readAttention(r, c.search.params.attention); });
  top.section("kalman", [&](MapReader& r) { readKalman(r, c.search.params.attention.kalman); });
  top.section("verify", [&](MapReader& r) { readVerify(r, c.verify); });
  top.section("search", [&](MapReader& r) { readSearch(r, c.search); });
  top.section("logging", [&](MapReader& r) {
    r.choice("level", c.logging.level, {"trace", "debug", "info", "warn", "error"});
    r.choice("sink", c.logging.sink, {"auto", "journal", "stderr"});
  });
  top.section("metrics", [&](MapReader& r) {
    r.path("textfile", c.metrics.textfile, true);  // "" off
    r.number("interval_s", c.metrics.interval_s, 0.5, 3600);
  });
  top.section("debug", [&](MapReader& r) { readDebug(r, c.debug); });
  top.section("faults", [&](MapReader& r) { readFaults(r, c.faults); });
  top.section("record", [&](MapReader& r) { readRecord(r, c.record); });
  top.section("replay", [&](MapReader& r) { readReplay(r, c.replay); });
  top.finish();

  // The core's own checks (they name the field; the readers above range-check every key, so
  // these fire only on what spans keys).
  if (const std::string e = c.verify.params.validate(); !e.empty()) throw ConfigError(ctx.name + ": " + e);
  if (const auto e = machineParams(c).validate(); e) throw ConfigError(ctx.name + ": " + *e);

  checkAcrossSections(ctx, root, c);
  return c;
}

search::SearchParams machineParams(const Config& c) {
  search::SearchParams p = c.search.params;
  p.stabilisation_s = c.ptu.stabilisation_s;
  p.verify_attempts = c.verify.params.max_attempts;
  return p;
}

// The most a configuration file may hold (docs/config.md).
constexpr std::size_t kMaxConfigBytes = std::size_t{4} << 20;

Config loadConfig(const std::string& path) {
  // A regular file of bounded size, or --check-config read /dev/zero until 8.4 GB (issue 27).
  std::string text;
  if (const std::string err = sim::readBoundedFile(path, kMaxConfigBytes, text); !err.empty())
    throw ConfigError(path + ": cannot read: " + err);
  const std::string base = std::filesystem::absolute(path).parent_path().string();
  Config c = parseConfig(text, path, base);
  if (!c.sim.scene.empty() && (c.drivers.camera == "sim" || c.sim.mock_hardware)) {
    if (const std::string err = sim::checkRegularFile(c.sim.scene, sim::kMaxSceneBytes); !err.empty())
      throw ConfigError(path + ": sim.scene: " + err + ": " + c.sim.scene);
  }
  return c;
}

namespace {

bool groupExists(const std::string& name) {
  std::vector<char> buf(16384);
  group gr{};
  group* found = nullptr;
  int rc = 0;
  while ((rc = getgrnam_r(name.c_str(), &gr, buf.data(), buf.size(), &found)) == ERANGE && buf.size() < (1u << 24))
    buf.resize(buf.size() * 2);
  return rc == 0 && found != nullptr;
}

}  // namespace

std::string controlGroupError(const ControlConfig& c) {
  // Start-up ran without a group that does not exist, where the operator meant to give its
  // members control (issue 27); "" is the way to say no group.
  if (c.group.empty() || groupExists(c.group)) return "";
  return (c.group_at.empty() ? std::string() : c.group_at + ": ") + "control.group: no group '" + printable(c.group) +
         "' on this system (getent group); create it, or set control.group: \"\" (only root and the daemon's "
         "own user may then change anything)";
}

std::string unsafeReloadDifferences(const Config& a, const Config& b) {
  // Threads, devices and the socket are set up once; everything the controller reads per search
  // (attention, kalman, verify, search, logging level, timeouts) is safe to swap.
  std::string diff;
  auto note = [&](bool differs, const char* name) {
    if (differs) diff += (diff.empty() ? "" : ", ") + std::string(name);
  };
  note(a.control.socket != b.control.socket || a.control.group != b.control.group ||
           a.control.socket_mode != b.control.socket_mode,
       "control.socket/group/mode");
  note(a.control.max_clients != b.control.max_clients, "control.max_clients");
  note(a.threads.saliency_workers != b.threads.saliency_workers || a.threads.realtime != b.threads.realtime ||
           a.threads.cpus != b.threads.cpus || a.threads.compute_nice != b.threads.compute_nice,
       "threads");
  note(a.drivers.camera != b.drivers.camera || a.drivers.ptu != b.drivers.ptu || a.drivers.base != b.drivers.base,
       "drivers");
  note(a.sim.scene != b.sim.scene || a.sim.time_scale != b.sim.time_scale || a.sim.seed != b.sim.seed ||
           a.sim.mock_hardware != b.sim.mock_hardware || a.sim.head_from_config != b.sim.head_from_config,
       "sim");
  // The drivers' sections configure devices at start-up; only the stabilisation bound is read per
  // move (and so may change).
  const nlohmann::json ja = toJson(a), jb = toJson(b);
  auto devicePart = [](nlohmann::json ptu) {
    for (const char* k : {"stabilisation_s", "stabilisation_early_exit", "stabilisation_min_s",
                          "stabilisation_threshold", "stabilisation_steady_pairs"})
      ptu.erase(k);
    return ptu;
  };
  note(ja["camera"] != jb["camera"], "camera");
  note(devicePart(ja["ptu"]) != devicePart(jb["ptu"]), "ptu (all but stabilisation_*)");
  note(ja["base"] != jb["base"], "base");
  note(ja["head"] != jb["head"], "head");
  note(a.saliency.output_level != b.saliency.output_level || a.saliency.gabor_size != b.saliency.gabor_size ||
           a.saliency.gabor_sigma != b.saliency.gabor_sigma ||
           a.saliency.gabor_wavelength != b.saliency.gabor_wavelength ||
           a.saliency.joint_orientation != b.saliency.joint_orientation,
       "saliency");
  note(a.debug.hang_thread != b.debug.hang_thread || a.debug.hang_after_s != b.debug.hang_after_s, "debug");
  return diff;
}

}  // namespace saccade::daemon
