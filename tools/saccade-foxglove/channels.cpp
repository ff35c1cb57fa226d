// saccade-foxglove's channels and the translation of the live stream (channels.h).
#include "channels.h"

#include <cmath>
#include <utility>

namespace saccade::foxglove {

namespace {

// ---- JSON Schema building blocks (the field names are the Foxglove schemas') ----
json object(json properties) { return {{"type", "object"}, {"properties", std::move(properties)}}; }
json number() { return {{"type", "number"}}; }
json integer() { return {{"type", "integer"}}; }
json string() { return {{"type", "string"}}; }
json boolean() { return {{"type", "boolean"}}; }
json array(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
json timeSchema() { return object({{"sec", integer()}, {"nsec", integer()}}); }
json vec3() { return object({{"x", number()}, {"y", number()}, {"z", number()}}); }
json quaternion() { return object({{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}}); }
json colour() { return object({{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}}); }
json point2() { return object({{"x", number()}, {"y", number()}}); }
json pose() { return object({{"position", vec3()}, {"orientation", quaternion()}}); }

json titled(std::string title, json s) {
  s["title"] = std::move(title);
  return s;
}

json compressedImage() {
  json s = object({{"timestamp", timeSchema()},
                   {"frame_id", string()},
                   {"data", {{"type", "string"}, {"contentEncoding", "base64"}}},
                   {"format", string()}});
  return titled("foxglove.CompressedImage", std::move(s));
}

json imageAnnotations() {
  json circle = object({{"timestamp", timeSchema()},
                        {"position", point2()},
                        {"diameter", number()},
                        {"thickness", number()},
                        {"fill_color", colour()},
                        {"outline_color", colour()}});
  json points = object({{"timestamp", timeSchema()},
                        {"type", {{"type", "integer"}, {"minimum", 0}, {"maximum", 4}}},
                        {"points", array(point2())},
                        {"outline_color", colour()},
                        {"outline_colors", array(colour())},
                        {"fill_color", colour()},
                        {"thickness", number()}});
  json text = object({{"timestamp", timeSchema()},
                      {"position", point2()},
                      {"text", string()},
                      {"font_size", number()},
                      {"text_color", colour()},
                      {"background_color", colour()}});
  return titled("foxglove.ImageAnnotations",
                object({{"circles", array(circle)}, {"points", array(points)}, {"texts", array(text)}}));
}

json frameTransform() {
  return titled("foxglove.FrameTransform", object({{"timestamp", timeSchema()},
                                                   {"parent_frame_id", string()},
                                                   {"child_frame_id", string()},
                                                   {"translation", vec3()},
                                                   {"rotation", quaternion()}}));
}

json frameTransforms() { return titled("foxglove.FrameTransforms", object({{"transforms", array(frameTransform())}})); }

json sceneUpdate() {
  json sphere = object({{"pose", pose()}, {"size", vec3()}, {"color", colour()}});
  json text = object({{"pose", pose()},
                      {"billboard", boolean()},
                      {"font_size", number()},
                      {"scale_invariant", boolean()},
                      {"color", colour()},
                      {"text", string()}});
  json entity = object({{"timestamp", timeSchema()},
                        {"frame_id", string()},
                        {"id", string()},
                        {"lifetime", object({{"sec", integer()}, {"nsec", integer()}})},
                        {"frame_locked", boolean()},
                        {"spheres", array(sphere)},
                        {"texts", array(text)}});
  json deletion = object({{"timestamp", timeSchema()}, {"type", integer()}, {"id", string()}});
  return titled("foxglove.SceneUpdate", object({{"deletions", array(deletion)}, {"entities", array(entity)}}));
}

json jointState() {
  return titled("saccade.JointState", object({{"timestamp", timeSchema()},
                                              {"name", array(string())},
                                              {"position", array(number())},
                                              {"position_deg", array(number())},
                                              {"state", string()}}));
}

json searchState() {
  return titled("saccade.SearchState", object({{"timestamp", timeSchema()},
                                               {"state", string()},
                                               {"detail", string()},
                                               {"machine_state", string()},
                                               {"end_reason", string()},
                                               {"view", integer()},
                                               {"views", integer()},
                                               {"count", integer()},
                                               {"found", integer()},
                                               {"fixations", integer()},
                                               {"progress", number()},
                                               {"modeled_time_s", number()},
                                               {"daemon_dropped", integer()}}));
}

json weightsSchema() {
  return titled("saccade.Weights", object({{"timestamp", timeSchema()},
                                           {"names", array(string())},
                                           {"values", array(number())},
                                           {"by_name", {{"type", "object"}, {"additionalProperties", number()}}}}));
}

json eventSchema() {
  return titled(
      "saccade.Event",
      {{"type", "object"},
       {"properties", {{"timestamp", timeSchema()}, {"event", string()}, {"seq", integer()}, {"message", string()}}},
       {"additionalProperties", true}});
}

json statsSchema() {
  json client = object({{"id", integer()},
                        {"subscriptions", integer()},
                        {"sent", integer()},
                        {"dropped", integer()},
                        {"queued_bytes", integer()}});
  return titled("saccade.ViewerStats", object({{"timestamp", timeSchema()},
                                               {"clients", array(client)},
                                               {"daemon_frames", integer()},
                                               {"daemon_dropped", integer()},
                                               {"connected", boolean()}}));
}

json rgba(double r, double g, double b, double a = 1) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

// The pictures' colours (daemon/output/pictures.cpp): bands red, orange, yellow, cyan, ...; verdicts.
json bandColour(int band) {
  static const json palette[] = {rgba(1, 0.2, 0.2), rgba(1, 0.6, 0), rgba(1, 1, 0), rgba(0, 1, 1), rgba(1, 0, 1)};
  return palette[std::abs(band - 1) % 5];
}

json verdictColour(const std::string& v) {
  if (v == "target") return rgba(0, 1, 0);
  if (v == "duplicate") return rgba(0, 1, 1);
  return rgba(1, 1, 1);
}

json point(double x, double y) { return {{"x", x}, {"y", y}}; }

Message make(Channel c, std::int64_t ns, const json& payload) {
  return Message{c, ns, payload.dump(-1, ' ', false, json::error_handler_t::replace)};
}

std::int64_t toNs(const json& v, std::int64_t fallback) {
  return v.is_number_integer() ? v.get<std::int64_t>() : fallback;
}

double num(const json& j, const char* key, double fallback = 0) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

}  // namespace

json stamp(std::int64_t ns) {
  if (ns < 0) ns = 0;
  return {{"sec", ns / 1'000'000'000}, {"nsec", ns % 1'000'000'000}};
}

const std::vector<ChannelInfo>& channels() {
  static const std::vector<ChannelInfo> all = {
      {kWideImage, "/wide/left/image", "foxglove.CompressedImage", compressedImage()},
      {kWideAnnotations, "/wide/left/annotations", "foxglove.ImageAnnotations", imageAnnotations()},
      {kSaliencyImage, "/saliency/image", "foxglove.CompressedImage", compressedImage()},
      {kObjectMapImage, "/object_map/image", "foxglove.CompressedImage", compressedImage()},
      {kTeleImage, "/telephoto/image", "foxglove.CompressedImage", compressedImage()},
      {kTeleAnnotations, "/telephoto/annotations", "foxglove.ImageAnnotations", imageAnnotations()},
      {kJointState, "/ptu/joint_state", "saccade.JointState", jointState()},
      {kTransforms, "/tf", "foxglove.FrameTransforms", frameTransforms()},
      {kDetections, "/detections", "foxglove.SceneUpdate", sceneUpdate()},
      {kSearchState, "/search/state", "saccade.SearchState", searchState()},
      {kWeights, "/search/weights", "saccade.Weights", weightsSchema()},
      {kEvents, "/search/events", "saccade.Event", eventSchema()},
      {kViewerStats, "/saccade_foxglove/stats", "saccade.ViewerStats", statsSchema()},
  };
  return all;
}

const ChannelInfo* findChannel(std::uint32_t id) {
  for (const auto& c : channels())
    if (c.id == id) return &c;
  return nullptr;
}

json advertise() {
  json list = json::array();
  for (const auto& c : channels())
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", "json"},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema.dump()},
                    {"schemaEncoding", "jsonschema"}});
  return {{"op", "advertise"}, {"channels", std::move(list)}};
}

std::vector<Message> Translator::translate(const json& line, std::int64_t now_ns) {
  std::vector<Message> out;
  if (!line.is_object()) return out;
  if (line.contains("live") && line["live"].is_number_integer()) {
    liveFrame(line, out);
    return out;
  }
  if (line.contains("event") && line["event"].is_string()) {
    json e = line;
    e["timestamp"] = stamp(now_ns);
    out.push_back(make(kEvents, now_ns, e));
    if (line["event"] == "fixation" && line.contains("pan") && line["pan"].is_number() && line.contains("tilt") &&
        line["tilt"].is_number()) {
      // Every move, whatever the live frames' rate: the pose each fixation was verified at.
      constexpr double kDeg = M_PI / 180.0;
      const double pan = line["pan"].get<double>(), tilt = line["tilt"].get<double>();
      out.push_back(make(kJointState, now_ns,
                         {{"timestamp", stamp(now_ns)},
                          {"name", {"pan", "tilt"}},
                          {"position", {pan * kDeg, tilt * kDeg}},
                          {"position_deg", {pan, tilt}},
                          {"state", "fixated"}}));
    }
  }
  return out;
}

void Translator::liveFrame(const json& f, std::vector<Message>& out) {
  ++frames_;
  if (f.contains("dropped") && f["dropped"].is_number_integer() && f["dropped"].get<std::int64_t>() >= 0)
    daemon_dropped_ = f["dropped"].get<std::uint64_t>();
  const std::int64_t ns = toNs(f.value("stamp_ns", json()), 0);
  const json ts = stamp(ns);
  const json images = f.value("images", json::object());
  const auto image = [&](const char* key, Channel c, const char* frame) {
    if (!images.is_object() || !images.contains(key) || !images[key].is_object()) return;
    const json& im = images[key];
    if (!im.contains("data") || !im["data"].is_string()) return;
    out.push_back(make(c, ns, {{"timestamp", ts}, {"frame_id", frame}, {"data", im["data"]}, {"format", "jpeg"}}));
  };
  image("wide_left", kWideImage, "wide_left");
  image("saliency", kSaliencyImage, "wide_left");
  image("object_map", kObjectMapImage, "wide_left");
  image("telephoto", kTeleImage, "telephoto");

  // The wide image's annotations: candidates' boxes in their band's colour, fixations as rings.
  json circles = json::array(), points = json::array(), texts = json::array();
  for (const auto& c : f.value("candidates", json::array())) {
    const json b = c.value("box", json::array());
    if (!b.is_array() || b.size() != 4) continue;
    const double x = b[0].get<double>(), y = b[1].get<double>(), w = b[2].get<double>(), h = b[3].get<double>();
    points.push_back({{"timestamp", ts},
                      {"type", 2},
                      {"points", {point(x, y), point(x + w, y), point(x + w, y + h), point(x, y + h)}},
                      {"outline_color", bandColour(c.value("band", 1))},
                      {"outline_colors", json::array()},
                      {"fill_color", rgba(0, 0, 0, 0)},
                      {"thickness", 1.5}});
  }
  for (const auto& x : f.value("fixations", json::array())) {
    const json p = x.value("wide_px", json::array());
    if (!p.is_array() || p.size() != 2) continue;
    const std::string v = x.value("verdict", "not");
    circles.push_back({{"timestamp", ts},
                       {"position", point(p[0].get<double>(), p[1].get<double>())},
                       {"diameter", 24},
                       {"thickness", 2},
                       {"fill_color", rgba(0, 0, 0, 0)},
                       {"outline_color", verdictColour(v)}});
    texts.push_back({{"timestamp", ts},
                     {"position", point(p[0].get<double>() + 14, p[1].get<double>() - 8)},
                     {"text", std::to_string(x.value("fixation", 0)) + " " + v},
                     {"font_size", 12},
                     {"text_color", verdictColour(v)},
                     {"background_color", rgba(0, 0, 0, 0.6)}});
  }
  out.push_back(make(kWideAnnotations, ns, {{"circles", circles}, {"points", points}, {"texts", texts}}));

  // The telephoto frame's annotation: the last fixation's verified outline and its caption.
  json tpoints = json::array(), ttexts = json::array();
  if (f.contains("telephoto") && f["telephoto"].is_object()) {
    const json& t = f["telephoto"];
    const std::string v = t.value("verdict", "not");
    if (t.contains("quad") && t["quad"].is_array()) {
      json pts = json::array();
      for (const auto& q : t["quad"])
        if (q.is_array() && q.size() == 2) pts.push_back(point(q[0].get<double>(), q[1].get<double>()));
      tpoints.push_back({{"timestamp", ts},
                         {"type", 2},
                         {"points", pts},
                         {"outline_color", verdictColour(v)},
                         {"outline_colors", json::array()},
                         {"fill_color", rgba(0, 0, 0, 0)},
                         {"thickness", 3}});
    }
    ttexts.push_back({{"timestamp", ts},
                      {"position", point(8, 20)},
                      {"text", "fixation " + std::to_string(t.value("fixation", 0)) + ": " + v + " (" +
                                   std::to_string(t.value("inliers", 0)) + " inliers)"},
                      {"font_size", 14},
                      {"text_color", verdictColour(v)},
                      {"background_color", rgba(0, 0, 0, 0.6)}});
  }
  out.push_back(make(kTeleAnnotations, ns, {{"circles", json::array()}, {"points", tpoints}, {"texts", ttexts}}));

  // The PTU: a joint state, and the transform of the telephoto's mount (pan about z, tilt about y).
  const json ptu = f.value("ptu", json::object());
  const double pan = num(ptu, "pan"), tilt = num(ptu, "tilt");
  constexpr double kDeg = M_PI / 180.0;
  out.push_back(make(kJointState, ns,
                     {{"timestamp", ts},
                      {"name", {"pan", "tilt"}},
                      {"position", {pan * kDeg, tilt * kDeg}},
                      {"position_deg", {pan, tilt}},
                      {"state", ptu.value("state", "")}}));
  // Pan positive to the right (seen from above) is a negative turn about z (up); tilt positive
  // up is a negative turn about y (left).
  const double yaw = -pan * kDeg, pitch = -tilt * kDeg;
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2), cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double heading = num(f, "heading") * kDeg;
  out.push_back(
      make(kTransforms, ns,
           {{"transforms",
             {{{"timestamp", ts},
               {"parent_frame_id", "room"},
               {"child_frame_id", "base"},
               {"translation", {{"x", 0}, {"y", 0}, {"z", 0}}},
               {"rotation", {{"x", 0}, {"y", 0}, {"z", std::sin(-heading / 2)}, {"w", std::cos(-heading / 2)}}}},
              {{"timestamp", ts},
               {"parent_frame_id", "base"},
               {"child_frame_id", "ptu"},
               {"translation", {{"x", 0}, {"y", 0}, {"z", 0}}},
               {"rotation", {{"x", -sy * sp}, {"y", cy * sp}, {"z", sy * cp}, {"w", cy * cp}}}}}}}));

  // Detections: a sphere and a label at each target's 3D position (the room's frame), sent when
  // the list grows and with every tenth frame (a viewer that joins late gets them).
  const json dets = f.value("detections", json::array());
  if (dets.is_array() && (dets.size() != detections_ || frames_ % 10 == 1)) {
    detections_ = dets.size();
    json entities = json::array();
    for (const auto& d : dets) {
      if (!d.contains("position") || !d["position"].is_object()) continue;
      const json& p = d["position"];
      const json ps = {{"position", {{"x", num(p, "x")}, {"y", num(p, "y")}, {"z", num(p, "z")}}},
                       {"orientation", {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}}}};
      json label = ps;
      label["position"]["z"] = num(p, "z") + 0.15;
      entities.push_back(
          {{"timestamp", ts},
           {"frame_id", "room"},
           {"id", "target-" + std::to_string(d.value("target", 0))},
           {"lifetime", {{"sec", 0}, {"nsec", 0}}},
           {"frame_locked", false},
           {"metadata", json::array()},
           {"spheres",
            {{{"pose", ps}, {"size", {{"x", 0.12}, {"y", 0.12}, {"z", 0.12}}}, {"color", rgba(0, 1, 0, 0.8)}}}},
           {"texts",
            {{{"pose", label},
              {"billboard", true},
              {"font_size", 14},
              {"scale_invariant", true},
              {"color", rgba(1, 1, 1)},
              {"text", "target " + std::to_string(d.value("target", 0)) + " (fixation " +
                           std::to_string(d.value("fixation", 0)) + ")"}}}}});
    }
    out.push_back(make(kDetections, ns, {{"deletions", json::array()}, {"entities", entities}}));
  }

  const json s = f.value("search", json::object());
  const int count = s.value("count", 0);
  json state = {{"timestamp", ts},
                {"state", f.value("state", "")},
                {"detail", f.value("detail", "")},
                {"machine_state", s.value("machine_state", "")},
                {"end_reason", s.value("end_reason", "")},
                {"view", s.value("view", 0)},
                {"views", s.value("views", 0)},
                {"count", count},
                {"found", s.value("found", 0)},
                {"fixations", s.value("fixations", 0)},
                {"progress", count > 0 ? static_cast<double>(s.value("found", 0)) / count : 0.0},
                {"modeled_time_s", s.value("modeled_time_s", 0.0)},
                {"daemon_dropped", daemon_dropped_}};
  out.push_back(make(kSearchState, ns, state));

  // The weights, once after each change (each Kalman update), for a plot.
  if (f.contains("weights") && f["weights"].is_object() && f["weights"] != weights_) {
    weights_ = f["weights"];
    json w = {{"timestamp", ts},
              {"names", weights_.value("names", json::array())},
              {"values", weights_.value("values", json::array())}};
    json by = json::object();
    const json& names = w["names"];
    const json& values = w["values"];
    for (std::size_t i = 0; i < names.size() && i < values.size(); ++i)
      if (names[i].is_string()) by[names[i].get<std::string>()] = values[i];
    w["by_name"] = std::move(by);
    out.push_back(make(kWeights, ns, w));
  }
}

}  // namespace saccade::foxglove
